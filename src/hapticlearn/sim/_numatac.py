"""Kinova gripper with two NumaTacs grasping from above (VHAC, paper 000).

Controller: the fingers close at constant speed until the raw PDC of either finger reads 270 bits
(the paper's stop condition; with the paper's conversion ``P = (PDC - 238) · 12.94 Pa/bit`` that is
about 0.4 kPa above the resting value), one 10 ms frame late; they hold their position for 1.5 s
and open. A soft object is penetrated further before the threshold and recovers slowly while the
fingers open, so clamping and opening times vary with the material, as the paper observes; a
viscoelastic object relaxes during the hold, so its PDC sags.

Sensor: NumaTac PDC (100 Hz) is the fluid pressure of a foam-filled pad, proportional to the
normal force; PAC (2200 Hz) is its AC-coupled dynamic pressure: contact transients through the
pad's resonance. Raw counts with per-sensor and per-session offsets and noise.
"""

from __future__ import annotations

import numpy as np

from .._trial import Signal
from ..sensors import get_sensor
from ._physics import ContactLaw, NoiseBank, bandpass, quantise, relax, resonator

__all__ = ["NUMATAC_THRESHOLD", "KinovaGrasp"]

FS = 100.0
SUB = 22
FS_PAC = FS * SUB
DT = 1.0 / FS
#: The raw PDC value that stops clamping (paper 000).
NUMATAC_THRESHOLD = 270.0
PDC_REST = 238.0  # the paper's offset
PDC_GAIN = 8.0  # bits / N
V_CLAMP = 8.0  # mm/s per finger
HOLD_FRAMES = 150
LATENCY = 1
PRE, POST = 30, 20
MAX_FRAMES = 4000


class KinovaGrasp:
    """Grasps one object with two NumaTac fingers; ``run`` returns the signals of one grasp."""

    def __init__(self, obj: dict, knobs: dict[str, float]) -> None:
        self.obj = obj
        self.knobs = knobs
        # the NumaTac pad is stiffer than a BioTac skin; the object is grasped across its diameter
        self.law = ContactLaw(obj["stiffness"], obj["diameter_mm"], k_skin=2.5, skin_depth=3.0)
        self.dc_spec = get_sensor("numatac").stream("dc")
        self.pac_spec = get_sensor("numatac").stream("pac")

    def _force(self, s: np.ndarray, gaps: np.ndarray, k_factor: float) -> np.ndarray:
        # the object centres itself between the fingers; before both touch, the first one pushes it
        f = self.law.force(np.broadcast_to(s[None, :] - gaps.mean(), (2, s.size))) * k_factor
        push = np.where(s[None, :] > gaps[:, None], 0.15, 0.0)
        return relax(np.maximum(f, push), self.obj["damping"], 1.0 * FS)

    def run(self, rng: np.random.Generator, rest: np.ndarray, bank: NoiseBank) -> tuple[dict, dict]:
        """One grasp; ``rest`` is the resting PDC of both fingers this session. Returns signals, meta."""
        knobs = self.knobs
        placement = knobs["placement"]
        offset = rng.normal(0, 1.0 * placement)
        gaps = np.clip(np.array([5.0 + offset, 5.0 - offset]), 0.5, None)
        k_factor = float(np.exp(rng.normal(0, 0.05 * placement)))
        gain = PDC_GAIN * np.exp(rng.normal(0, 0.02, 2))
        noise = bank.normal(rng, 0.7 * knobs["noise"], (2, MAX_FRAMES))
        noise = noise + np.cumsum(bank.normal(rng, 0.02 * knobs["drift"], (2, MAX_FRAMES)), axis=1)

        def read(s: np.ndarray) -> np.ndarray:
            force = self._force(s, gaps, k_factor)
            return np.rint(rest[:, None] + gain[:, None] * force + noise[:, : s.size])

        reach = float(gaps.max()) + self.law.penetration(4.0 * (NUMATAC_THRESHOLD - rest.min()) / gain.min()) + 2.0
        closing = np.concatenate([np.zeros(PRE), np.arange(1, int(np.ceil(reach / (V_CLAMP * DT))) + 1) * V_CLAMP * DT])
        hit = np.flatnonzero((read(closing) >= NUMATAC_THRESHOLD).any(axis=0))
        trigger = int(hit[0]) if hit.size else closing.size - 1 - LATENCY
        stop = min(trigger + LATENCY, closing.size - 1)
        s_stop = closing[stop]
        opening = s_stop - np.arange(1, int(np.ceil(s_stop / (V_CLAMP * DT))) + 1) * V_CLAMP * DT
        s = np.concatenate(
            [closing[: stop + 1], np.full(HOLD_FRAMES, s_stop), np.maximum(opening, 0.0), np.zeros(POST)]
        )
        if s.size > MAX_FRAMES:
            raise RuntimeError(f"grasp lasted {s.size} frames, more than the simulator's {MAX_FRAMES}")
        force = self._force(s, gaps, k_factor)
        pdc = quantise(rest[:, None] + gain[:, None] * force + noise[:, : s.size])
        signals = {}
        for i in range(2):
            dfdt = np.repeat(np.diff(force[i], append=force[i, -1]) * FS, SUB)
            vib = 3.0 * resonator(dfdt, 80.0, 1.5, FS_PAC)
            vib = bandpass(vib, 10.0, 700.0, FS_PAC)
            pac = quantise(2048.0 + rest[i] - PDC_REST + vib + bank.normal(rng, 1.5 * knobs["noise"], vib.size))
            signals[f"numatac{i}"] = Signal(pdc[i][None, :], FS, self.dc_spec.ch_names, self.dc_spec.units, "numatac")
            signals[f"numatac{i}_pac"] = Signal(
                pac[None, :], FS_PAC, self.pac_spec.ch_names, self.pac_spec.units, "numatac"
            )
        meta = {
            "clamp_trigger_index": trigger,
            "clamp_stop_index": stop,
            "hold_end_index": stop + HOLD_FRAMES,
            "clamp_depth_mm": round(float(s_stop - gaps.min()), 4),
        }
        return {"grasp": signals}, meta
