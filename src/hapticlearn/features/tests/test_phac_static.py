"""PHAC static features: kernels on fixed inputs, invariants, layout, and the Penn check on real HOLD data."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hapticlearn import TrialSet
from hapticlearn._trial import Signal, Trial
from hapticlearn.features import PENN_STATIC_NAMES, PHACStaticFeatures
from hapticlearn.features import _phac_math as pm
from hapticlearn.features._phac_static import penn_static_features
from hapticlearn.sim import make_demo_trials


# -- kernels on small fixed inputs ---------------------------------------------------------------
def test_penn_rise_of_a_ramp_is_its_slope_and_ignores_offsets():
    x = np.arange(200, dtype=float) * 0.5
    assert pm.penn_rise(x) == pytest.approx(0.5, rel=1e-12)
    assert pm.penn_rise(x + 913.25) == pytest.approx(pm.penn_rise(x), abs=1e-10)
    with pytest.raises(ValueError, match="at least 50"):
        pm.penn_rise(np.ones(49))


def test_penn_rise_golden_step():
    # a unit step at frame 100: the smoothed step's steepest rise is the window's largest tap
    x = np.r_[np.zeros(100), np.ones(100)]
    w = np.hanning(50) / np.hanning(50).sum()
    assert pm.penn_rise(x) == pytest.approx(w.max(), rel=1e-12)


def test_trapezoid_area_golden():
    assert pm.trapezoid_area(np.array([1.0, 2.0, 4.0])) == pytest.approx(4.5)
    assert pm.trapezoid_area(np.array([1.0, 2.0, 4.0]), dx=0.01) == pytest.approx(0.045)


@pytest.mark.parametrize("tau_s", [0.3, 2.0])
def test_modern_tdc_recovers_exact_time_constant(tau_s):
    t = np.arange(1000) / 100.0
    y = 1980.0 - 35.0 * np.exp(-t / tau_s)
    assert pm.modern_tdc_time_constant(y, 100.0) == pytest.approx(tau_s, rel=1e-4)
    # offset- and scale-invariant: only the shape matters
    assert pm.modern_tdc_time_constant(3 * y - 500, 100.0) == pytest.approx(tau_s, rel=1e-4)


def test_penn_tdc_golden_on_clean_exponential():
    t = np.arange(1.0, 1001.0)
    y = 20.0 + 40.0 * np.exp(-t / 150.0)
    assert pm.penn_tdc_time_constant(y) == pytest.approx(150.0, rel=1e-3)


def test_modern_electrode_polyfit_recovers_polynomial_and_sign_convention():
    rng = np.random.default_rng(0)
    u = np.linspace(0, 1, 400)
    score = 3 - 2 * u + 5 * u**3
    loading = rng.normal(size=19)
    loading[np.argmax(np.abs(loading))] = 10.0  # dominant, positive
    electrodes = 3000 + np.outer(score - score.mean(), loading / np.linalg.norm(loading))
    coef = pm.modern_electrode_polyfit(electrodes, n_components=1)
    expected = np.array([3, -2, 0, 5, 0, 0]) - np.r_[score.mean(), np.zeros(5)]
    np.testing.assert_allclose(coef[0], expected, atol=1e-8)
    # negating the data flips the scores' shape but the convention keeps the loading sign fixed
    flipped = pm.modern_electrode_polyfit(2 * 3000 - electrodes, n_components=1)
    np.testing.assert_allclose(flipped[0], -expected, atol=1e-8)


def test_pac_spectrum_centroid_of_a_pure_tone():
    fs = 2200.0
    t = np.arange(22000) / fs
    x = 50 * np.sin(2 * np.pi * 60.0 * t)
    for mode in ("penn", "modern"):
        energy, centroid, variance, _, _ = pm.pac_spectrum_features(x, sfreq=fs, mode=mode)
        assert 55 < centroid < 65, mode
        assert energy > 0 and variance > 0
    # twice the amplitude, four times the energy, same shape
    e2, c2, *_ = pm.pac_spectrum_features(2 * x, sfreq=fs, mode="modern")
    e1, c1, *_ = pm.pac_spectrum_features(x, sfreq=fs, mode="modern")
    assert e2 == pytest.approx(4 * e1, rel=1e-9) and c2 == pytest.approx(c1, rel=1e-9)


# -- the transformer ------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def demo():
    return make_demo_trials(n_objects=3, n_trials=2, random_state=1)


def test_names_shapes_and_pipeline(demo):
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None)
    X = fx.fit_transform(demo)
    names = fx.get_feature_names_out()
    assert X.shape == (6, 34) == (len(demo), names.size)
    assert names[0] == "slide__biotac0__PDC__rise"
    assert "slide__biotac0_pac__PAC__centroid" in names
    assert "slide__biotac0__electrodes_pc3__c0" == names[11]  # interleaved as stored by Penn
    assert fx.penn_names_[11] == "slide__elec_pc3_c0"
    tdc = np.char.endswith(names.astype(str), "__TDC__time_constant")
    assert np.isfinite(X[:, ~tdc]).all()  # only an unidentifiable TDC time constant may be NaN (tested below)
    out = make_pipeline(clone(fx), StandardScaler()).fit_transform(demo)
    assert out.shape == X.shape


def test_penn_names_follow_the_stored_order():
    assert len(PENN_STATIC_NAMES) == 47
    assert PENN_STATIC_NAMES[:2] == ("pdc_rise_count_f0", "pdc_rise_count_f1")
    assert PENN_STATIC_NAMES[22:26] == ("transform_distance", "elec_pc1_c0", "elec_pc3_c0", "elec_pc1_c1")
    assert PENN_STATIC_NAMES[-1] == "elec_pc4_c5"


def test_features_are_per_trial_no_leakage(demo):
    # no statistic is learned: a trial's features do not depend on which trials were seen in fit
    fx_all = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo)
    fx_sub = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo[:2])
    np.testing.assert_array_equal(fx_all.transform(demo[4:]), fx_sub.transform(demo[4:]))


def test_offset_invariance_of_baseline_free_columns(demo):
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None, mode="modern").fit(demo)
    X = fx.transform(demo)
    from hapticlearn import TrialSet
    from hapticlearn._trial import Signal, Trial

    trials = []
    for t in demo:
        sigs = {ep: dict(m) for ep, m in t.signals.items()}
        s = sigs["slide"]["biotac0"]
        sigs["slide"]["biotac0"] = Signal(s.data + 250.0, s.sfreq, s.ch_names, s.units)
        p = sigs["slide"]["biotac0_pac"]
        sigs["slide"]["biotac0_pac"] = Signal(p.data + 40.0, p.sfreq, p.ch_names, p.units)
        trials.append(Trial(sigs, trial_id=t.trial_id, object_id=t.object_id))
    shifted = TrialSet(trials)
    Y = fx.transform(shifted)
    np.testing.assert_allclose(Y, X, rtol=1e-6, atol=1e-6)  # blind baseline (EP means) removes any offset


def test_bad_input_errors(demo):
    with pytest.raises(TypeError, match="TrialSet"):
        PHACStaticFeatures().fit(np.zeros((2, 3, 4)))
    with pytest.raises(ValueError, match="no modality 'biotac1'"):
        PHACStaticFeatures(eps=["slide"], fingers=("biotac0", "biotac1"), gripper=None).fit(demo)
    with pytest.raises(ValueError, match=r"no modality 'gripper' \(pass gripper=None"):
        PHACStaticFeatures(eps=["slide"], gripper="gripper").fit(demo)
    with pytest.raises(Exception, match="mode"):
        PHACStaticFeatures(mode="fast").fit(demo)


def test_plain_array_entry_point_rejects_bad_arguments(demo):
    # regression: a short ``baselines`` list silently dropped fingers, and a misspelt mode ran "modern"
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo)
    arrays, _ = fx._finger_arrays(demo[0], "slide", "biotac0")
    base = {"pdc": 0.0, "tac": 0.0, "tdc": 0.0, "electrodes": np.zeros(19), "pac": np.zeros(22)}
    with pytest.raises(ValueError, match="1 entries for 2 fingers"):
        penn_static_features([arrays, arrays], baselines=[base])
    with pytest.raises(ValueError, match="mode"):
        penn_static_features([arrays], mode="Penn")
    with pytest.raises(ValueError, match="blind_baseline"):
        penn_static_features([arrays], blind_baseline="mean")
    with pytest.raises(ValueError, match="mode"):
        pm.pac_spectrum_features(np.zeros(400), mode="moden")


def test_pac_error_names_trial_ep_and_modality(demo):
    trial = demo[0]
    sig = trial.signal("slide", "biotac0_pac")
    short = Signal(sig.data[:, :-7], sig.sfreq, sig.ch_names, sig.units, sig.sensor)
    signals = {ep: dict(mods) for ep, mods in trial.signals.items()}
    signals["slide"]["biotac0_pac"] = short
    bad = TrialSet([Trial(signals, trial_id=trial.trial_id, object_id=trial.object_id)])
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(bad)
    with pytest.raises(ValueError, match=f"trial {trial.trial_id!r}, EP 'slide', modality 'biotac0_pac'"):
        fx.transform(bad)
    cut = {
        ep: {m: Signal(s.data[:, : s.n_samples // 10], s.sfreq, s.ch_names) for m, s in mods.items()}
        for ep, mods in trial.signals.items()
    }  # 30 frames: too short for Penn's 50-point rise window
    short_ep = TrialSet([Trial(cut, trial_id=trial.trial_id, object_id=trial.object_id)])
    penn = PHACStaticFeatures(mode="penn", eps=["slide"], fingers=("biotac0",), gripper=None).fit(short_ep)
    with pytest.raises(ValueError, match=f"trial {trial.trial_id!r}, EP 'slide': penn PDC rise needs at least 50"):
        penn.transform(short_ep)


def test_baseline_ep_is_used_and_excluded(demo):
    from hapticlearn import TrialSet
    from hapticlearn._trial import Signal, Trial

    trials = []
    for t in demo:
        slide = t.signals["slide"]
        rest = {m: Signal(s.data[:, :100] - 7.0, s.sfreq / 1, s.ch_names) for m, s in slide.items()}
        rest["biotac0_pac"] = Signal(slide["biotac0_pac"].data[:, :2200] - 7.0, 2200.0, ("PAC",))
        trials.append(Trial({"rest": rest, "slide": dict(slide)}, trial_id=t.trial_id, object_id=t.object_id))
    ts = TrialSet(trials)
    fx = PHACStaticFeatures(fingers=("biotac0",), gripper=None, baseline_ep="rest", mode="penn").fit(ts)
    assert fx.eps_ == ["slide"]
    X = fx.transform(ts)
    pdc = ts[0].signal("slide", "biotac0").data[0]
    base = ts[0].signal("rest", "biotac0").data[0].mean()
    assert X[0, 2] == pytest.approx(pdc.max() - base, rel=1e-12)  # column 2: PDC max of the one finger


# -- the hard check: 60 raw HOLD trials against the Penn-computed stored features ----------------------
def _load_hold(shared):
    from hapticlearn.datasets import load_pr2_biotac_hold

    return load_pr2_biotac_hold(data_home=shared)


def _load_penn(shared, trial_ids):
    from hapticlearn.datasets import load_phac2_penn_features

    return load_phac2_penn_features(data_home=shared).static_features("hold").loc[list(trial_ids)]


@pytest.fixture(scope="module")
def hold_check(shared_datasets):
    trials = _load_hold(shared_datasets)
    stored = _load_penn(shared_datasets, trials.trial_ids)
    out = {}
    for blind in ("ep_mean", "zero"):
        fx = PHACStaticFeatures(mode="penn", eps=["hold"], blind_baseline=blind)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # no tool-frame height in this subset
            fx.fit(trials)
            if blind == "zero":  # only the baseline-dependent columns change: recompute them cheaply
                X = out["ep_mean"].to_numpy().copy()
                cols = [i for i, n in enumerate(PENN_STATIC_NAMES) if n.startswith(("pdc_area", "pdc_max", "tac"))]
                for r, trial in enumerate(trials):
                    for k in (0, 1):
                        a, _ = fx._finger_arrays(trial, "hold", f"biotac{k}")
                        X[r, cols[k]] = pm.trapezoid_area(a["pdc"])
                        X[r, cols[2 + k]] = a["pdc"].max()
                        X[r, cols[4 + k]] = pm.trapezoid_area(a["tac"])
            else:
                X = fx.transform(trials)
        out[blind] = pd.DataFrame(X, index=trials.trial_ids, columns=list(PENN_STATIC_NAMES))
    return trials, stored, out


def _rel(a, b):
    return np.abs(a - b) / np.abs(b)


def test_penn_mode_reproduces_baseline_free_columns(hold_check):
    trials, stored, out = hold_check
    ours = out["ep_mean"]
    assert len(ours) == 60
    for col in ("pdc_rise_count_f0", "pdc_rise_count_f1", "gripper_min", "gripper_mean", "tdc_exp_fit_f1"):
        assert _rel(ours[col], stored[col]).max() < 1e-4, col
    # TDC f0: 59/60 within 1e-4 (the spec's one outlier, kitchen_sponge_114_02, stored 3.08e8)
    bad = stored.index[_rel(ours["tdc_exp_fit_f0"], stored["tdc_exp_fit_f0"]) >= 1e-4]
    assert list(bad) == ["kitchen_sponge_114_02"]
    assert np.isnan(ours["transform_distance"]).all()  # no tool-frame height in the HOLD subset


def test_penn_mode_electrode_coefficients_up_to_sign(hold_check):
    trials, stored, out = hold_check
    ours = out["ep_mean"]
    n_ok = 0
    for pc in range(1, 5):
        cols = [f"elec_pc{pc}_c{j}" for j in range(6)]
        a, b = ours[cols].to_numpy(), stored[cols].to_numpy()
        err = np.minimum(_rel(a, b).max(axis=1), _rel(-a, b).max(axis=1))
        n_ok += int((err < 1e-4).sum())
    # of 240 component fits, the rest diverge numerically in the capped Nelder–Mead (spec §4.7: 222 to 1e-3)
    assert n_ok >= 190, n_ok


def test_penn_mode_blind_baseline_dependent_columns(hold_check):
    trials, stored, out = hold_check
    for k in (0, 1):
        for s in ("energy", "sc", "sv", "ss", "sk"):
            col = f"pac_{s}_f{k}"
            assert np.corrcoef(out["ep_mean"][col], stored[col])[0, 1] >= 0.98, col
            assert np.median(_rel(out["ep_mean"][col], stored[col])) < 0.03, col
        for col in (f"pdc_area_f{k}", f"pdc_max_f{k}", f"tac_area_f{k}"):
            assert np.corrcoef(out["zero"][col], stored[col])[0, 1] >= 0.98, col
    # the fixture's shortcut for blind_baseline="zero" equals the transformer's own output
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        direct = PHACStaticFeatures(mode="penn", eps=["hold"], blind_baseline="zero").fit_transform(trials[:2])
    np.testing.assert_allclose(direct, out["zero"].to_numpy()[:2], rtol=1e-12, equal_nan=True)


def test_penn_area_formula_consistent_with_stored_max(hold_check, shared_datasets):
    # the baseline implied by the stored PDC max predicts the stored PDC area (spec §5)
    trials, stored, _ = hold_check
    fx = PHACStaticFeatures(mode="penn", eps=["hold"]).fit(trials)
    for trial in trials[:20]:
        a, _ = fx._finger_arrays(trial, "hold", "biotac0")
        b = a["pdc"].max() - stored.loc[trial.trial_id, "pdc_max_f0"]
        assert 850 < b < 950
        area = pm.trapezoid_area(a["pdc"] - b)
        assert area == pytest.approx(stored.loc[trial.trial_id, "pdc_area_f0"], rel=1e-9)


def test_modern_features_end_to_end_on_biotac_slide(shared_datasets):
    from hapticlearn.datasets import load_biotac_slide

    trials = load_biotac_slide(data_home=shared_datasets, materials=[1, 20], trials=[1, 2])
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None)
    X = fx.fit_transform(trials)
    tdc = list(fx.get_feature_names_out()).index("slide__biotac0__TDC__time_constant")
    assert X.shape == (4, 34) and np.isfinite(np.delete(X, tdc, axis=1)).all()
    tau = X[:, tdc]
    # least squares with a bounded time constant: no negative or runaway values; NaN where it ran onto a bound
    assert ((tau > 0) | np.isnan(tau)).all() and np.nanmax(tau) < 100 * 8.0


# -- which modalities a TrialSet has, and quality flags ------------------------------------------
def _tactile_only(trials, fingers=("biotac0",)):
    """``trials`` with only the named BioTac modalities (and their PAC): no gripper, no kinematics."""
    keep = {m for f in fingers for m in (f, f"{f}_pac")}
    return TrialSet([
        Trial({ep: {m: s for m, s in sigs.items() if m in keep} for ep, sigs in t.signals.items()},
              object_id=t.object_id, trial_id=t.trial_id)
        for t in trials
    ])


def test_auto_finds_the_fingers_and_drops_a_missing_gripper(demo):
    tactile = _tactile_only(demo)
    fx = PHACStaticFeatures(eps=["slide"]).fit(tactile)
    assert fx.fingers_ == ("biotac0",) and fx.gripper_ is None
    assert fx.transform(tactile).shape == (len(demo), 34)  # 10 per finger + 24 electrodes, no gripper columns
    assert not any("gripper" in n for n in fx.get_feature_names_out())


def test_auto_column_counts_per_ep():
    from hapticlearn.sim import simulate

    trials = simulate("phac", size="tiny", random_state=0, verbose=False)[:2]
    ep = trials.eps[0]
    both = PHACStaticFeatures(eps=[ep]).fit(trials)
    assert both.fingers_ == ("biotac0", "biotac1") and both.gripper_ == "gripper"
    assert len(both.get_feature_names_out()) == 47  # the stored Penn layout
    assert len(PHACStaticFeatures(eps=[ep], gripper=None).fit(trials).get_feature_names_out()) == 44
    assert len(PHACStaticFeatures(eps=[ep], fingers=("biotac1",)).fit(trials).get_feature_names_out()) == 37


def test_auto_without_any_biotac_is_a_clear_error(demo):
    no_biotac = TrialSet([Trial({"slide": {}}, object_id="a", trial_id="a1")])
    with pytest.raises(ValueError, match="no BioTac modality found"):
        PHACStaticFeatures(eps=["slide"]).fit(no_biotac)


def test_flat_or_linear_temperature_gives_nan_time_constant_not_the_bound():
    t = np.arange(1000) / 100
    rng = np.random.default_rng(0)
    assert np.isnan(pm.modern_tdc_time_constant(2000 + rng.normal(0, 1, 1000), 100))  # flat + noise
    assert np.isnan(pm.modern_tdc_time_constant(2000 + 0.5 * t, 100))  # a line: tau -> infinity
    assert np.isnan(pm.modern_tdc_time_constant(np.full(1000, 2000.0), 100))  # constant
    tau = pm.modern_tdc_time_constant(2000 + 30 * np.exp(-t / 2) + rng.normal(0, 0.1, 1000), 100)
    assert tau == pytest.approx(2.0, rel=0.01)  # a real exponential is still found


def test_unidentified_time_constants_are_reported(demo):
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo)
    tdc = np.char.endswith(fx.get_feature_names_out().astype(str), "__TDC__time_constant")
    with pytest.warns(RuntimeWarning, match=r"TDC time constant could not be identified for \d+ of 6"):
        X = fx.transform(demo)
    assert np.isnan(X[:, tdc]).any()
