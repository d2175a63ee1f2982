"""Parallel feature extraction: same numbers for any n_jobs and backend; the vectorised TDC fit equals the scalar one.

The default suite runs the workers as threads (``joblib.parallel_config(backend="threading")``: real concurrency,
no process start-up); the loky process pool is in the ``slow`` tests, the Dask cluster in
``evaluation/tests/test_dask.py``.
"""

from __future__ import annotations

import warnings

import joblib
import numpy as np
import pytest

from hapticlearn import TrialSet
from hapticlearn.features import PHACStaticFeatures, ZernikeMoments
from hapticlearn.features import _phac_math as pm
from hapticlearn.features import _phac_static as ps
from hapticlearn.sim import make_demo_trials


@pytest.fixture(scope="module")
def demo():
    return make_demo_trials(n_objects=3, n_trials=1, random_state=3)


def _series(rng: np.random.Generator) -> list[np.ndarray]:
    """Simulated TDC traces: exponentials of many time constants and noise levels, three lengths, edge cases."""
    out = []
    for n in (1000, 1000, 300):
        t = np.arange(n) / 100.0
        for tau, noise in zip(rng.uniform(0.05, 30.0, 12), rng.uniform(0.0, 2.0, 12)):
            out.append(1980.0 + rng.uniform(-40, 40) * np.exp(-t / tau) + rng.normal(0.0, noise, n))
    t = np.arange(1000) / 100.0
    out += [2000 + rng.normal(0, 1, 1000), 2000 + 0.5 * t, np.full(1000, 2000.0), np.ones(3), 5 - 2 * np.exp(-t / 2)]
    return out


def _assert_same_fit(ys, sfreq):
    scalar = np.array([pm.modern_tdc_time_constant(y, sfreq) for y in ys])
    vector = pm.modern_tdc_time_constants(ys, sfreq)
    np.testing.assert_array_equal(np.isnan(vector), np.isnan(scalar))  # the same fits run onto a bound
    # Brent stops ~1e-8 from the minimum in log tau, Newton at it: they differ where the residual is flat
    # (at most 6e-6 on the 1000 real biotac-slide trials, the residuals equal to 1e-15)
    np.testing.assert_allclose(vector, scalar, rtol=1e-5)
    return vector


def test_vectorised_tdc_fit_equals_the_scalar_one_on_simulated_traces():
    ys = _series(np.random.default_rng(0))
    tau = _assert_same_fit(ys, 100.0)
    assert np.isnan(tau[-5:-1]).all() and tau[-1] == pytest.approx(2.0, rel=1e-9)  # flat, line, constant, short
    assert np.isfinite(tau[:36]).sum() >= 30
    # a row's value does not depend on the batch it is fitted in (the batches of a transform are fixed anyway)
    parts = np.concatenate([pm.modern_tdc_time_constants(ys[i : i + 5], 100.0) for i in range(0, len(ys), 5)])
    np.testing.assert_array_equal(parts, tau)


def test_vectorised_tdc_fit_equals_the_scalar_one_on_real_biotac_slide(shared_datasets):
    from hapticlearn.datasets import load_biotac_slide

    trials = load_biotac_slide(data_home=shared_datasets, materials=[1, 5, 20], trials=[1, 2, 3])
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(trials)
    ys = [fx._finger_arrays(t, "slide", "biotac0")[0]["tdc"] for t in trials]
    assert len(ys) == 9
    _assert_same_fit(ys, trials[0].signal("slide", "biotac0").sfreq)


def test_modern_features_use_the_vectorised_fit(demo):
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        X = fx.transform(demo)
    col = list(fx.get_feature_names_out()).index("slide__biotac0__TDC__time_constant")
    for trial, tau in zip(demo, X[:, col]):
        arrays, _ = fx._finger_arrays(trial, "slide", "biotac0")
        scalar = pm.modern_tdc_time_constant(arrays["tdc"], trial.signal("slide", "biotac0").sfreq)
        assert np.isnan(tau) == np.isnan(scalar) and (np.isnan(tau) or tau == pytest.approx(scalar, rel=1e-6))


@pytest.mark.parametrize("mode", ["modern", pytest.param("penn", marks=pytest.mark.slow)])
def test_static_features_are_bitwise_the_same_for_any_n_jobs(demo, mode, monkeypatch):
    monkeypatch.setattr(ps, "TRIALS_PER_TASK", 1)  # a batch per trial
    trials = demo if mode == "modern" else demo[:2]  # penn: ~0.2-0.7 s of Nelder-Mead per trial
    fx = PHACStaticFeatures(mode=mode, eps=["slide"], fingers=("biotac0",), gripper=None).fit(trials)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        serial = fx.transform(trials)
        with joblib.parallel_config(backend="threading"):
            parallel = fx.set_params(n_jobs=2).transform(trials)
    assert serial.shape == (len(trials), 34) and np.isfinite(serial[:, :9]).all()
    np.testing.assert_array_equal(parallel, serial)


def test_warnings_of_workers_are_raised_once_in_the_caller(demo, monkeypatch):
    monkeypatch.setattr(ps, "TRIALS_PER_TASK", 1)
    flat = TrialSet([_flat_tdc(t) for t in demo])  # every TDC constant: no time constant, NaN
    fx = PHACStaticFeatures(eps=["slide"], fingers=("biotac0",), gripper="gripper", n_jobs=2)
    fx.fit(flat)
    with joblib.parallel_config(backend="threading"), warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        X = fx.transform(flat)
    messages = [str(w.message) for w in caught]
    assert sum("no tool-frame height (z) in EP 'slide'" in m for m in messages) == 1  # raised in 3 batches, once here
    assert any("3 of 3 finger-EPs" in m for m in messages)
    assert np.isnan(X[:, list(fx.get_feature_names_out()).index("slide__biotac0__TDC__time_constant")]).all()


def _flat_tdc(trial):
    from hapticlearn._trial import Signal, Trial

    signals = {ep: dict(sigs) for ep, sigs in trial.signals.items()}
    sig = signals["slide"]["biotac0"]
    data = sig.data.copy()
    data[sig.ch_names.index("TDC")] = 2000.0
    signals["slide"]["biotac0"] = Signal(data, sig.sfreq, sig.ch_names)
    n = data.shape[1]  # a gripper aperture without a height channel: the travel column warns
    signals["slide"]["gripper"] = Signal(np.linspace(0.08, 0.05, n)[None, :], sig.sfreq, ["aperture"])
    return Trial(signals, object_id=trial.object_id, trial_id=trial.trial_id)


@pytest.mark.parametrize("center", [None, "mass"])
def test_zernike_is_bitwise_the_same_for_any_n_jobs(center):
    images = np.random.default_rng(0).random((70, 33, 33)) + 0.1  # two batches: 64 and 6
    z = ZernikeMoments(degree=8, center=center, normalise="sum")
    serial = z.fit_transform(images)
    with joblib.parallel_config(backend="threading"):
        parallel = z.set_params(n_jobs=2).fit_transform(images)
    assert serial.shape == (70, 25)
    np.testing.assert_array_equal(parallel, serial)
    assert serial[:, 0] == pytest.approx(1 / np.pi, rel=1e-12)  # A_00 of a mass-normalised image


def test_bag_of_visual_words_is_the_same_for_any_n_jobs():
    pytest.importorskip("cv2")
    from skimage import data

    from hapticlearn.features import BagOfVisualWords

    sources = [data.camera(), data.coins(), data.brick(), data.gravel(), data.moon()]
    images = [src[r : r + 96, c : c + 96] for src in sources for r in (0, 96) for c in (0, 96)][:17]  # 16 + 1
    bovw = BagOfVisualWords(n_words=8, max_keypoints=30, random_state=0)
    serial = bovw.fit_transform(images)
    with joblib.parallel_config(backend="threading"):
        parallel = bovw.set_params(n_jobs=2).fit_transform(images)
    np.testing.assert_array_equal(parallel, serial)
    assert serial.shape == (17, 8) and np.allclose(serial[serial.sum(axis=1) > 0].sum(axis=1), 1.0)


def test_rocket_fit_transform_stacks_a_trialset_once(demo, monkeypatch):
    from hapticlearn.features import _rocket

    class Kernels:  # stands in for aeon's MiniRocket: the stacked series themselves are the "features"
        def __init__(self, **params):
            self.params = params

        def fit(self, data):
            return self

        def transform(self, data):
            return data.reshape(len(data), -1)

    calls = []
    real = TrialSet.to_array

    def counting(self, *args, **kwargs):
        calls.append(kwargs.get("n_timepoints"))
        return real(self, *args, **kwargs)

    monkeypatch.setattr(_rocket, "_import_rocket", lambda variant: Kernels)
    monkeypatch.setattr(TrialSet, "to_array", counting)
    rocket = _rocket.RocketFeatures(n_kernels=84, eps=["slide"], modalities=["biotac0"], random_state=0)
    once = rocket.fit_transform(demo)
    assert len(calls) == 1
    assert rocket.n_features_in_ == 22 and rocket.n_timepoints_ == 300 and once.shape == (3, 22 * 300)
    np.testing.assert_array_equal(rocket.transform(demo), once)  # the stacking transform does on its own


@pytest.mark.slow
def test_rocket_features_do_not_depend_on_n_jobs(demo):
    pytest.importorskip("aeon")
    from hapticlearn.features import RocketFeatures

    params = dict(n_kernels=84, eps=["slide"], modalities=["biotac0"], random_state=0)
    serial = RocketFeatures(**params).fit_transform(demo)
    np.testing.assert_array_equal(RocketFeatures(**params, n_jobs=2).fit_transform(demo), serial)


@pytest.mark.slow
def test_penn_features_on_loky_processes_equal_the_serial_run(demo, monkeypatch):
    monkeypatch.setattr(ps, "TRIALS_PER_TASK", 1)
    fx = PHACStaticFeatures(mode="penn", eps=["slide"], fingers=("biotac0",), gripper=None).fit(demo)
    serial = fx.transform(demo)
    np.testing.assert_array_equal(fx.set_params(n_jobs=2).transform(demo), serial)
