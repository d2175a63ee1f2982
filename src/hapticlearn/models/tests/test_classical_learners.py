"""Every classical learner on small seeded data: it learns a planted signal, respects the estimator contract."""

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from hapticlearn.models import (
    AdjectiveChainClassifier,
    DynamicHMMClassifier,
    HMMLikelihoods,
    LinearSVMCV,
    PerLabelClassifier,
    SafeBinaryClassifier,
    StaticAllEPsClassifier,
    StaticBestEPClassifier,
    channel_groups_from_names,
    ep_columns_from_names,
    make_classifier,
)

RNG = np.random.default_rng(0)
GROUPS = np.repeat(np.arange(24), 4)
Y = (GROUPS % 3 == 0).astype(int)  # 8 positive objects of 24
# EP "squeeze" (cols 0-3) carries the label; EP "slide" (cols 4-7) is noise
X = RNG.normal(size=(96, 8))
X[:, :2] += 4.0 * Y[:, None]
EP_COLS = {"squeeze": [0, 1, 2, 3], "slide": [4, 5, 6, 7]}
TINY_GRID = {"n_estimators": [20], "learning_rate": [0.2], "max_depth": [1, 2]}


def _split():
    test = np.isin(GROUPS, [0, 1, 2, 3, 4, 5])
    return ~test, test


def test_static_best_ep_picks_the_informative_ep_on_training_objects():
    train, test = _split()
    m = StaticBestEPClassifier(EP_COLS, param_grid=TINY_GRID, cv=3, random_state=0)
    m.fit(X[train], Y[train], groups=GROUPS[train])
    assert m.best_ep_ == "squeeze"
    assert m.validation_f1_["squeeze"] > m.validation_f1_["slide"]
    assert set(m.best_params_) == {"n_estimators", "learning_rate", "max_depth"}
    assert (m.predict(X[test]) == Y[test]).mean() >= 0.9
    assert m.predict_proba(X[test]).shape == (test.sum(), 2)
    again = clone(m).fit(X[train], Y[train], groups=GROUPS[train])
    np.testing.assert_array_equal(again.predict_proba(X), m.predict_proba(X))  # seeded
    assert m.get_params()["ep_columns"] is EP_COLS and clone(m).get_params()["ep_columns"] == EP_COLS


def test_static_all_eps_and_errors():
    train, test = _split()
    m = StaticAllEPsClassifier(param_grid=TINY_GRID, random_state=0).fit(X[train], Y[train], groups=GROUPS[train])
    assert (m.predict(X[test]) == Y[test]).mean() >= 0.9
    with pytest.raises(NotFittedError):
        StaticAllEPsClassifier().predict(X)
    with pytest.raises(ValueError, match="0/1"):
        StaticAllEPsClassifier().fit(X, GROUPS)
    with pytest.raises(ValueError, match="out of range"):
        StaticBestEPClassifier({"a": [99]}, param_grid=TINY_GRID).fit(X, Y)
    bad = X.copy()
    bad[3, 2] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        StaticAllEPsClassifier().fit(bad, Y)
    assert ep_columns_from_names(["squeeze/a", "hold/b", "squeeze/c"]) == {"squeeze": [0, 2], "hold": [1]}


def _sequences():
    """Positives follow a slow rising wave in channels 0-1, negatives are noise."""
    t = np.linspace(0, 1, 40)
    X3 = RNG.normal(scale=0.3, size=(96, 4, 40))
    X3[Y == 1, 0] += np.sin(2 * np.pi * t) * 2
    X3[Y == 1, 1] += t * 3
    return X3


def test_hmm_likelihoods_are_higher_for_positives():
    X3 = _sequences()
    train, test = _split()
    hmm = HMMLikelihoods(
        {"squeeze/biotac0": [0, 1], "squeeze/other": [2, 3]},
        n_timepoints=10,
        n_symbols=4,
        n_states=3,
        n_iter=20,
        random_state=0,
    )
    F = hmm.fit(X3[train], Y[train]).transform(X3[test])
    assert F.shape == (test.sum(), 2)
    assert F[Y[test] == 1, 0].mean() > F[Y[test] == 0, 0].mean()
    assert list(hmm.get_feature_names_out()) == ["hmm_loglik/squeeze/biotac0", "hmm_loglik/squeeze/other"]
    with pytest.raises(ValueError, match="3-D"):
        hmm.fit(X, Y)
    assert channel_groups_from_names(["s/b/c1", "s/b/c2", "h/b/c1"]) == {"s/b": [0, 1], "h/b": [2]}


def test_dynamic_learner_end_to_end():
    X3 = _sequences()
    train, test = _split()
    m = DynamicHMMClassifier(
        {"g": [0, 1], "h": [2, 3]},
        n_timepoints=10,
        n_symbols=4,
        n_states=3,
        n_iter=20,
        C_grid=(0.1, 1.0),
        random_state=0,
    )
    m.fit(X3[train], Y[train], groups=GROUPS[train])
    assert m.best_C_ in (0.1, 1.0)
    assert (m.predict(X3[test]) == Y[test]).mean() >= 0.8


@pytest.mark.parametrize("name", ["svm", "knn", "random_forest", "logistic_regression"])
def test_baselines_learn_the_signal(name):
    train, test = _split()
    m = make_classifier(name, random_state=0).fit(X[train], Y[train])
    assert (m.predict(X[test]) == Y[test]).mean() >= 0.85
    assert m.predict_proba(X[test]).shape == (test.sum(), 2)


def test_rocket_and_linear_svm_cv():
    X3 = _sequences()
    train, test = _split()
    m = make_classifier("minirocket", random_state=0, n_kernels=84).fit(X3[train], Y[train])
    assert (m.predict(X3[test]) == Y[test]).mean() >= 0.8
    s = LinearSVMCV(C_grid=(0.1, 1.0), random_state=0).fit(X[train], Y[train], groups=GROUPS[train])
    assert (s.predict(X[test]) == Y[test]).mean() >= 0.85
    with pytest.raises(ValueError, match="unknown classifier"):
        make_classifier("perceptron")


def test_multilabel_wrappers_and_constant_labels():
    Ym = np.column_stack([Y, 1 - Y, np.zeros_like(Y)])  # the third label never occurs
    train, test = _split()
    base = make_classifier("logistic_regression", random_state=0)
    per = PerLabelClassifier(base).fit(X[train], Ym[train])
    assert per.estimators_[2].constant_ == 0
    pred = per.predict(X[test])
    assert pred.shape == (test.sum(), 3) and not pred[:, 2].any()
    assert (pred[:, 0] == Y[test]).mean() >= 0.85
    chain = AdjectiveChainClassifier(base, order=[1, 0, 2]).fit(X[train], Ym[train])
    cp = chain.predict(X[test])
    assert (cp[:, 1] == 1 - Y[test]).mean() >= 0.85 and (cp[:, 0] + cp[:, 1] == 1).mean() >= 0.85
    assert chain.predict_proba(X[test]).shape == (test.sum(), 3)
    with pytest.raises(ValueError, match="permutation"):
        AdjectiveChainClassifier(base, order=[0, 0, 1]).fit(X, Ym)
    safe = SafeBinaryClassifier(base).fit(X, np.ones(96, int))
    assert safe.predict(X[:3]).tolist() == [1, 1, 1] and safe.predict_proba(X[:2]).tolist() == [[0, 1], [0, 1]]
