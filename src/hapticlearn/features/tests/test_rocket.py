"""RocketFeatures: TrialSet stacking, short-series handling, train-only fitting."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn.sim import make_demo_trials

pytest.importorskip("aeon")

from hapticlearn.features import RocketFeatures


@pytest.fixture(scope="module")
def demo():
    return make_demo_trials(n_objects=2, n_trials=3, random_state=0)


def test_minirocket_on_trialsets_shapes_names(demo):
    rf = RocketFeatures(n_kernels=84, eps=["slide"], modalities=["biotac0_pac"], n_timepoints=50, random_state=0)
    X = rf.fit_transform(demo)
    assert X.shape == (6, 84) and rf.get_feature_names_out()[0] == "minirocket__k0"
    np.testing.assert_allclose(rf.transform(demo), X)  # deterministic once fitted
    assert rf.channel_names_ == ["slide/biotac0_pac/PAC"]


def test_short_series_are_lengthened():
    X = np.random.default_rng(0).normal(size=(6, 2, 5))  # shorter than the 9-point kernels
    for short in ("pad", "resample"):
        rf = RocketFeatures(variant="multirocket", n_kernels=84, short=short, random_state=0).fit(X)
        assert rf.n_timepoints_ == 5
        out = rf.transform(X)
        assert out.shape[0] == 6 and np.isfinite(out).all()


def test_fit_depends_on_training_cases_only():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(10, 1, 30)) + np.arange(10)[:, None, None]
    sub = RocketFeatures(n_kernels=84, random_state=0).fit(X[:4])
    full = RocketFeatures(n_kernels=84, random_state=0).fit(X)
    assert not np.allclose(sub.transform(X[4:]), full.transform(X[4:]))  # biases come from the fit cases
    with pytest.raises(ValueError, match="channels"):
        full.transform(rng.normal(size=(2, 3, 30)))


def test_arrays_of_another_length_are_resampled_not_cut():
    # regression: a test array longer than the training length used to lose its tail
    rng = np.random.default_rng(2)
    X = np.cumsum(rng.normal(size=(6, 1, 20)), axis=2)
    rf = RocketFeatures(n_kernels=84, random_state=0).fit(X)
    fine = np.linspace(0.0, 1.0, 40)
    long = np.stack([[np.interp(fine, np.linspace(0.0, 1.0, 20), case[0])] for case in X])
    back = np.stack([[np.interp(np.linspace(0.0, 1.0, 20), fine, case[0])] for case in long])
    np.testing.assert_allclose(rf.transform(long), rf.transform(back))
    assert not np.allclose(rf.transform(long), rf.transform(long[:, :, :20]))
