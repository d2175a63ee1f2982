"""MultiRocket through RocketFeatures and make_classifier: shapes, names, seeding, short series, a planted signal."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn.sim import make_demo_trials

pytest.importorskip("aeon")

from hapticlearn.features import RocketFeatures
from hapticlearn.features._rocket import MIN_ROCKET_LENGTH
from hapticlearn.models import make_classifier

# aeon's MultiRocket: 84 kernels x 4 pooling operators x 2 representations (the series and its first difference)
N_FEATURES_84 = 84 * 4 * 2


def _multi(**params) -> RocketFeatures:
    return RocketFeatures(variant="multirocket", **{"n_kernels": 84, "random_state": 0, **params})


@pytest.fixture(scope="module")
def demo():
    return make_demo_trials(n_objects=2, n_trials=3, random_state=0)


@pytest.fixture(scope="module")
def series():
    return np.random.default_rng(0).normal(size=(6, 2, 40))


def test_multirocket_on_trialsets_shapes_names(demo):
    rf = _multi(eps=["slide"], modalities=["biotac0_pac"], n_timepoints=50)
    X = rf.fit_transform(demo)
    assert X.shape == (6, N_FEATURES_84) and np.isfinite(X).all()
    names = rf.get_feature_names_out()
    assert len(names) == N_FEATURES_84 == rf.n_features_out_
    assert names[0] == "multirocket__k0" and names[-1] == f"multirocket__k{N_FEATURES_84 - 1}"
    assert rf.channel_names_ == ["slide/biotac0_pac/PAC"] and rf.n_timepoints_ == 50
    np.testing.assert_array_equal(rf.transform(demo), X)  # deterministic once fitted


def test_multirocket_features_per_kernel_not_per_channel(series):
    one = _multi().fit(series[:, :1])
    two = _multi().fit(series)
    assert one.n_features_out_ == two.n_features_out_ == N_FEATURES_84
    assert _multi(n_kernels=168).fit(series).n_features_out_ == 2 * N_FEATURES_84
    assert (
        _multi().fit(series).n_features_out_ != RocketFeatures(n_kernels=84, random_state=0).fit(series).n_features_out_
    )


def test_multirocket_is_determined_by_its_seed(series):
    a = _multi(random_state=3).fit(series).transform(series)
    b = _multi(random_state=3).fit(series).transform(series)
    c = _multi(random_state=4).fit(series).transform(series)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("length", [1, 5])
def test_short_series_match_explicit_lengthening(length):
    X = np.random.default_rng(1).normal(size=(6, 2, length))  # shorter than the 9-point kernels
    padded = np.repeat(X[:, :, -1:], MIN_ROCKET_LENGTH - length, axis=2)
    padded = np.concatenate([X, padded], axis=2)
    old, new = np.linspace(0, 1, length), np.linspace(0, 1, MIN_ROCKET_LENGTH)
    resampled = (
        np.repeat(X, MIN_ROCKET_LENGTH, axis=2)
        if length == 1
        else np.stack([[np.interp(new, old, ch) for ch in case] for case in X])
    )
    outs = {}
    for short, explicit in (("pad", padded), ("resample", resampled)):
        rf = _multi(short=short).fit(X)
        assert rf.n_timepoints_ == length  # the recorded length is the data's, lengthening is internal
        outs[short] = rf.transform(X)
        assert outs[short].shape == (6, N_FEATURES_84) and np.isfinite(outs[short]).all()
        # same as lengthening by hand and fitting the 9-point series with the same seed
        np.testing.assert_allclose(outs[short], _multi().fit(explicit).transform(explicit), rtol=1e-10, atol=1e-10)
    if length == 1:  # a constant series: padding and resampling agree
        np.testing.assert_allclose(outs["pad"], outs["resample"])
    else:
        assert not np.allclose(outs["pad"], outs["resample"])


def test_make_classifier_multirocket_learns_a_planted_frequency():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 1, 60)
    y = np.repeat([0, 1], 20)
    freq = np.where(y == 1, 9.0, 3.0)
    X = np.sin(2 * np.pi * freq[:, None] * t + rng.uniform(0, 2 * np.pi, size=(40, 1)))
    X = (X + 0.3 * rng.normal(size=X.shape))[:, None, :]
    train = np.arange(40) % 4 != 0
    clf = make_classifier("multirocket", random_state=0, n_kernels=84)
    rocket = clf.named_steps["rocket"]
    assert isinstance(rocket, RocketFeatures) and rocket.variant == "multirocket" and rocket.n_kernels == 84
    pred = clf.fit(X[train], y[train]).predict(X[~train])
    assert (pred == y[~train]).mean() >= 0.9
    again = make_classifier("multirocket", random_state=0, n_kernels=84).fit(X[train], y[train])
    np.testing.assert_array_equal(again.decision_function(X), clf.decision_function(X))


def test_bad_variant_is_refused(series):
    with pytest.raises(ValueError, match="variant"):
        RocketFeatures(variant="hydra", n_kernels=84).fit(series)
