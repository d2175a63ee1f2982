"""The physics the papers state, checked on generated signals.

Controlled comparisons run one sensor model on two objects that differ in one parameter only;
corpus-level checks run on the tiny presets.
"""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn.sim import make_objects
from hapticlearn.sim._biotac import SQUEEZE_PDC, BioTacUnit, PR2Explorer
from hapticlearn.sim._nico import NICO_STEPS, OVERLOAD_MA
from hapticlearn.sim._numatac import NUMATAC_THRESHOLD
from hapticlearn.sim._objects import DIFFICULTIES
from hapticlearn.sim._physics import NoiseBank, SurfaceProfile, trial_rng

KNOBS = DIFFICULTIES["medium"]
BANK = NoiseBank(0)


def _base_object(**changes) -> dict:
    obj = make_objects(8, random_state=3).iloc[2].to_dict()  # any object; the test fixes what matters
    obj.update(
        stiffness=5.0,
        thickness_mm=40.0,
        effusivity=500.0,
        roughness_um=5.0,
        texture_wavelength_mm=0.5,
        friction_static=0.5,
        friction_kinetic=0.45,
        stickiness=0.0,
        damping=0.1,
    )
    obj.update(changes)
    return obj


def _run(obj: dict, n: int = 4) -> list[tuple[dict, dict]]:
    units = tuple(BioTacUnit.draw(trial_rng(0, 7, f)) for f in range(2))
    profile = SurfaceProfile(obj["roughness_um"], obj["texture_wavelength_mm"], trial_rng(0, 3, 0))
    explorer = PR2Explorer(obj, profile, KNOBS)
    return [explorer.run(trial_rng(1, 5, 0, k), units, BANK) for k in range(n)]


def _pac_energy_centroid(pac: np.ndarray, sfreq: float = 2200.0) -> tuple[float, float]:
    x = pac - pac.mean()
    power = np.abs(np.fft.rfft(x)) ** 2
    freqs = np.fft.rfftfreq(x.size, 1 / sfreq)
    band = freqs > 15
    return float(np.mean(x**2)), float((power[band] * freqs[band]).sum() / power[band].sum())


def _pdc_rise_rate(signals: dict) -> float:
    """ΔPDC per second from contact detection to the squeeze threshold (finger 0)."""
    pdc = signals["squeeze"]["biotac0"].data[0]
    rel = pdc - pdc[:20].mean()
    start = np.flatnonzero(rel > 15)[0]
    stop = np.flatnonzero(rel > 0.9 * SQUEEZE_PDC)[0]
    return (rel[stop] - rel[start]) / ((stop - start + 1) / 100.0)


def test_softer_object_gives_slower_pdc_rise_and_deeper_squeeze():
    soft = _run(_base_object(stiffness=0.05, damping=0.5))
    hard = _run(_base_object(stiffness=50.0))
    depth_soft = np.mean([m["squeeze_depth_mm"] for _, m in soft])
    depth_hard = np.mean([m["squeeze_depth_mm"] for _, m in hard])
    assert depth_soft > 2.5 * depth_hard
    rise_soft = np.mean([_pdc_rise_rate(s) for s, _ in soft])
    rise_hard = np.mean([_pdc_rise_rate(s) for s, _ in hard])
    assert rise_soft < 0.5 * rise_hard
    # the squeeze stops at the PDC threshold on at least one finger: it is reached, and not far overshot
    for signals, _ in soft + hard:
        peaks = [signals["squeeze"][f"biotac{i}"].data[0] for i in range(2)]
        rel = max(p.max() - p[:20].mean() for p in peaks)
        assert SQUEEZE_PDC <= rel < SQUEEZE_PDC * 1.4


def test_hold_closes_to_half_the_squeeze_distance_and_slides_at_their_speeds():
    for signals, meta in _run(_base_object(stiffness=0.3), n=2):
        aperture = signals["hold"]["gripper"].data[0]
        squeeze_aperture = signals["squeeze"]["gripper"].data[0]
        travel_hold = (aperture[0] - aperture.min()) / 2 * 1e3  # mm per finger
        expected = meta["squeeze_contact_mm"] + 0.5 * meta["squeeze_depth_mm"]
        assert travel_hold == pytest.approx(expected, abs=0.05)
        assert (squeeze_aperture[0] - squeeze_aperture.min()) / 2 * 1e3 == pytest.approx(
            meta["squeeze_stop_mm"], abs=0.05
        )
        assert signals["hold"]["gripper"].n_samples >= 1000  # 10 s at 100 Hz
        for ep, speed in (("slow_slide", 0.01), ("fast_slide", 0.025)):
            z = signals[ep]["gripper"].data[1]
            assert z[0] - z[-1] == pytest.approx(0.05, abs=1e-3)  # 5 cm down
            middle = np.flatnonzero((z < z[0] - 0.005) & (z > z[-1] + 0.005))
            slope = -np.polyfit(middle / 100.0, z[middle], 1)[0]  # m/s over the constant-speed part
            assert slope == pytest.approx(speed, rel=0.01)


def test_metal_draws_heat_faster_than_foam():
    metal = _run(_base_object(effusivity=12000.0, stiffness=500.0))
    foam = _run(_base_object(effusivity=40.0, stiffness=500.0))  # same mechanics, only heat differs

    def tac_dip(signals):
        tac = signals["hold"]["biotac0"].data[2]
        return tac[:20].mean() - tac.min()

    def tdc_drop(signals):
        tdc = signals["hold"]["biotac0"].data[1]
        return tdc[:20].mean() - tdc[900:1000].mean()

    assert np.mean([tac_dip(s) for s, _ in metal]) > 3 * np.mean([tac_dip(s) for s, _ in foam])
    assert np.mean([tdc_drop(s) for s, _ in metal]) > 3 * np.mean([tdc_drop(s) for s, _ in foam])
    assert np.mean([tdc_drop(s) for s, _ in metal]) > 5  # counts: visible above the 0.4-count noise


def test_rougher_and_faster_slides_give_more_pac_energy_and_higher_centroid():
    rough = _run(_base_object(roughness_um=60.0, texture_wavelength_mm=0.8, stiffness=2.0))
    smooth = _run(_base_object(roughness_um=0.3, texture_wavelength_mm=0.8, stiffness=2.0))
    fine = _run(_base_object(roughness_um=60.0, texture_wavelength_mm=0.2, stiffness=2.0))
    e = {
        name: np.array(
            [
                [_pac_energy_centroid(s[ep]["biotac0_pac"].data[0]) for ep in ("slow_slide", "fast_slide")]
                for s, _ in runs
            ]
        )
        for name, runs in (("rough", rough), ("smooth", smooth), ("fine", fine))
    }  # (trial, ep, [energy, centroid])
    assert e["rough"][:, :, 0].mean() > 10 * e["smooth"][:, :, 0].mean()  # rougher: more energy
    assert (e["rough"][:, 1, 0] > e["rough"][:, 0, 0]).all()  # faster: more energy ...
    assert (e["rough"][:, 1, 1] > e["rough"][:, 0, 1]).all()  # ... and a higher spectral centroid
    assert e["fine"][:, :, 1].mean() > e["rough"][:, :, 1].mean()  # finer texture: higher centroid


def test_corpus_physics_on_tiny_phac(phac_tiny):
    objects = phac_tiny.objects
    rows = []
    for t in phac_tiny:
        tac = t.signal("hold", "biotac0").data[2]
        rows.append((t.meta["squeeze_depth_mm"], tac[:20].mean() - tac.min(), t.object_id))
    depth = np.array([r[0] for r in rows])
    dip = np.array([r[1] for r in rows])
    log_k = np.log10(objects.loc[[r[2] for r in rows], "stiffness"].to_numpy())
    log_e = np.log10(objects.loc[[r[2] for r in rows], "effusivity"].to_numpy())
    assert np.corrcoef(depth, log_k)[0, 1] < -0.6
    assert np.corrcoef(dip, log_e)[0, 1] > 0.5


def test_numatac_grasp_stops_at_the_pdc_threshold(vhac_tiny):
    for t in vhac_tiny:
        pdc = np.vstack([t.signal("grasp", f"numatac{i}").data[0] for i in range(2)])
        trigger, stop = t.meta["clamp_trigger_index"], t.meta["clamp_stop_index"]
        assert pdc[:, :trigger].max() < NUMATAC_THRESHOLD  # below threshold while clamping
        assert pdc[:, trigger].max() >= NUMATAC_THRESHOLD  # clamping stops when a finger reads 270
        assert stop - trigger == 1  # one frame of controller latency
        assert t.meta["hold_end_index"] - stop == 150  # hold 1.5 s at 100 Hz
        assert pdc[:, -5:].max() < NUMATAC_THRESHOLD - 10  # opened: back near rest
    soft = vhac_tiny.query("category == 'plush_toy'")
    hard = vhac_tiny.query("category == 'tin_can'")
    depth = {n: np.mean([t.meta["clamp_depth_mm"] for t in ts]) for n, ts in (("soft", soft), ("hard", hard))}
    assert depth["soft"] > 2 * depth["hard"]


def test_nico_positions_follow_diameter_and_vary_more_for_asymmetric_objects(nico_tiny):
    objects = nico_tiny.objects
    final = {}
    for t in nico_tiny:
        data = t.signal("squeeze", "nico_hand").data
        assert data.shape == (7, NICO_STEPS)
        final.setdefault(t.object_id, []).append(data[0, -1])
        stop = t.meta["overload_step"]
        if stop >= 0:  # closing stopped at the first step over 100 mA, then the position is held
            assert max(data[2, stop], data[3, stop]) > OVERLOAD_MA
            assert data[2:4, :stop].max() <= OVERLOAD_MA
            assert np.ptp(data[0, stop + 1 :]) < 5.0
    mean = {o: np.mean(v) for o, v in final.items()}
    sd = {o: np.std(v) for o, v in final.items()}
    # rigid-ish objects: smaller diameter → the fingers close further
    rigid = [o for o in mean if objects.loc[o, "stiffness"] > 1.0]
    diam = np.array([objects.loc[o, "diameter_mm"] for o in rigid])
    assert np.corrcoef(diam, [mean[o] for o in rigid])[0, 1] < -0.7
    symmetric = [sd[o] for o in sd if objects.loc[o, "asymmetry"] <= 0.2]
    asymmetric = [sd[o] for o in sd if objects.loc[o, "asymmetry"] >= 0.8]
    assert np.median(asymmetric) > 2 * np.median(symmetric)


def test_optical_tactile_images_show_the_contact(vt_tiny):
    baseline_like = []
    for t in vt_tiny:
        img = t.image("tactile")
        assert img.shape == (64, 64) and img.dtype == np.uint8
        baseline_like.append(img.astype(float))
    stack = np.stack(baseline_like)
    # touches differ from each other (the contact changes the shading), but all share the dome's rim
    assert stack.std(axis=0)[24:40, 24:40].mean() > 3.0
    assert (stack[:, 0, 0] < 30).all()
    # a curved ball and a flat box face give different images on average
    ball = stack[[i for i, t in enumerate(vt_tiny) if vt_tiny.objects.loc[t.object_id, "category"] == "ball"]]
    box = stack[[i for i, t in enumerate(vt_tiny) if vt_tiny.objects.loc[t.object_id, "category"] == "box"]]
    assert np.abs(ball.mean(0) - box.mean(0)).mean() > 2.0
