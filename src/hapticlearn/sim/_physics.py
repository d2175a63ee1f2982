"""Shared physics of the sensor models: contact mechanics, heat flow, texture vibration, filters.

All functions are vectorised over time; the sensor modules call them once per EP and finger.
Units: mm, N, s, K, W unless stated.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.signal import butter, lfilter

__all__ = [
    "ContactLaw",
    "NoiseBank",
    "SurfaceProfile",
    "first_order",
    "relax",
    "resolve_seed",
    "resonator",
    "trial_rng",
    "upsample_linear",
]


def resolve_seed(random_state: int | None) -> int:
    """An int seed; ``None`` draws fresh entropy (then runs differ)."""
    if random_state is None:
        return int(np.random.SeedSequence().entropy % (2**63))
    if isinstance(random_state, (bool, np.bool_)) or not isinstance(random_state, (int, np.integer)):
        raise TypeError(f"random_state must be an int or None, got {type(random_state).__name__}")
    if random_state < 0:
        raise ValueError(f"random_state must be >= 0, got {random_state}")
    return int(random_state)


def trial_rng(seed: int, *keys: int) -> np.random.Generator:
    """A generator for one (stream, object, trial…) key: results do not depend on generation order."""
    return np.random.default_rng([seed, *[int(k) for k in keys]])


@dataclass
class ContactLaw:
    """Force–penetration law of a fingertip pressed into an object: skin and object springs in series.

    The fingertip skin is a Hertz-like spring ``F = k_skin d_s^1.5`` that stiffens as its fluid
    layer (``skin_depth`` mm) is used up; the object is ``F = k d_o^1.5 / (1 - d_o / d_max)`` with
    ``d_max`` 45 % of its thickness per side (foams densify). Penetration ``p = d_s + d_o`` is the
    finger travel beyond first contact. The law is tabulated once per object and interpolated.
    """

    stiffness: float
    thickness_mm: float
    k_skin: float = 1.2
    skin_depth: float = 4.0

    def __post_init__(self) -> None:
        forces = np.concatenate([[0.0], np.geomspace(1e-3, 200.0, 600)])
        d_skin = self._invert(forces, self.k_skin, self.skin_depth)
        d_obj = self._invert(forces, self.stiffness, 0.45 * self.thickness_mm)
        self._forces = forces
        self._d_skin = d_skin
        self._d_obj = d_obj
        self._pen = d_skin + d_obj

    @staticmethod
    def _invert(forces: np.ndarray, k: float, d_max: float) -> np.ndarray:
        d = np.linspace(0.0, d_max * 0.999, 2000)
        f = k * d**1.5 / (1.0 - d / d_max)
        return np.interp(forces, f, d)

    def force(self, penetration: np.ndarray) -> np.ndarray:
        """Normal force (N) at finger penetration (mm; ≤ 0 means no contact)."""
        return np.interp(np.asarray(penetration, float), self._pen, self._forces, left=0.0, right=self._forces[-1])

    def split(self, force: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Skin and object deformation (mm) at ``force``."""
        return np.interp(force, self._forces, self._d_skin), np.interp(force, self._forces, self._d_obj)

    def penetration(self, force: float) -> float:
        """Penetration (mm) needed to reach ``force``."""
        return float(np.interp(force, self._forces, self._pen))


def first_order(x: np.ndarray, tau_samples: float) -> np.ndarray:
    """First-order low-pass with time constant ``tau_samples`` (unit DC gain), along the last axis."""
    a = np.exp(-1.0 / max(tau_samples, 1e-9))
    return lfilter([1.0 - a], [1.0, -a], x, axis=-1)


def relax(force: np.ndarray, damping: float, tau_samples: float) -> np.ndarray:
    """Viscoelastic relaxation (standard linear solid): a held force decays by ``0.35 * damping``."""
    if damping <= 0:
        return force
    return np.maximum(force - 0.35 * damping * first_order(force, tau_samples), 0.0)


@lru_cache(maxsize=32)
def resonator_coefficients(freq: float, q: float, sfreq: float) -> tuple[np.ndarray, np.ndarray]:
    """Second-order band-pass resonance (the skin/fluid ring of a fluid-filled fingertip)."""
    w = 2 * np.pi * freq / sfreq
    r = np.exp(-w / (2 * q))
    return np.array([1.0 - r, 0.0, -(1.0 - r)]), np.array([1.0, -2 * r * np.cos(w), r * r])


@lru_cache(maxsize=32)
def bandpass_coefficients(low_hz: float, high_hz: float, sfreq: float) -> tuple[np.ndarray, np.ndarray]:
    """First-order high-pass at ``low_hz`` and low-pass at ``high_hz`` (a second-order band-pass)."""
    b, a = butter(1, [low_hz, high_hz], btype="bandpass", fs=sfreq)
    return np.asarray(b), np.asarray(a)


def resonator(x: np.ndarray, freq: float, q: float, sfreq: float) -> np.ndarray:
    """Filter ``x`` through the resonance of :func:`resonator_coefficients` (last axis)."""
    b, a = resonator_coefficients(freq, q, sfreq)
    return lfilter(b, a, x, axis=-1)


def bandpass(x: np.ndarray, low_hz: float, high_hz: float, sfreq: float) -> np.ndarray:
    """Filter ``x`` through :func:`bandpass_coefficients` in one pass (last axis)."""
    b, a = bandpass_coefficients(low_hz, high_hz, sfreq)
    return lfilter(b, a, x, axis=-1)


def cascade(*filters: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """One IIR filter equal to ``filters`` applied in series (their polynomials multiplied)."""
    b, a = np.array([1.0]), np.array([1.0])
    for fb, fa in filters:
        b, a = np.convolve(b, fb), np.convolve(a, fa)
    return b, a


def contact_age(in_contact: np.ndarray, dt: float) -> np.ndarray:
    """Seconds since the current contact began (0 out of contact), along the last axis."""
    idx = np.arange(in_contact.shape[-1])
    starts = np.where(
        in_contact & ~np.concatenate([np.zeros(in_contact.shape[:-1] + (1,), bool), in_contact[..., :-1]], -1), idx, 0
    )
    starts = np.maximum.accumulate(starts, axis=-1)
    return np.where(in_contact, (idx - starts + 1) * dt, 0.0)


class SurfaceProfile:
    """A 1-D surface height profile h(x) of an object (µm over mm), with the spectrum of its texture.

    The profile is Gaussian noise shaped by two spectral parts: a band around the texture's
    dominant wavelength (coarse or fine texture) and a broadband fractal floor; its RMS is set by the
    roughness ``Ra`` (RMS ≈ 1.25 Ra for a Gaussian surface). The skin cannot follow features much
    smaller than its ridges, so slopes are low-passed at 0.15 mm.
    """

    dx = 0.005  # mm per point
    n = 2**15  # 164 mm of surface

    def __init__(self, roughness_um: float, wavelength_mm: float, rng: np.random.Generator) -> None:
        k = np.fft.rfftfreq(self.n, self.dx)  # cycles / mm
        k0 = 1.0 / wavelength_mm
        band = np.exp(-0.5 * (np.log(np.maximum(k, 1e-6) / k0) / 0.35) ** 2)
        floor = 0.15 * (np.maximum(k, k[1]) / k0) ** -1.0
        amp = np.sqrt(band + floor)
        amp[0] = 0.0
        spec = amp * (rng.normal(size=k.size) + 1j * rng.normal(size=k.size))
        h = np.fft.irfft(spec, self.n)
        h *= 1.25 * roughness_um / (h.std() or 1.0)
        smooth = np.exp(-0.5 * (k * 0.15) ** 2)
        slope = np.fft.irfft(np.fft.rfft(h) * smooth * 2j * np.pi * k, self.n)  # µm per mm
        self.height = h
        self.slope = slope

    def sample(self, x_mm: np.ndarray, what: str = "slope") -> np.ndarray:
        """Slope (µm/mm) or height (µm) at positions ``x_mm`` (wrapping around the profile)."""
        arr = self.slope if what == "slope" else self.height
        # nearest point: 5 µm spacing is finer than a 2200 Hz sample's travel at slide speeds
        idx = np.rint(np.asarray(x_mm) * (1.0 / self.dx)).astype(np.int64) & (self.n - 1)
        return arr[idx]


class NoiseBank:
    """Gaussian sensor noise, fast: random windows (random sign) of one seeded bank of normals.

    Drawing fresh normals dominated the simulator's run time; windows at uniformly random offsets of
    a 2^21-sample bank are, for a learner, as good as fresh noise (they carry no label
    information), and they keep the output a deterministic function of the seed.
    """

    size = 1 << 21

    def __init__(self, seed: int) -> None:
        self.bank = np.random.default_rng([seed, 11]).standard_normal(self.size)

    def normal(self, rng: np.random.Generator, scale: float, shape: int | tuple[int, ...]) -> np.ndarray:
        shape = (shape,) if isinstance(shape, (int, np.integer)) else tuple(shape)
        n = int(np.prod(shape))
        if n >= self.size // 4:
            return rng.normal(0.0, scale, shape)
        start = int(rng.integers(0, self.size - n))
        sign = scale if rng.random() < 0.5 else -scale
        return self.bank[start : start + n].reshape(shape) * sign


def upsample_linear(x: np.ndarray, factor: int) -> np.ndarray:
    """Linear interpolation of frames onto ``factor`` sub-samples each (last axis), holding the last frame."""
    nxt = np.concatenate([x[..., 1:], x[..., -1:]], axis=-1)
    frac = np.arange(factor) / factor
    out = x[..., :, None] + (nxt - x)[..., :, None] * frac
    return out.reshape(x.shape[:-1] + (x.shape[-1] * factor,))


def quantise(x: np.ndarray, lo: float = 0.0, hi: float = 4095.0) -> np.ndarray:
    """Round to integer ADC counts and clip to the converter's range (in place when ``x`` is float)."""
    x = np.asarray(x, dtype=float)
    np.rint(x, out=x)
    np.minimum(x, hi, out=x)
    np.maximum(x, lo, out=x)
    return x
