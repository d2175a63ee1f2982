"""NICO's tendon-driven three-finger hand squeezing an object in 52 steps (paper 003).

Controller: the finger motor (both index fingers) and the thumb motor are commanded to close in
equal increments; after contact the object resists, and the motor current rises with the torque.
If either current exceeds 100 mA, closing stops and both motors hold their position; the later
steps are still recorded, so every sample has 52 steps.

Placement: the experimenter puts the object in the palm. A sphere is grasped across the same
diameter every time; an asymmetric object (banana, carrot, grapes) can lie in many orientations,
so the diameter across the hand, the centring and the contact angle on the fingertip sensor vary
much more — the paper's observation that finger-position variance follows symmetry.

Signals (one sample per step): finger and thumb position (deg), finger and thumb current (mA), and
the 3-axis force of the OptoForce dome in the thumb (N; z normal to the dome).
"""

from __future__ import annotations

import numpy as np

from .._trial import Signal
from ..sensors import get_sensor
from ._physics import ContactLaw, first_order

__all__ = ["NICO_STEPS", "OVERLOAD_MA", "NicoSqueeze"]

NICO_STEPS = 52
OVERLOAD_MA = 100.0
CLOSED_DEG = {"finger": 160.0, "thumb": 140.0}  # fully closed on nothing
CLOSING_STEPS = 40  # steps to close fully when nothing is in the way
OPEN_SPAN_MM = 110.0  # fingertip-to-thumb distance when open
MM_PER_DEG = 0.35  # fingertip travel per motor degree
IDLE_MA = 18.0  # current of a free-running motor
MA_PER_N = 22.0  # current per newton of fingertip force


class NicoSqueeze:
    """Squeezes one object; ``run`` returns the 52-step signals of one sample."""

    def __init__(self, obj: dict, knobs: dict[str, float]) -> None:
        self.obj = obj
        self.knobs = knobs
        # the OptoForce rubber dome and the finger pads in series with the object
        self.law = ContactLaw(obj["stiffness"], obj["diameter_mm"], k_skin=3.0, skin_depth=2.5)
        self.spec = get_sensor("nico_hand").stream("main")

    def run(self, rng: np.random.Generator) -> tuple[dict, dict]:
        obj, knobs = self.obj, self.knobs
        placement, asym = knobs["placement"], obj["asymmetry"]
        # orientation of the object in the hand: across its narrowest side for a sphere, anything
        # up to 1 + 1.5·asymmetry times wider for an elongated or irregular one
        spread = asym * placement
        across = obj["diameter_mm"] * (1.0 + 1.5 * spread * rng.beta(1.2, 1.8)) * np.exp(rng.normal(0, 0.02))
        shift = rng.normal(0, 1.0 + 6.0 * spread)  # off-centre placement, mm
        k_factor = float(np.exp(rng.normal(0, 0.05 + 0.15 * spread)))
        contact_deg = {}
        for motor, sign in (("finger", 1.0), ("thumb", -1.0)):
            gap = max(0.5 * (OPEN_SPAN_MM - across) + sign * shift, 0.0)
            contact_deg[motor] = min(gap / MM_PER_DEG, CLOSED_DEG[motor] * 1.5)
        steps = np.arange(NICO_STEPS)
        cmd = {m: CLOSED_DEG[m] * np.minimum(steps / CLOSING_STEPS, 1.0) for m in CLOSED_DEG}
        force = {m: self.law.force((cmd[m] - contact_deg[m]) * MM_PER_DEG) * k_factor for m in cmd}
        current = {m: IDLE_MA * np.where(steps > 0, 1.0, 0.2) + MA_PER_N * force[m] for m in cmd}
        noise = knobs["noise"]
        current = {m: c + rng.normal(0, 2.0 * noise, NICO_STEPS) for m, c in current.items()}
        over = np.flatnonzero((current["finger"] > OVERLOAD_MA) | (current["thumb"] > OVERLOAD_MA))
        stop = int(over[0]) if over.size else NICO_STEPS
        pos, frc, cur = {}, {}, {}
        for m in cmd:
            p = cmd[m].copy()
            f = force[m].copy()
            if stop < NICO_STEPS:
                p[stop:] = p[stop]
                # holding: the object relaxes viscoelastically, the motor current drops to a holding level
                held = np.arange(NICO_STEPS - stop)
                f[stop:] = f[stop] * (1 - 0.35 * obj["damping"] * (1 - np.exp(-held / 6.0)))
            c = current[m].copy()  # what the controller read, up to and including the overload step
            if stop < NICO_STEPS - 1:
                held = 0.6 * IDLE_MA + MA_PER_N * f[stop + 1 :] * 0.8
                c[stop + 1 :] = held + rng.normal(0, 2.0 * noise, held.size)
            # the tendon stretches under load: the encoder lags the command
            lag = 0.8 * f
            pos[m] = p - lag + rng.normal(0, 0.3 * noise, NICO_STEPS)
            frc[m] = f
            cur[m] = c
        # thumb dome: normal force along z, a tilt from the contact angle puts some of it in x/y,
        # friction adds a tangential part that grows as the fingers wrap round
        tilt = abs(rng.normal(0, 0.12 + 0.5 * spread))
        azimuth = rng.uniform(0, 2 * np.pi)
        f_t = frc["thumb"]
        tangential = obj["friction_kinetic"] * 0.2 * first_order(f_t, 3.0)
        fz = f_t * np.cos(tilt)
        fx = f_t * np.sin(tilt) * np.cos(azimuth) + tangential
        fy = f_t * np.sin(tilt) * np.sin(azimuth)
        offsets = rng.normal(0, 0.01 * knobs["drift"], 3)
        forces = np.vstack([fx, fy, fz]) + offsets[:, None] + rng.normal(0, 0.005 * noise, (3, NICO_STEPS))
        data = np.vstack([pos["finger"], pos["thumb"], cur["finger"], cur["thumb"], forces])
        signal = Signal(data, 1.0, self.spec.ch_names, self.spec.units, "nico_hand")
        meta = {"overload_step": stop if stop < NICO_STEPS else -1, "diameter_across_mm": round(float(across), 3)}
        return {"squeeze": {"nico_hand": signal}}, meta
