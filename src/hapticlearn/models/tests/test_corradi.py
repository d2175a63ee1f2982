"""Tests of Corradi et al.'s touch model (kernel density + sequential Bayes) and vision model (SVM + Platt)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.special import logsumexp
from scipy.stats import norm
from sklearn.base import clone

from hapticlearn.models import CorradiTouchClassifier, CorradiVisionClassifier, platt_scaling
from hapticlearn.models._corradi import touch_sequences


def _two_blobs(n=30, d=4, shift=1.5, seed=0):
    rng = np.random.default_rng(seed)
    X = np.r_[rng.normal(0, 1, (n, d)), rng.normal(shift, 1, (n, d))]
    return X, np.repeat(["a", "b"], n)


# -- touch model ------------------------------------------------------------------------------------


def test_touch_likelihood_matches_hand_computed_kde():
    X = np.array([[0.0], [2.0], [5.0]])
    y = np.array([0, 0, 1])
    clf = CorradiTouchClassifier(n_components=None, reg=0.0).fit(X, y)
    sd = np.sqrt(np.var([0.0, 2.0, 5.0], ddof=1))  # W: the covariance of the whole training set
    t = 1.0
    expected = [np.log((norm.pdf(t, 0, sd) + norm.pdf(t, 2, sd)) / 2), np.log(norm.pdf(t, 5, sd))]
    np.testing.assert_allclose(clf.touch_log_likelihood([[t]])[0], expected, rtol=1e-12)
    np.testing.assert_allclose(clf.covariance_, [[sd**2]])


def test_sequential_accumulation_equals_batch_product():
    X, y = _two_blobs()
    clf = CorradiTouchClassifier(n_components=3).fit(X, y)
    touches = np.random.default_rng(1).normal(0.7, 1, (6, 4))
    lik = np.exp(clf.touch_log_likelihood(touches))  # P(t_j | C)
    batch = lik.prod(axis=0) * 0.5  # uniform prior
    batch /= batch.sum()
    np.testing.assert_allclose(clf.predict_proba(touches[None])[0], batch, rtol=1e-10)
    staged = list(clf.staged_predict_proba(touches[None]))
    assert len(staged) == 6
    np.testing.assert_allclose(staged[-1][0], batch, rtol=1e-10)
    # each stage is the product over that prefix
    for m, P in enumerate(staged, start=1):
        prefix = lik[:m].prod(axis=0)
        np.testing.assert_allclose(P[0], prefix / prefix.sum(), rtol=1e-10)


def test_sequences_of_different_lengths_and_nan_padding():
    X, y = _two_blobs()
    clf = CorradiTouchClassifier(n_components=None).fit(X, y)
    rng = np.random.default_rng(2)
    a, b = rng.normal(0, 1, (3, 4)), rng.normal(1.5, 1, (1, 4))
    as_list = clf.predict_proba([a, b])
    padded = np.full((2, 3, 4), np.nan)
    padded[0], padded[1, :1] = a, b
    np.testing.assert_allclose(clf.predict_proba(padded), as_list)
    np.testing.assert_allclose(as_list[1], clf.predict_proba(b)[0])  # 2-D input = one touch per case
    # MultimodalArrays: the touch modality is read; a missing one is named
    from hapticlearn import MultimodalArrays

    both = MultimodalArrays({"touch": padded, "vision": np.zeros((2, 5))})
    np.testing.assert_allclose(clf.predict_proba(both), as_list)
    assert [len(s) for s in touch_sequences(both)] == [3, 1]
    with pytest.raises(KeyError, match="no modality 'touch'"):
        touch_sequences({"vision": np.zeros((2, 5))})


def test_many_touches_stay_finite_in_log_space():
    X, y = _two_blobs()
    clf = CorradiTouchClassifier(n_components=None).fit(X, y)
    touches = np.random.default_rng(3).normal(0.75, 1, (1, 3000, 4))
    P = clf.predict_proba(touches)
    assert np.all(np.isfinite(P)) and np.isclose(P.sum(), 1.0)
    assert np.all(np.isfinite(clf.predict_log_proba(touches)))


def test_empirical_prior_and_case_without_touches():
    X, y = _two_blobs()
    X, y = X[:40], y[:40]  # 30 of class a, 10 of class b
    clf = CorradiTouchClassifier(n_components=None, prior="empirical").fit(X, y)
    np.testing.assert_allclose(clf.predict_proba([None])[0], [0.75, 0.25])
    np.testing.assert_allclose(np.exp(clf.class_log_prior_), [0.75, 0.25])


def test_loo_bandwidth_is_calibrated_on_training_data_only():
    X, y = _two_blobs(n=40, shift=0.8, seed=4)  # heavily overlapping classes
    clf = CorradiTouchClassifier(n_components=None, bandwidth="loo").fit(X, y)
    assert clf.bandwidth_ in clf.bandwidth_grid
    # the leave-one-out choice has a smaller held-out log-loss than the paper's bandwidth 1
    Xt, yt = _two_blobs(n=500, shift=0.8, seed=5)
    paper = CorradiTouchClassifier(n_components=None).fit(X, y)

    def log_loss(model):
        P = model.predict_proba(Xt)
        return -np.mean(np.log(P[np.arange(len(yt)), np.searchsorted(model.classes_, yt)]))

    assert log_loss(clf) < log_loss(paper)


def test_touch_model_few_samples_and_errors():
    clf = CorradiTouchClassifier().fit([[0.0, 1.0]], ["x"])  # one touch: identity covariance, one class
    np.testing.assert_allclose(clf.predict_proba([[3.0, 3.0]]), [[1.0]])
    fitted = CorradiTouchClassifier(n_components=20).fit(*_two_blobs(n=3))
    assert fitted.pca_.n_components_ == 4  # clipped to min(n_samples - 1, n_features)
    with pytest.raises(ValueError, match="features"):
        fitted.predict_proba(np.zeros((1, 2, 3)))
    assert clone(fitted).get_params() == fitted.get_params()


# -- Platt scaling and the vision model -------------------------------------------------------------


def test_platt_scaling_recovers_the_generating_sigmoid():
    rng = np.random.default_rng(0)
    s = rng.normal(0, 2, 40_000)
    A, B = -1.5, 0.3
    y = rng.random(s.size) < 1 / (1 + np.exp(A * s + B))
    A_hat, B_hat = platt_scaling(s, y)
    assert abs(A_hat - A) < 0.05 and abs(B_hat - B) < 0.05


def test_platt_scaling_separable_scores_are_finite():
    A, B = platt_scaling([-3, -2, -1, 1, 2, 3], [0, 0, 0, 1, 1, 1])
    assert np.isfinite(A) and np.isfinite(B) and A < 0


def test_platt_scaling_is_scikit_learns_sigmoid():
    """The kept fast Platt fit gives scikit-learn's sigmoid calibration (see its docstring for why it is kept)."""
    from sklearn.calibration import _sigmoid_calibration

    rng = np.random.default_rng(0)
    for n in (20, 60, 300):
        y = rng.random(n) < 0.2
        s = rng.normal(np.where(y, 1.0, -1.0), 1.0)
        mine, theirs = platt_scaling(s, y), _sigmoid_calibration(s, y.astype(int))
        p_mine, p_theirs = (1 / (1 + np.exp(a * s + b)) for a, b in (mine, theirs))
        np.testing.assert_allclose(p_mine, p_theirs, atol=1e-6)


def test_vision_probabilities_are_calibrated_on_a_synthetic_problem():
    from sklearn.calibration import CalibratedClassifierCV
    from sklearn.svm import SVC

    rng = np.random.default_rng(0)
    n = 300
    y = rng.integers(0, 2, n)
    X = rng.normal(y[:, None] * 1.2, 1.0, (n, 2))
    clf = CorradiVisionClassifier(C=0.1, random_state=0).fit(X, y)
    y_test = rng.integers(0, 2, 6000)
    X_test = rng.normal(y_test[:, None] * 1.2, 1.0, (6000, 2))
    p = clf.predict_proba(X_test)[:, 1]
    # reliability: in every well-filled bin the observed frequency matches the forecast
    bins = np.clip((p * 5).astype(int), 0, 4)
    checked = 0
    for b in range(5):
        in_bin = bins == b
        if in_bin.sum() >= 200:
            assert abs(p[in_bin].mean() - y_test[in_bin].mean()) < 0.07, b
            checked += 1
    assert checked >= 3
    # close to the Bayes posterior of the two Gaussians, and to scikit-learn's sigmoid calibration
    true = 1 / (1 + np.exp(-(1.2 * X_test.sum(axis=1) - 1.44)))
    assert np.mean(np.abs(p - true)) < 0.09
    reference = CalibratedClassifierCV(SVC(C=0.1), method="sigmoid", cv=3).fit(X, y).predict_proba(X_test)[:, 1]
    assert np.mean(np.abs(p - reference)) < 0.03
    assert np.mean((p - y_test) ** 2) < np.mean((true - y_test) ** 2) + 0.01  # Brier near the optimum


def test_vision_multiclass_shapes_and_single_class():
    rng = np.random.default_rng(1)
    y = np.repeat([3, 1, 2], 12)
    X = rng.normal(y[:, None], 0.3, (36, 5))
    clf = CorradiVisionClassifier(random_state=0).fit(X, y)
    P = clf.predict_proba(X)
    assert P.shape == (36, 3)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    np.testing.assert_array_equal(clf.classes_, [1, 2, 3])
    assert clf.score(X, y) > 0.9
    assert clf.platt_.shape == (3, 2) and np.all(clf.platt_[:, 0] < 0)
    single = CorradiVisionClassifier().fit(X[:5], ["only"] * 5)
    np.testing.assert_array_equal(single.predict(X[:2]), ["only", "only"])


def test_vision_platt_cv_none_uses_training_scores():
    X, y = _two_blobs(n=20)
    a = CorradiVisionClassifier(platt_cv=None).fit(X, y)
    b = CorradiVisionClassifier(platt_cv=None).fit(X, y)
    np.testing.assert_allclose(a.platt_, b.platt_)  # no randomness without folds
    assert np.isclose(logsumexp(np.log(a.predict_proba(X[:1]))), 0.0)
