"""Numerical kernels of the PHAC static features (``penn`` and ``modern`` variants), on plain arrays.

Everything here works on one finger's (or one trial's) arrays; :mod:`._phac_static` wraps it as a
transformer. The ``penn_*`` functions follow the column definitions of ``docs/features-penn.md`` (the
developers' source is the shared specification of the Penn team's 2013 code), including its legacy
numerical details; the ``modern_*`` functions are the documented modern replacements
(``docs/features-tactile.md``).
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np
import scipy.fft
import scipy.linalg
import scipy.optimize
import scipy.signal
from scipy.ndimage import convolve1d

__all__ = [
    "penn_rise",
    "modern_rise",
    "trapezoid_area",
    "pac_spectrum_features",
    "penn_tdc_time_constant",
    "modern_tdc_time_constant",
    "modern_tdc_time_constants",
    "penn_electrode_polyfit",
    "modern_electrode_polyfit",
    "PAC_FIR",
]

#: The 67-tap 20–700 Hz band-pass FIR (Hamming) of the Penn code, at 2200 Hz (spec §4.2).
PAC_FIR = scipy.signal.firwin(67, [20 / 1100, 700 / 1100], pass_zero=False)
_RISE_WINDOW = np.hanning(50) / np.hanning(50).sum()
_BARTHANN = scipy.signal.get_window("barthann", 50, fftbins=False)
_BARTHANN = _BARTHANN / _BARTHANN.sum()
#: modern mode: the odd-length (51-point) Bartlett–Hann kernel, so the smoothing is centred on each bin
_BARTHANN_ODD = scipy.signal.get_window("barthann", 51, fftbins=False)[1:-1]
_BARTHANN_ODD = _BARTHANN_ODD / _BARTHANN_ODD.sum()


def _sequential_sum(a: np.ndarray) -> float:
    """Left-to-right float64 sum, as Python's builtin ``sum`` over an array (numpy's sum is pairwise).

    Nelder–Mead decisions depend on the last bits of the objective, so ``penn`` mode must add in the
    same order as the 2013 code did.
    """
    return float(np.cumsum(a)[-1])


# -- PDC rise ---------------------------------------------------------------------------------
def penn_rise(x: np.ndarray) -> float:
    """Largest frame-to-frame increase of the 50-point Hann-smoothed signal, with Penn's edge padding.

    The start is mirrored about the first sample (not repeated), the end repeats the last sample
    (spec §4.1); the 'valid' convolution gives ``n + 49`` values. Needs ``n >= 50``.
    """
    x = np.asarray(x, dtype=float)
    if x.size < 50:
        raise ValueError(f"penn PDC rise needs at least 50 frames, got {x.size}")
    padded = np.r_[x[49:0:-1], x, x[-1:-50:-1]]
    return float(np.max(np.diff(np.convolve(_RISE_WINDOW, padded, mode="valid"))))


def modern_rise(x: np.ndarray, sfreq: float) -> float:
    """Largest increase rate (per second) of the Hann-smoothed signal, symmetric padding at both ends."""
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        raise ValueError(f"PDC rise needs at least 2 samples, got {x.size}")
    window = np.hanning(min(50, x.size) + 2)[1:-1]  # drop the zero end points
    smooth = convolve1d(x, window / window.sum(), mode="reflect")
    return float(np.max(np.diff(smooth)) * sfreq)


def trapezoid_area(x: np.ndarray, dx: float = 1.0) -> float:
    """Trapezoidal integral with constant spacing ``dx`` (``numpy.trapz`` with unit spacing when 1)."""
    x = np.asarray(x, dtype=float)
    if x.size < 2:
        return 0.0
    return float((x.sum() - 0.5 * (x[0] + x[-1])) * dx)


# -- PAC spectrum -----------------------------------------------------------------------------
@functools.lru_cache(maxsize=32)
def _zero_phase_gain(n: int, sfreq: float) -> np.ndarray:
    """``|H(f)|²`` of the PAC band-pass on the ``rfft`` bins of an ``n``-sample series."""
    return np.abs(scipy.fft.rfft(_fir(sfreq), n)) ** 2


def _fir(sfreq: float) -> np.ndarray:
    if sfreq == 2200.0:
        return PAC_FIR
    return scipy.signal.firwin(67, [20.0, min(700.0, 0.45 * sfreq)], pass_zero=False, fs=sfreq)


def pac_spectrum_features(pac: np.ndarray, *, sfreq: float = 2200.0, fmax: float = 100.0, mode: str = "penn"):
    """Energy, centroid, variance, skewness and excess kurtosis of the smoothed PAC power spectrum.

    ``pac`` is the unrolled, baseline-removed series. ``penn``: causal 67-tap FIR (zero initial state),
    mean removal, two-sided ``|FFT/L|²`` smoothed by ``filtfilt`` with the 50-point Bartlett–Hann
    kernel and its default odd padding, bins with ``f <= fmax`` (spec §4.2). ``modern``: the same FIR
    applied forward–backward (its zero-phase gain ``|H(f)|²`` multiplies the spectrum: no start-up
    transient), one-sided spectrum smoothed once by the same kernel with a mirror extension about DC
    (the exact symmetry of a real signal's spectrum).
    """
    if mode not in ("penn", "modern"):
        raise ValueError(f"mode must be 'penn' or 'modern', got {mode!r}")
    x = np.asarray(pac, dtype=float)
    n = x.size
    if n < 200:
        raise ValueError(f"PAC spectrum features need at least 200 samples, got {n}")
    taps = _fir(sfreq)
    if mode == "penn":
        y = scipy.signal.lfilter(taps, 1.0, x)
        y = y - y.mean()
        power = np.abs(scipy.fft.fft(y) / n) ** 2
        smooth = scipy.signal.filtfilt(_BARTHANN, [1.0], power)
        freq = (sfreq / 2.0) * np.linspace(0.0, 1.0, n // 2 + 1)
        k_max = int(np.argmax(freq > fmax)) if (freq > fmax).any() else freq.size
        spectrum, freq = smooth[:k_max], freq[:k_max]
        total = _sequential_sum
    else:
        # forward-backward FIR = zero-phase gain |H(f)|², applied to the spectrum (no start-up transient)
        spectrum_full = scipy.fft.rfft(x - x.mean()) / n
        gain = _zero_phase_gain(n, sfreq)
        power = np.abs(spectrum_full) ** 2 * gain**2
        power[0] = 0.0  # mean removed after filtering
        freq = np.arange(power.size) * sfreq / n
        keep = int(np.searchsorted(freq, fmax, side="right"))
        head = power[: keep + 25]
        ext = np.r_[head[1:26][::-1], head]  # mirror about DC: the spectrum of a real signal is even
        smooth = np.convolve(ext, _BARTHANN_ODD, mode="same")[25:]
        spectrum, freq = smooth[:keep], freq[:keep]

        def total(a):
            return float(np.sum(a))

    energy = float(np.trapezoid(spectrum, freq))
    s = total(spectrum)
    centroid = total(spectrum * freq) / s
    variance = total(spectrum * (freq - centroid) ** 2) / s
    skewness = (total(spectrum * (freq - centroid) ** 3) / s) / variance**1.5
    kurtosis = (total(spectrum * (freq - centroid) ** 4) / s) / variance**2 - 3
    return energy, centroid, variance, skewness, kurtosis


# -- TDC exponential --------------------------------------------------------------------------
def penn_tdc_time_constant(y: np.ndarray) -> float:
    """Time constant (frames) of ``p0 + p1·exp(-t/p2)`` fitted by budget-limited Nelder–Mead (spec §4.4)."""
    y = np.asarray(y, dtype=float)
    t = np.arange(1.0, y.size + 1)
    neg_t = -t
    buf = np.empty(y.size)

    def sse(p):
        # y - (p0 + p1·exp(-t/p2)), squared and summed left to right, as in the 2013 code
        np.divide(neg_t, p[2], out=buf)
        np.exp(buf, out=buf)
        np.multiply(buf, p[1], out=buf)
        np.add(buf, p[0], out=buf)
        np.subtract(y, buf, out=buf)
        np.multiply(buf, buf, out=buf)
        return float(np.cumsum(buf)[-1])

    p0 = [np.mean(y), np.max(y) - np.min(y), (np.max(t) - np.min(t)) / 2]
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        return float(scipy.optimize.fmin(sse, p0, xtol=1e-8, disp=0)[2])


def modern_tdc_time_constant(y: np.ndarray, sfreq: float) -> float:
    """Least-squares time constant (seconds) of ``a + b·exp(-t/τ)``, by variable projection.

    For each τ the best ``a, b`` are a linear least-squares solve, so only τ is searched (bounded, on a
    log scale, between one sample and 100 × the duration). No starting point, no budget, no sign flips.
    A constant signal, or a fit that runs onto either bound (a straight line or a step: τ is not
    identifiable), gives NaN rather than the bound's value.
    """
    y = np.asarray(y, dtype=float)
    if y.size < 4:
        return float("nan")
    t = np.arange(y.size) / sfreq
    yc = y - y.mean()
    if not np.any(yc):
        return float("nan")

    yy = yc @ yc

    def residuals(log_taus: np.ndarray) -> np.ndarray:
        e = np.exp(-t[None, :] / np.exp(log_taus)[:, None])
        ec = e - e.mean(axis=1, keepdims=True)
        denom = np.einsum("ij,ij->i", ec, ec)
        proj = ec @ yc
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(denom > 1e-300, yy - proj**2 / denom, yy)

    def residual(log_tau: float) -> float:
        e = np.exp(-t / np.exp(log_tau))
        ec = e - e.mean()
        denom = ec @ ec
        return float(yy - (ec @ yc) ** 2 / denom) if denom > 1e-300 else float(yy)

    lo, hi = np.log(1.0 / sfreq), np.log(100.0 * max(t[-1], 1.0 / sfreq))
    grid = np.linspace(lo, hi, 32)
    for _ in range(2):  # coarse-to-fine grid search, vectorised, then Brent in the last bracket
        best = int(np.argmin(residuals(grid)))
        a, b = grid[max(best - 1, 0)], grid[min(best + 1, grid.size - 1)]
        grid = np.linspace(a, b, 9)
    res = scipy.optimize.minimize_scalar(
        residual, bounds=(grid[0], grid[-1]), method="bounded", options={"xatol": 1e-9}
    )
    if min(res.x - lo, hi - res.x) < _AT_BOUND:
        return float("nan")
    return float(np.exp(res.x))


#: How close (in log τ) to a search bound a fit counts as having run onto it.
_AT_BOUND = 1e-4

#: Newton steps of the vectorised search at most, and the bracket width (log τ) it stops at.
_MAX_NEWTON = 60
_XTOL = 1e-11


def _tdc_newton(t: np.ndarray, x: np.ndarray, a: np.ndarray, b: np.ndarray, yc: np.ndarray) -> np.ndarray:
    """Minimise the variable-projection residual over ``s = log τ`` in ``[a, b]``, all rows in step.

    Safeguarded Newton on ``R'(s)``: a Newton step where the curvature is positive and the step stays
    inside the bracket, otherwise bisection towards the side ``R'`` points to; the bracket shrinks
    every step, so it converges (to machine precision, a few steps from the grid's best point).
    """
    x, a, b = x.copy(), a.copy(), b.copy()
    active = np.ones(x.size, dtype=bool)
    for _ in range(_MAX_NEWTON):
        idx = np.flatnonzero(active)
        if not idx.size:
            break
        u = np.exp(-x[idx])[:, None]  # 1 / τ
        tu = t * u
        e = np.exp(-tu)
        g = tu * e  # de/ds
        h = g * (tu - 1.0)  # d²e/ds²
        ec, gc, hc = (v - v.mean(axis=1, keepdims=True) for v in (e, g, h))
        yi = yc[idx]
        P, P1, P2 = (np.einsum("in,in->i", v, yi) for v in (ec, gc, hc))
        D = np.einsum("in,in->i", ec, ec)
        D1 = 2.0 * np.einsum("in,in->i", ec, gc)
        D2 = 2.0 * (np.einsum("in,in->i", gc, gc) + np.einsum("in,in->i", ec, hc))
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            r1 = -(2.0 * P * P1 / D - P**2 * D1 / D**2)  # R' of R = yy - P²/D
            r2 = -(
                2.0 * P1**2 / D + 2.0 * P * P2 / D - 4.0 * P * P1 * D1 / D**2 - P**2 * D2 / D**2
                + 2.0 * P**2 * D1**2 / D**3
            )
            newton = x[idx] - r1 / r2
        xi, ai, bi = x[idx], a[idx], b[idx]
        ai = np.where(r1 > 0, ai, xi)  # R' > 0: the minimum lies left of x
        bi = np.where(r1 > 0, xi, bi)
        ai = np.where(r1 == 0, xi, ai)
        bi = np.where(r1 == 0, xi, bi)
        good = np.isfinite(newton) & (r2 > 0) & (newton > ai) & (newton < bi)
        x_new = np.where(good, newton, 0.5 * (ai + bi))
        done = (np.abs(x_new - xi) < _XTOL) | (bi - ai < _XTOL) | ~np.isfinite(D) | (D <= 1e-300)
        x[idx], a[idx], b[idx] = np.where(np.isfinite(x_new), x_new, xi), ai, bi
        active[idx[done]] = False
    return x


def _tdc_group(y: np.ndarray, sfreq: float) -> np.ndarray:
    """:func:`modern_tdc_time_constant` of every row of ``y`` (equal lengths), all rows searched at once.

    The first grid (32 points over the whole range) is common to every row: one ``(32, n)`` basis
    and a matrix product; the 9-point grids of each row's bracket follow, then safeguarded Newton
    in each row's last bracket (where the scalar version runs Brent).
    """
    m, n = y.shape
    out = np.full(m, np.nan)
    if n < 4:
        return out
    t = np.arange(n) / sfreq
    yc = y - y.mean(axis=1, keepdims=True)
    ok = np.flatnonzero(np.any(yc != 0, axis=1))
    if not ok.size:
        return out
    yc = yc[ok]
    yy = np.einsum("in,in->i", yc, yc)
    lo, hi = np.log(1.0 / sfreq), np.log(100.0 * max(t[-1], 1.0 / sfreq))
    coarse = np.linspace(lo, hi, 32)
    e = np.exp(-t / np.exp(coarse)[:, None])
    ec = e - e.mean(axis=1, keepdims=True)
    denom = np.einsum("kn,kn->k", ec, ec)
    proj = np.einsum("kn,in->ik", ec, yc)  # not a BLAS product: every row's sums do not depend on the batch
    with np.errstate(divide="ignore", invalid="ignore"):
        res = np.where(denom > 1e-300, yy[:, None] - proj**2 / denom, yy[:, None])
    rows = np.arange(ok.size)
    grid = np.broadcast_to(coarse, (ok.size, 32))
    for step in range(2):  # the scalar search's coarse-to-fine grids, per row
        if step:
            res = _projection_residuals(t, grid, yc, yy)
        best = np.argmin(res, axis=1)
        a = grid[rows, np.maximum(best - 1, 0)]
        b = grid[rows, np.minimum(best + 1, grid.shape[1] - 1)]
        x0 = grid[rows, best]
        grid = np.linspace(a, b, 9, axis=1)
    x = _tdc_newton(t, x0, a, b, yc)
    at_bound = np.minimum(x - lo, hi - x) < _AT_BOUND
    out[ok] = np.where(at_bound, np.nan, np.exp(x))
    return out


def _projection_residuals(t: np.ndarray, log_taus: np.ndarray, yc: np.ndarray, yy: np.ndarray) -> np.ndarray:
    """Residual sum of squares of every series ``yc[i]`` at every ``log_taus[i, j]`` (variable projection)."""
    e = np.exp(-t / np.exp(log_taus)[..., None])  # (m, k, n)
    ec = e - e.mean(axis=-1, keepdims=True)
    denom = np.einsum("ikn,ikn->ik", ec, ec)
    proj = np.einsum("ikn,in->ik", ec, yc)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(denom > 1e-300, yy[:, None] - proj**2 / denom, yy[:, None])


def modern_tdc_time_constants(ys: Sequence[np.ndarray], sfreq: float | Sequence[float]) -> np.ndarray:
    """:func:`modern_tdc_time_constant` of many series at once (one per finger-EP), vectorised across them.

    Series of one length and rate share the first grid and step together through the second grid
    and a safeguarded Newton search of the last bracket (Brent, per series, in the scalar version):
    a batch of trials costs a few dozen array operations instead of ~20 Python-level optimiser
    steps per series. Newton converges to the minimum to machine precision, Brent stops within
    ~1e-8 of it in log τ. On the 1000 real biotac-slide-20mat trials the two agree to 2e-8
    (median) and 6e-6 (worst: τ = 734 s, where both residual sums of squares agree to 1e-15),
    with the same NaNs.
    """
    ys = [np.asarray(y, dtype=float) for y in ys]
    rates = np.broadcast_to(np.asarray(sfreq, dtype=float), (len(ys),))
    out = np.full(len(ys), np.nan)
    groups: dict[tuple[int, float], list[int]] = {}
    for i, (y, fs) in enumerate(zip(ys, rates)):
        groups.setdefault((y.size, float(fs)), []).append(i)
    for (_, fs), index in groups.items():
        for start in range(0, len(index), _TDC_BATCH):  # bound the (rows, 9, n) grid arrays
            chunk = index[start : start + _TDC_BATCH]
            out[chunk] = _tdc_group(np.stack([ys[i] for i in chunk]), fs)
    return out


#: Series per vectorised TDC batch (the second grid holds 9 × batch × n floats).
_TDC_BATCH = 128


# -- electrodes -------------------------------------------------------------------------------
def _penn_pca_scores(electrodes: np.ndarray, n_components: int) -> np.ndarray:
    centred = electrodes - electrodes.mean(axis=0)
    _, _, vt = scipy.linalg.svd(centred, full_matrices=False)
    return centred @ vt[:n_components].T


def penn_electrode_polyfit(electrodes: np.ndarray, n_components: int = 4) -> np.ndarray:
    """Quintic coefficients ``(n_components, 6)`` of each per-trial PC score, by Nelder–Mead on raw ``t``.

    The PCA is 2013 scikit-learn's (centre, ``scipy.linalg.svd``, no sign normalisation); the fit
    minimises the sum of squares with ``scipy.optimize.fmin`` from ``[z(1), 0, …, 0]`` over integer
    ``t = 1..n`` (spec §4.7). Numerically ill-conditioned by design: this is compatibility, not advice.
    """
    electrodes = np.asarray(electrodes, dtype=float)
    scores = _penn_pca_scores(electrodes, n_components)
    n = scores.shape[0]
    if n > 6208:
        raise ValueError(f"penn electrode fit overflows int64 t**5 beyond 6208 frames, got {n}")
    t = np.arange(1, n + 1)
    # t**k as exact int64, then float64 (exact below 2**53): numpy would cast them the same way in
    # every ``p[k] * t**k`` of the objective, so precasting changes no bit and saves the conversion
    powers = [(t**k).astype(float) for k in range(1, 6)]
    acc, term = np.empty(n), np.empty(n)
    out = np.empty((n_components, 6))
    for c in range(n_components):
        z = scores[:, c]

        def sse(p, z=z):
            # ((((p0 + p1 t) + p2 t²) + p3 t³) + p4 t⁴) + p5 t⁵, summed left to right as in the 2013 code
            np.multiply(powers[0], p[1], out=acc)
            np.add(acc, p[0], out=acc)
            for k in range(1, 5):
                np.multiply(powers[k], p[k + 1], out=term)
                np.add(acc, term, out=acc)
            np.subtract(z, acc, out=acc)
            np.multiply(acc, acc, out=acc)
            np.cumsum(acc, out=term)
            return float(term[-1])

        out[c] = scipy.optimize.fmin(sse, [z[0], 0, 0, 0, 0, 0], xtol=1e-8, disp=0)
    return out


def pca_sign_convention(components: np.ndarray) -> np.ndarray:
    """Signs (+1/-1) that make each component's largest-magnitude loading positive."""
    idx = np.argmax(np.abs(components), axis=1)
    signs = np.sign(components[np.arange(components.shape[0]), idx])
    signs[signs == 0] = 1.0
    return signs


@functools.lru_cache(maxsize=16)
def _poly_pinv(n: int, degree: int) -> np.ndarray:
    u = np.linspace(0.0, 1.0, n)
    return np.linalg.pinv(np.vander(u, degree + 1, increasing=True))


def modern_electrode_polyfit(electrodes: np.ndarray, n_components: int = 4, degree: int = 5) -> np.ndarray:
    """Least-squares polynomial coefficients ``(n_components, degree + 1)`` of per-trial PC scores.

    Time is normalised to ``u ∈ [0, 1]`` over the EP, so coefficients do not depend on the number of
    frames and the fit is well conditioned; each component's sign makes its largest loading positive.
    """
    electrodes = np.asarray(electrodes, dtype=float)
    n = electrodes.shape[0]
    centred = electrodes - electrodes.mean(axis=0)
    evals, evecs = np.linalg.eigh(centred.T @ centred)
    order = np.argsort(evals)[::-1]
    k = min(n_components, electrodes.shape[1], n)
    comps = evecs[:, order[:k]].T
    comps = comps * pca_sign_convention(comps)[:, None]
    scores = centred @ comps.T
    coef = (_poly_pinv(n, degree) @ scores).T
    if k < n_components:
        coef = np.vstack([coef, np.zeros((n_components - k, degree + 1))])
    return coef
