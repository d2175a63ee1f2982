"""EPBeliefModel: calibrated per-source classifiers and the posterior arithmetic, on fixed small inputs."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.calibration import CalibratedClassifierCV

from hapticlearn.exploration import EPBeliefModel, entropy_bits


def test_entropy_golden_values():
    np.testing.assert_allclose(entropy_bits(np.array([[0.5, 0.5], [1.0, 0.0], [0.25, 0.75]])),
                               [1.0, 0.0, 0.8112781244591328], atol=1e-9)


def test_fit_learns_prior_and_one_calibrated_model_per_source(toy):
    belief = EPBeliefModel().fit(toy.X, toy.y, toy.groups)
    assert belief.sources_ == ["noise", "weak", "strong"]
    assert belief.kind_ == "single" and list(belief.classes_) == ["c0", "c1", "c2"]
    # 8 cases of each class, add-one smoothed: (8 + 1) / (24 + 3)
    np.testing.assert_allclose(belief.prior_, [[1 / 3, 1 / 3, 1 / 3]])
    assert all(isinstance(m[0], CalibratedClassifierCV) for m in belief.models_.values())
    Q, Y = belief.samples_["strong"]
    assert Q.shape == (48, 1, 3) and Y.shape == (48, 1)  # both touches of all 24 cases, out of fold
    np.testing.assert_allclose(Q.sum(axis=-1), 1.0)


def test_informative_source_has_the_larger_expected_gain(toy):
    belief = EPBeliefModel().fit(toy.X, toy.y, toy.groups)
    prior = belief.prior()
    gains = {s: belief.expected_gain(prior, s) for s in belief.sources_}
    assert gains["strong"] > gains["weak"] > gains["noise"]
    assert gains["strong"] > 0.5  # bits, of log2(3) = 1.58 possible
    assert abs(gains["noise"]) < 0.3


def test_update_is_bayes_rule_golden():
    belief = EPBeliefModel()
    belief.prior_, belief.temperature_ = np.array([[0.5, 0.5]]), 1.0
    posterior = np.array([[0.5, 0.5]])
    new = belief.update(posterior, np.array([[0.8, 0.2]]))
    np.testing.assert_allclose(new, [[0.8, 0.2]])
    again = belief.update(new, np.array([[0.8, 0.2]]))  # two independent 4:1 votes: 16:1
    np.testing.assert_allclose(again, [[16 / 17, 1 / 17]])
    belief.temperature_ = 0.5  # tempered evidence: sqrt(4) = 2:1
    np.testing.assert_allclose(belief.update(posterior, np.array([[0.8, 0.2]])), [[2 / 3, 1 / 3]])


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(0.01, 0.99), min_size=3, max_size=3), st.lists(st.floats(0.01, 0.99), min_size=3,
                                                                          max_size=3))
def test_update_stays_a_distribution(p, q):
    belief = EPBeliefModel()
    belief.prior_, belief.temperature_ = np.full((1, 3), 1 / 3), 1.0
    post = np.asarray(p)[None] / np.sum(p)
    new = belief.update(post, np.asarray(q)[None] / np.sum(q))
    assert np.all(new >= 0) and np.isclose(new.sum(), 1.0)


def test_multilabel_target_has_one_binary_factor_per_label(toy):
    y = np.stack([(toy.y == "c0"), (toy.y != "c2")], axis=1).astype(int)
    belief = EPBeliefModel().fit(toy.X, y, toy.groups)
    assert belief.kind_ == "multilabel" and belief.prior_.shape == (2, 2)
    post = belief.prior()
    for q in belief.observe("strong", toy.X["strong"][0, :1, :]):
        post = belief.update(post, q)
    np.testing.assert_array_equal(belief.predict(post), y[0])


def test_constant_label_keeps_the_prior(toy):
    y = np.stack([np.ones(len(toy.y)), (toy.y == "c0")], axis=1).astype(int)
    belief = EPBeliefModel().fit(toy.X, y, toy.groups)
    assert belief.models_["strong"][0] is None  # one class in training: nothing to learn
    q = belief.observe("strong", toy.X["strong"][0, :1, :])
    np.testing.assert_allclose(q[0, 0], belief.prior_[0])


def test_bad_inputs_are_named(toy):
    with pytest.raises(ValueError, match="0/1 indicator"):
        EPBeliefModel().fit(toy.X, np.full((len(toy.y), 2), 3), toy.groups)
    with pytest.raises(ValueError, match="groups has 3 entries"):
        EPBeliefModel().fit(toy.X, toy.y, toy.groups[:3])
    with pytest.raises(ValueError, match="one class only"):
        EPBeliefModel().fit(toy.X, np.zeros(len(toy.y)), toy.groups)
    belief = EPBeliefModel().fit(toy.X, toy.y, toy.groups)
    with pytest.raises(KeyError, match="unknown source 'tap'"):
        belief.observe("tap", np.zeros((1, 3)))


def test_auto_temperature_is_chosen_on_training_cases(toy):
    from hapticlearn.exploration._belief import TEMPERATURES

    belief = EPBeliefModel(temperature="auto").fit(toy.X, toy.y, toy.groups)
    losses = belief.temperature_losses_
    assert set(losses) == set(TEMPERATURES)
    assert belief.temperature_ == min(losses, key=losses.get)
    assert EPBeliefModel().fit(toy.X, toy.y, toy.groups).temperature_ == 1.0


def test_fast_prediction_equals_scikit_learns(toy):
    from hapticlearn.exploration._belief import _linear_sigmoid_proba

    y2 = np.stack([(toy.y == "c0"), (toy.y != "c2")], axis=1).astype(int)
    for y in (toy.y, y2):
        belief = EPBeliefModel().fit(toy.X, y, toy.groups)
        rows = belief.scalers_["weak"].transform(toy.X["weak"][:, 0])
        for model in belief.models_["weak"]:
            np.testing.assert_allclose(_linear_sigmoid_proba(model, rows), model.predict_proba(rows), atol=1e-10)


def test_f1_decision_thresholds_are_learned_per_label_on_training_cases(toy):
    y = np.stack([(toy.y == "c0"), (toy.y != "c2")], axis=1).astype(int)
    belief = EPBeliefModel(decision="f1").fit(toy.X, y, toy.groups)
    assert belief.thresholds_.shape == (2,) and ((0.05 <= belief.thresholds_) & (belief.thresholds_ <= 0.95)).all()
    posterior = np.array([[0.9, 0.1], [0.9, 0.1]])  # p(label) = 0.1 for both
    expected = (0.1 > belief.thresholds_).astype(int)
    np.testing.assert_array_equal(belief.predict(posterior), expected)
    np.testing.assert_array_equal(EPBeliefModel().fit(toy.X, y, toy.groups).thresholds_, [0.5, 0.5])
