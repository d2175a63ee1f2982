"""PR2 gripper with two BioTacs running PHAC's five exploratory procedures (papers 004 and 001).

Controller (paper 004, Sec. III-B): *Tap* closes fast until both fingers' PDC exceed a small value,
then opens. *Squeeze* closes at constant velocity until PDC reaches a moderately large value on at
least one finger, then opens slowly; the gripper position where contact was first detected and
where the threshold was reached define the squeeze distance. *Static Hold* closes to 50 % of that
distance and holds for 10 s. *Slow Slide* closes to 20 % and moves 5 cm down at 1 cm/s; *Fast
Slide* closes to 10 % and moves at 2.5 cm/s. Every decision is taken on the noisy, quantised PDC the
robot would read, one 10 ms frame late.

Sensor (BioTac): PDC is the fluid pressure, proportional to the normal force; the 19 electrodes see
the skin pressed onto the core over a contact patch whose size grows with skin and object
deformation, shifted by shear while sliding; TDC is the core temperature of a heated finger losing
heat into the object (semi-infinite contact: flux ∝ effective effusivity / √t) and re-heated by its
controller; TAC is the AC-coupled rate of that temperature; PAC (2200 Hz) is the AC-coupled fluid
vibration from contact transients, texture (temporal frequency = speed × spatial frequency) and
stick-slip. Raw counts with per-sensor and per-session offsets, noise, drift, and the small
offset the BioTac puts on PAC sub-samples 19–21 of each frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from .._trial import Signal
from ..sensors import get_sensor
from ._physics import (
    ContactLaw,
    NoiseBank,
    SurfaceProfile,
    bandpass,
    bandpass_coefficients,
    cascade,
    contact_age,
    first_order,
    quantise,
    relax,
    resonator,
    resonator_coefficients,
    upsample_linear,
)

__all__ = ["PR2_EPS", "BioTacUnit", "PR2Explorer"]

PR2_EPS = ("tap", "squeeze", "hold", "slow_slide", "fast_slide")

FS = 100.0
SUB = 22
FS_PAC = FS * SUB
DT = 1.0 / FS

# controller constants (PDC counts above the pre-contact baseline, mm, mm/s, frames)
CONTACT_PDC = 15.0
TAP_PDC = 30.0
SQUEEZE_PDC = 350.0
V_TAP, V_SQUEEZE, V_MOVE = 20.0, 5.0, 10.0
LATENCY = 1
HOLD_FRAMES = 1000
SLIDE_MM = 50.0
SLIDES = {"slow_slide": (10.0, 0.20), "fast_slide": (25.0, 0.10)}  # speed mm/s, share of squeeze distance
PRE, POST = 30, 30
MAX_FRAMES = 2600

# sensor constants
T_DIFF = 8.0  # K, heated finger above room temperature
E_FINGER = 600.0  # W s^0.5 m^-2 K^-1, silicone skin + fluid
HEAT_CAPACITY = 1.0  # J/K, thermistor region
TAU_HEATER = 20.0  # s
TDC_GAIN = 40.0  # counts / K
TAC_GAIN = 400.0  # counts / (K/s)
E_GAIN = 80.0  # counts / mm of skin deformation
PAC_CONTACT_GAIN = 5.0  # counts / (N/s)
PAC_TEXTURE_GAIN = 0.02  # counts / (µm/s · √N)
PAC_SLIP_GAIN = 400.0  # counts / N of released tangential force
K_TANGENTIAL = 0.8  # N/mm, skin shear stiffness
FINGER_RADIUS = 7.0  # mm
PUSH_N = 0.15  # N, sliding the object along the table

# electrode positions on the fingertip (u along the finger, v across, mm): two lateral rows, the
# centre of the pad, and the tip, after the BioTac's 19-electrode layout
_ELECTRODE_UV = np.array(
    [(u, -5.0) for u in (-12, -8, -4, 0, 4, 8)]
    + [(u, 0.0) for u in (-6, -2, 2, 6)]
    + [(u, 5.0) for u in (-12, -8, -4, 0, 4, 8)]
    + [(12.0, v) for v in (-3, 0, 3)]
)


@dataclass
class BioTacUnit:
    """One physical BioTac: its resting values and gains (fixed per sensor, shifted per session)."""

    pdc0: float
    pdc_gain: float
    tdc0: float
    tac0: float
    pac0: float
    e0: np.ndarray
    e_gain: np.ndarray

    @classmethod
    def draw(cls, rng: np.random.Generator) -> BioTacUnit:
        return cls(
            pdc0=rng.normal(820, 30),
            pdc_gain=65.0 * rng.uniform(0.9, 1.1),
            tdc0=rng.normal(2000, 30),
            tac0=rng.normal(2100, 30),
            pac0=rng.normal(1850, 40),
            e0=rng.uniform(2750, 3550, 19),
            e_gain=rng.uniform(0.8, 1.2, 19),
        )

    def session(self, rng: np.random.Generator, drift: float) -> BioTacUnit:
        """This sensor on another day: offsets move by a few counts."""
        return BioTacUnit(
            self.pdc0 + rng.normal(0, 12 * drift),
            self.pdc_gain * (1 + rng.normal(0, 0.02 * drift)),
            self.tdc0 + rng.normal(0, 15 * drift),
            self.tac0 + rng.normal(0, 5 * drift),
            self.pac0 + rng.normal(0, 5 * drift),
            self.e0 + rng.normal(0, 6 * drift, 19),
            self.e_gain,
        )


def _ramp(start: float, stop: float, speed: float) -> np.ndarray:
    n = max(int(np.ceil(abs(stop - start) / (speed * DT))), 1)
    return np.linspace(start, stop, n + 1)[1:]


class PR2Explorer:
    """Runs the five EPs of one trial on one object and returns the BioTac and gripper signals."""

    def __init__(self, obj: dict, profile: SurfaceProfile, knobs: dict[str, float]) -> None:
        self.obj = obj
        self.profile = profile
        self.knobs = knobs
        self.law = ContactLaw(obj["stiffness"], obj["thickness_mm"])
        self.dc_spec = get_sensor("biotac").stream("dc")
        self.pac_spec = get_sensor("biotac").stream("pac")
        self.kin_spec = get_sensor("kinematics").stream("main")

    # -- trajectories ------------------------------------------------------------------------
    def _pdc_reading(self, s: np.ndarray, ctx: dict) -> np.ndarray:
        """ΔPDC the controller reads along a travel trajectory ``s`` (2, n)."""
        force = self._force(s, ctx)
        return np.rint(force * ctx["gain"][:, None] + ctx["pdc_noise"][:, : s.size])

    def _force(self, s: np.ndarray, ctx: dict, extra: np.ndarray | None = None) -> np.ndarray:
        """Normal force (2, n) on both fingers: the object is free on the table, so once both touch it
        centres itself and both fingers press equally; until then the first finger pushes it along
        the table with a small force."""
        gaps = ctx["gaps"]
        pen = np.broadcast_to(s[None, :] - gaps.mean(), (2, s.size))
        if extra is not None:
            pen = pen + extra
        f = self.law.force(pen) * ctx["k_factor"]
        push = np.where(s[None, :] > gaps[:, None], PUSH_N, 0.0)
        return relax(np.maximum(f, push), self.obj["damping"], 2.0 * FS)

    def _close_until(self, speed: float, threshold: float, ctx: dict, need_both: bool) -> tuple[np.ndarray, int]:
        """Close at ``speed`` until the PDC condition holds; returns travel and the stop index."""
        threshold = threshold * ctx["threshold_factor"]  # the controller's force target varies between trials
        reach = float(ctx["gaps"].max()) + self.law.penetration(3.0 * threshold / ctx["gain"].min()) + 2.0
        s = np.concatenate([np.zeros(PRE), _ramp(0.0, reach, speed)])
        reading = self._pdc_reading(s, ctx)
        over = reading >= threshold
        hit = over.all(axis=0) if need_both else over.any(axis=0)
        idx = np.flatnonzero(hit)
        stop = int(idx[0]) if idx.size else s.size - 1 - LATENCY
        stop = min(stop + LATENCY, s.size - 1)
        return s[: stop + 1], stop

    def tap(self, ctx: dict) -> tuple[np.ndarray, np.ndarray]:
        s, _ = self._close_until(V_TAP, TAP_PDC, ctx, need_both=True)
        s = np.concatenate([s, _ramp(s[-1], 0.0, V_TAP), np.zeros(POST)])
        return s, np.zeros_like(s)

    def squeeze(self, ctx: dict) -> tuple[np.ndarray, np.ndarray]:
        s, stop = self._close_until(V_SQUEEZE, SQUEEZE_PDC, ctx, need_both=False)
        reading = self._pdc_reading(s, ctx)
        contact = np.flatnonzero((reading >= CONTACT_PDC).any(axis=0))
        ctx["s_contact"] = float(s[contact[0]]) if contact.size else float(s[-1])
        ctx["s_stop"] = float(s[-1])
        s = np.concatenate([s, _ramp(s[-1], 0.0, V_SQUEEZE), np.zeros(POST)])
        return s, np.zeros_like(s)

    def hold(self, ctx: dict) -> tuple[np.ndarray, np.ndarray]:
        target = ctx["s_contact"] + 0.5 * (ctx["s_stop"] - ctx["s_contact"])
        s = np.concatenate(
            [np.zeros(PRE), _ramp(0.0, target, V_MOVE), np.full(HOLD_FRAMES, target), _ramp(target, 0.0, V_MOVE)]
        )
        s = np.concatenate([s, np.zeros(POST)])
        return s, np.zeros_like(s)

    def slide(self, ctx: dict, ep: str) -> tuple[np.ndarray, np.ndarray]:
        speed, share = SLIDES[ep]
        target = ctx["s_contact"] + share * (ctx["s_stop"] - ctx["s_contact"])
        n_acc = 10
        n_const = int(round((SLIDE_MM / speed - n_acc * DT) * FS))
        v = np.concatenate([np.linspace(0, speed, n_acc), np.full(n_const, speed), np.linspace(speed, 0, n_acc)])
        close = _ramp(0.0, target, V_MOVE)
        dwell = np.full(20, target)
        s = np.concatenate([np.zeros(PRE), close, dwell, np.full(v.size, target), dwell, _ramp(target, 0.0, V_MOVE)])
        s = np.concatenate([s, np.zeros(POST)])
        vel = np.zeros_like(s)
        start = PRE + close.size + dwell.size
        vel[start : start + v.size] = v
        return s, vel

    # -- sensor response ---------------------------------------------------------------------
    def _respond(self, ep: str, s: np.ndarray, vel: np.ndarray, ctx: dict) -> dict[str, Signal]:
        rng, knobs, obj = ctx["rng"], self.knobs, self.obj
        n = s.size
        if n > MAX_FRAMES:
            raise RuntimeError(f"EP {ep!r} lasted {n} frames, more than the simulator's {MAX_FRAMES}")
        noise = knobs["noise"]
        # slide position (mm) at both rates; the surface pushes back as it passes under the finger
        x = ctx["x0"] + np.cumsum(vel) * DT
        height = np.where(vel > 0, self.profile.sample(x, "height") * 1e-3, 0.0)
        force = self._force(s, ctx, extra=height[None, :])  # (2, n)
        in_contact = force > 0.02
        d_skin, d_obj = self.law.split(force)
        slipping = vel > 0
        mu = np.where(slipping, obj["friction_kinetic"] * ctx["mu_factor"], 0.0)
        shear = force * mu  # tangential force (N)

        units = ctx["units"]
        bank: NoiseBank = ctx["bank"]
        col = np.newaxis
        # PDC: fluid pressure ∝ normal force, plus noise and a slow drift (the samples the controller read)
        pdc0 = np.array([u.pdc0 for u in units])
        pdc = pdc0[:, col] + ctx["gain"][:, col] * force + ctx["pdc_noise"][:, :n]
        # electrodes: skin pressed onto the core over a patch that grows with skin and object deformation
        sigma = 3.0 + 0.8 * np.sqrt(FINGER_RADIUS * d_skin) + 0.5 * np.minimum(d_obj, 10.0)  # (2, n)
        du = _ELECTRODE_UV[None, :, 0, col] - ctx["centre"][:, col, 0, col]  # (2, 19, 1)
        dv = _ELECTRODE_UV[None, :, 1, col] - ctx["centre"][:, col, 1, col]
        w = np.exp(-(du**2 + dv**2) / (2 * sigma[:, col, :] ** 2))  # (2, 19, n)
        e_gain = np.stack([u.e_gain for u in units])[:, :, col]
        e = -E_GAIN * e_gain * d_skin[:, col, :] * w
        e += 6.0 * force[:, col, :] * (1 - w)  # fluid displaced towards the free skin
        e += 25.0 * shear[:, col, :] * (du / sigma[:, col, :]) * w  # shear shifts the pattern
        e += np.stack([u.e0 for u in units])[:, :, col] + bank.normal(rng, 2.5 * noise, (2, 19, n))
        # heat flow into the object (two semi-infinite bodies in contact) and the finger's heater
        area = np.minimum(np.pi * FINGER_RADIUS * (d_skin + 0.5 * np.minimum(d_obj, 5.0)), 150.0) * 1e-6
        age = contact_age(in_contact, DT)
        e_obj = obj["effusivity"] * ctx["e_factor"]  # thermal contact of the patch touched this trial
        e_eff = E_FINGER * e_obj / (E_FINGER + e_obj)
        flux = np.where(in_contact, area * e_eff * ctx["t_diff"] / np.sqrt(np.pi * (age + 0.05)), 0.0)
        a = np.exp(-DT / TAU_HEATER)
        temp_prev = ctx["temp"]
        temp = lfilter([1.0], [1.0, -a], -flux * DT / HEAT_CAPACITY, axis=-1, zi=(a * temp_prev)[:, col])[0]
        ctx["temp_next"] = temp[:, -1].copy()
        tdc = np.array([u.tdc0 for u in units])[:, col] + TDC_GAIN * temp + bank.normal(rng, 0.4 * noise, (2, n))
        rate = np.diff(temp, prepend=temp_prev[:, col], axis=-1) / DT
        tac0 = np.array([u.tac0 for u in units])[:, col]
        tac = tac0 + TAC_GAIN * first_order(rate, 10.0) + bank.normal(rng, 1.5 * noise, (2, n))

        # PAC: contact transients (the force rate through the skin's resonance), texture and stick-slip
        # while sliding; all AC-coupled and low-passed by the fluid (10–700 Hz)
        dfdt = np.repeat(np.diff(force, append=force[:, -1:], axis=-1) * FS, SUB, axis=-1)  # slope of f_hi
        b, a = cascade(resonator_coefficients(60.0, 1.5, FS_PAC), bandpass_coefficients(10.0, 700.0, FS_PAC))
        vib = lfilter(b * PAC_CONTACT_GAIN, a, dfdt, axis=-1)
        if slipping.any():
            vel_hi = upsample_linear(vel, SUB)
            x_hi = ctx["x0"] + np.cumsum(vel_hi) / FS_PAC
            f_hi = upsample_linear(force, SUB)
            # the surface is not uniform: each trial touches a patch with its own roughness and grain
            x_local = (x_hi[None, :] + ctx["finger_offset"][:, col]) * ctx["grain_factor"]
            slope = self.profile.sample(x_local, "slope") * (ctx["rough_factor"] * ctx["grain_factor"])
            sliding = PAC_TEXTURE_GAIN * np.sqrt(f_hi) * slope * vel_hi[None, :]
            sliding += self._stick_slip(f_hi, vel_hi, rng, bank) * PAC_SLIP_GAIN
            vib += bandpass(sliding, 10.0, 700.0, FS_PAC)
        pac = np.array([u.pac0 for u in units])[:, col] + vib + bank.normal(rng, 2.5 * noise, vib.shape)
        pac.reshape(2, n, SUB)[:, :, 19:] += 3.0  # the conversions before these slots leave an offset
        pac = quantise(pac)

        out: dict[str, Signal] = {}
        for i in range(2):
            dc = quantise(np.concatenate([pdc[i][None], tdc[i][None], tac[i][None], e[i]]))
            out[f"biotac{i}"] = Signal(dc, FS, self.dc_spec.ch_names, self.dc_spec.units, "biotac")
            out[f"biotac{i}_pac"] = Signal(
                pac[i : i + 1], FS_PAC, self.pac_spec.ch_names, self.pac_spec.units, "biotac"
            )
        aperture = (obj["thickness_mm"] + ctx["gaps"].sum() - 2 * s) * 1e-3
        z = ctx["z0"] - (x - ctx["x0"]) * 1e-3
        kin = np.vstack([aperture, z]) + bank.normal(rng, 2e-5 * noise, (2, n))
        out["gripper"] = Signal(kin, FS, self.kin_spec.ch_names, self.kin_spec.units, "kinematics")
        return out

    def _stick_slip(
        self, f_hi: np.ndarray, vel_hi: np.ndarray, rng: np.random.Generator, bank: NoiseBank
    ) -> np.ndarray:
        """Slip events: the skin sticks until μs·N, then releases (μs-μk)·N; period Δμ N / (k_t v)."""
        gap = self.obj["friction_static"] - self.obj["friction_kinetic"]
        release = gap * f_hi * (0.5 + self.obj["stickiness"])  # (2, n)
        moving = vel_hi > 1.0
        if gap < 0.03 or not moving.any():
            return np.zeros_like(f_hi)
        rate = np.where(moving & (release > 0.01), K_TANGENTIAL * vel_hi / np.maximum(gap * f_hi, 1e-3), 0.0)
        jitter = upsample_linear(first_order(bank.normal(rng, 1.0, (2, rate.shape[-1] // SUB)), 2.0), SUB)
        rate = np.minimum(rate, 300.0) * (1 + 0.25 * jitter)
        phase = np.cumsum(np.maximum(rate, 0.0), axis=-1) / FS_PAC
        events = np.diff(np.floor(phase), prepend=0.0, axis=-1) > 0
        impulses = np.where(events, release, 0.0)
        return resonator(impulses, 250.0, 5.0, FS_PAC)

    # -- one trial ---------------------------------------------------------------------------
    def run(self, rng: np.random.Generator, units: tuple[BioTacUnit, BioTacUnit], bank: NoiseBank) -> tuple[dict, dict]:
        """All five EPs of one trial: ``{ep: {modality: Signal}}`` and trial metadata."""
        knobs = self.knobs
        placement = knobs["placement"]
        het = knobs.get("heterogeneity", 1.0)
        offset = rng.normal(0, 0.8 * placement)
        ctx = {
            "rng": rng,
            "bank": bank,
            "units": units,
            "gaps": np.clip(np.array([4.0 + offset, 4.0 - offset]), 0.5, None),
            "k_factor": float(np.exp(rng.normal(0, 0.05 * placement * knobs.get("stiffness_jitter", 1.0)))),
            "mu_factor": float(np.exp(rng.normal(0, 0.05 * placement))),
            "rough_factor": float(np.exp(rng.normal(0, 0.3 * placement * het))),
            "grain_factor": float(np.exp(rng.normal(0, 0.15 * placement * het))),
            "gain_rel": np.exp(rng.normal(0, 0.01, 2)),
            "centre": rng.normal(0, 1, (2, 2)) * np.array([2.0, 1.2]) * placement,
            "t_diff": T_DIFF + rng.normal(0, 0.3 * knobs["drift"]),
            "temp": np.zeros(2),
            "temp_next": np.zeros(2),
            "x0": float(rng.uniform(0, 100)),
            "finger_offset": np.array([0.0, 37.0]),
            "z0": 0.80 + rng.normal(0, 0.003 * placement),
        }
        # nuisance of issue 16, from a stream of its own (the old presets draw exactly what they drew before):
        # force targets and PDC gains per trial, thermal contact of the patch, heat lost in earlier touches
        nuisance = np.random.default_rng(np.random.SeedSequence(rng.bit_generator.seed_seq.entropy, spawn_key=(11,)))
        force_jitter = knobs.get("force_jitter", 0.0)
        ctx["threshold_factor"] = float(np.exp(nuisance.normal(0, force_jitter)))
        ctx["gain_rel"] = ctx["gain_rel"] * np.exp(nuisance.normal(0, 0.5 * force_jitter, 2))
        ctx["e_factor"] = float(10 ** nuisance.normal(0, 0.2 * max(het - 1.0, 0.0)))
        history = knobs.get("thermal_history", 0.0)
        if history > 0:
            ctx["temp"] = -np.abs(nuisance.normal(0, history, 2))
        ctx["gain"] = np.array([u.pdc_gain for u in units]) * ctx["gain_rel"]
        signals = {}
        for ep in PR2_EPS:
            # PDC noise and drift of this EP, drawn first: the controller reads the same samples
            walk = np.cumsum(bank.normal(rng, 0.05 * knobs["drift"], (2, MAX_FRAMES)), axis=1)
            ctx["pdc_noise"] = walk + bank.normal(rng, 1.5 * knobs["noise"], (2, MAX_FRAMES))
            if ep == "tap":
                s, vel = self.tap(ctx)
            elif ep == "squeeze":
                s, vel = self.squeeze(ctx)
            elif ep == "hold":
                s, vel = self.hold(ctx)
            else:
                s, vel = self.slide(ctx, ep)
            signals[ep] = self._respond(ep, s, vel, ctx)
            # a few seconds pass between EPs: the heater pulls the finger back towards its setpoint
            ctx["temp"] = ctx["temp_next"] * np.exp(-3.0 / TAU_HEATER)
            ctx["temp_next"] = np.zeros(2)
            ctx["x0"] += 60.0
        meta = {
            "squeeze_contact_mm": round(ctx["s_contact"], 4),
            "squeeze_stop_mm": round(ctx["s_stop"], 4),
            "squeeze_depth_mm": round(ctx["s_stop"] - ctx["s_contact"], 4),
        }
        return signals, meta
