"""Tests of the posterior fusion rules of Corradi et al. (2017) and of their missing-modality behaviour."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.decomposition import PCA
from sklearn.naive_bayes import GaussianNB
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import FunctionTransformer

from hapticlearn import MultimodalArrays
from hapticlearn.fusion import (
    ConcatenationNNFusion,
    PosteriorProductFusion,
    SequencePrefix,
    WeightedAverageFusion,
    fractional_distance,
    posterior_product,
    weighted_average,
)
from hapticlearn.models import CorradiTouchClassifier, CorradiVisionClassifier

# -- the rules on known numbers ---------------------------------------------------------------------


def test_product_of_known_posteriors():
    p_v = np.array([[0.5, 0.3, 0.2]])
    p_t = np.array([[0.2, 0.2, 0.6]])
    np.testing.assert_allclose(posterior_product([p_v, p_t]), [[0.10 / 0.28, 0.06 / 0.28, 0.12 / 0.28]])
    # three modalities
    np.testing.assert_allclose(posterior_product([p_v, p_t, p_t]), [[0.02, 0.012, 0.072]] / np.float64(0.104))


def test_product_zero_probabilities_are_floored_not_vetoes():
    # modalities that flatly disagree: the floor makes both classes equally (im)probable
    np.testing.assert_allclose(posterior_product([[[1.0, 0.0]], [[0.0, 1.0]]]), [[0.5, 0.5]])
    out = posterior_product([[[0.9, 0.1, 0.0]], [[0.5, 0.25, 0.25]]], min_proba=1e-12)
    np.testing.assert_allclose(out[0, :2], [0.45 / 0.475, 0.025 / 0.475], rtol=1e-9)
    assert 0 < out[0, 2] < 1e-10


def test_weighted_average_uses_the_weights():
    p_v, p_t = np.array([[0.8, 0.2]]), np.array([[0.2, 0.8]])
    np.testing.assert_allclose(weighted_average([p_v, p_t], [60, 20]), [[0.65, 0.35]])
    with pytest.raises(ValueError, match="weights"):
        weighted_average([p_v, p_t], [0, 0])


def test_fractional_distance_hand_computed():
    a, b = np.array([[0.0, 0.0]]), np.array([[1.0, 4.0], [0.0, 0.0]])
    np.testing.assert_allclose(fractional_distance(a, b, p=0.5), [[9.0, 0.0]])  # (1 + 2)^2
    np.testing.assert_allclose(fractional_distance(a, b, p=1.0), [[5.0, 0.0]])
    np.testing.assert_allclose(fractional_distance(a, b, p=2.0), [[np.sqrt(17.0), 0.0]])
    np.testing.assert_allclose(fractional_distance(a, b, p=0.5, root=False), [[3.0, 0.0]])
    # L0.1: (1^0.1 + 4^0.1)^10 = 2.1486983549970351^10
    np.testing.assert_allclose(fractional_distance(a, b, p=0.1)[0, 0], 2.1486983549970351**10, rtol=1e-12)
    assert np.isclose(fractional_distance(a, b, p=0.1)[0, 0], 2097.754, rtol=1e-6)
    # chunking does not change the result
    rng = np.random.default_rng(0)
    A, B = rng.random((50, 3)), rng.random((7, 3))
    np.testing.assert_allclose(fractional_distance(A, B, chunk=10), fractional_distance(A, B))


# -- estimators and missing modalities ---------------------------------------------------------------


def _data(seed=0, n=20):
    rng = np.random.default_rng(seed)
    y = np.repeat([0, 1, 2], n)
    X = {"vision": rng.normal(y[:, None], 0.8, (3 * n, 3)), "touch": rng.normal(y[:, None], 1.2, (3 * n, 2))}
    return X, y


@pytest.mark.parametrize("Fusion", [PosteriorProductFusion, WeightedAverageFusion])
def test_missing_modality_at_predict_equals_single_modality_model(Fusion):
    X, y = _data()
    fusion = Fusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit(X, y)
    X_test = {"vision": X["vision"][:6].copy(), "touch": X["touch"][:6].copy()}
    X_test["vision"][:3] = np.nan  # cases 0-2 have no photo
    X_test["touch"][4] = np.nan  # case 4 has no touch
    P, used = fusion.predict_proba(X_test, return_modalities=True)
    np.testing.assert_array_equal(used, [[0, 1], [0, 1], [0, 1], [1, 1], [1, 0], [1, 1]])
    only_touch = GaussianNB().fit(X["touch"], y).predict_proba(X_test["touch"][:3])
    np.testing.assert_array_equal(P[:3], only_touch)
    only_vision = GaussianNB().fit(X["vision"], y).predict_proba(X_test["vision"][4:5])
    np.testing.assert_array_equal(P[4:5], only_vision)
    assert fusion.modalities_ == ["vision", "touch"]


@pytest.mark.parametrize("Fusion", [PosteriorProductFusion, WeightedAverageFusion])
def test_missing_modality_at_fit_falls_back_to_the_other(Fusion):
    X, y = _data()
    fusion = Fusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit({"touch": X["touch"]}, y)
    assert fusion.modalities_ == ["touch"]
    P, used = fusion.predict_proba(X, return_modalities=True)
    np.testing.assert_array_equal(P, GaussianNB().fit(X["touch"], y).predict_proba(X["touch"]))
    assert used.shape == (60, 1) and used.all()
    dropped = Fusion([("vision", "drop"), ("touch", GaussianNB())]).fit(X, y)
    np.testing.assert_array_equal(dropped.predict_proba(X), P)
    # a case with no modality at all gets the uniform distribution
    none = fusion.predict_proba({"touch": np.full((2, 2), np.nan)})
    np.testing.assert_allclose(none, 1 / 3)


def test_product_fusion_matches_the_rule_and_unpaired_training():
    X, y = _data()
    # unpaired training: different numbers of photos and touches
    X_fit = {"vision": X["vision"][::2], "touch": X["touch"]}
    y_fit = {"vision": y[::2], "touch": y}
    fusion = PosteriorProductFusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit(X_fit, y_fit)
    P_v = GaussianNB().fit(X["vision"][::2], y[::2]).predict_proba(X["vision"])
    P_t = GaussianNB().fit(X["touch"], y).predict_proba(X["touch"])
    np.testing.assert_allclose(fusion.predict_proba(X), posterior_product([P_v, P_t]))
    assert fusion.n_train_samples_ == {"vision": 30, "touch": 60}
    avg = WeightedAverageFusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit(X_fit, y_fit)
    np.testing.assert_allclose(avg.predict_proba(X), (30 * P_v + 60 * P_t) / 90)


def test_prefit_estimators_and_sequences_of_touches():
    X, y = _data(n=15)
    rng = np.random.default_rng(1)
    vision = CorradiVisionClassifier(random_state=0).fit(X["vision"], y)
    touch = CorradiTouchClassifier(n_components=None).fit(X["touch"], y)
    fusion = PosteriorProductFusion([("vision", vision), ("touch", touch)], prefit=True).fit()
    assert fusion.estimators_["touch"] is touch
    y_test = np.array([0, 1, 2, 2])
    T = rng.normal(y_test[:, None, None], 1.2, (4, 5, 2))  # five touches per case
    V = rng.normal(y_test[:, None], 0.8, (4, 3))
    X_test = {"vision": V, "touch": T}
    expected = posterior_product([vision.predict_proba(V), touch.predict_proba(T)])
    np.testing.assert_allclose(fusion.predict_proba(X_test), expected)
    staged = list(fusion.staged_predict_proba(X_test))
    assert len(staged) == 5
    for m, P in enumerate(staged, start=1):
        np.testing.assert_allclose(P, fusion.predict_proba({"vision": V, "touch": T[:, :m]}), rtol=1e-10)
    # the weighted average reads n_train_samples_ from the prefit models
    avg = WeightedAverageFusion([("vision", vision), ("touch", touch)], prefit=True).fit()
    assert avg.weights_ == {"vision": 45.0, "touch": 45.0}


def test_classes_a_modality_never_saw():
    X, y = _data()
    keep = y < 2  # vision only ever saw classes 0 and 1
    fusion = PosteriorProductFusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit(
        {"vision": X["vision"][keep], "touch": X["touch"]}, {"vision": y[keep], "touch": y}
    )
    np.testing.assert_array_equal(fusion.classes_, [0, 1, 2])
    P = fusion.predict_proba(X)
    assert P.shape == (60, 3) and np.allclose(P.sum(axis=1), 1)
    avg = WeightedAverageFusion([("vision", GaussianNB()), ("touch", GaussianNB())]).fit(
        {"vision": X["vision"][keep], "touch": X["touch"]}, {"vision": y[keep], "touch": y}
    )
    assert avg.predict_proba(X).shape == (60, 3)


def test_fusion_input_errors():
    X, y = _data()
    fusion = PosteriorProductFusion([("vision", GaussianNB()), ("touch", GaussianNB())])
    with pytest.raises(ValueError, match="no estimator is named"):
        fusion.fit({"sound": X["touch"]}, y)
    with pytest.raises(TypeError, match="MultimodalArrays or a dict"):
        fusion.fit(X["touch"], y)
    fusion.fit(X, y)
    with pytest.raises(ValueError, match="different numbers of cases"):
        fusion.predict({"vision": X["vision"][:3], "touch": X["touch"][:4]})


def test_concatenation_nn_hand_computed_and_missing_modality():
    X = {"vision": np.array([[0.0, 0.0], [10.0, 10.0]]), "touch": np.array([[0.0], [3.0]])}
    y = np.array(["a", "b"])
    nn = ConcatenationNNFusion([("vision", "passthrough"), ("touch", "passthrough")], p=0.5).fit(X, y)
    v = np.array([[1.0, 4.0]])
    touches = np.array([[[1.0], [2.0]]])  # two touches for one case
    score = nn.decision_function({"vision": v, "touch": touches})
    # vision: d(v, a) = (1 + 2)^2 = 9, d(v, b) = (3 + sqrt 6)^2; touch: mean of |t - x|
    d_vb = (3.0 + np.sqrt(6.0)) ** 2
    np.testing.assert_allclose(score, [[-(9 + (1 + 2) / 2), -(d_vb + (2 + 1) / 2)]])
    staged = list(nn.staged_decision_function({"vision": v, "touch": touches}))
    np.testing.assert_allclose(staged[0], [[-(9 + 1), -(d_vb + 2)]])
    np.testing.assert_allclose(staged[-1], score)
    # missing vision: only the touch term, equal to a touch-only nearest neighbour
    only = nn.decision_function({"vision": np.full((1, 2), np.nan), "touch": touches})
    np.testing.assert_allclose(only, [[-1.5, -1.5]])
    assert nn.modalities_used({"vision": np.full((1, 2), np.nan), "touch": touches}).tolist() == [[False, True]]


def test_concatenation_with_transformer_and_fit_time_missing_modality():
    X, y = _data()
    nn = ConcatenationNNFusion([("vision", "passthrough"), ("touch", PCA(n_components=1))]).fit(
        {"vision": None, "touch": X["touch"]}, y
    )
    assert nn.modalities_ == ["touch"] and nn.transformers_["touch"].n_components_ == 1
    assert nn.score({"vision": X["vision"], "touch": X["touch"]}, y) > 0.5


def test_product_property_equals_normalised_elementwise_product():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    @settings(max_examples=50, deadline=None)
    @given(st.integers(2, 4), st.integers(2, 6), st.integers(0, 10_000))
    def check(n_modalities, n_classes, seed):
        rng = np.random.default_rng(seed)
        probas = [rng.dirichlet(np.ones(n_classes), size=3) + 1e-9 for _ in range(n_modalities)]
        probas = [p / p.sum(axis=1, keepdims=True) for p in probas]
        expected = np.prod(probas, axis=0)
        expected /= expected.sum(axis=1, keepdims=True)
        out = posterior_product(probas)
        np.testing.assert_allclose(out, expected, rtol=1e-9)
        np.testing.assert_allclose(posterior_product(probas[::-1]), out, rtol=1e-12)  # order does not matter

    check()


# -- MultimodalArrays: unpaired samples as rows that lack a modality, cases as rows that have all -----------


def _unpaired_rows(seed=0):
    """Photo-only rows, touch-only rows (one touch, NaN padding) and paired test cases with three touches."""
    rng = np.random.default_rng(seed)
    y_v, y_t, y_c = np.repeat([0, 1, 2], 6), np.repeat([0, 1, 2], 8), np.array([0, 1, 2, 2])
    V = rng.normal(y_v[:, None], 0.8, (18, 3))
    T = rng.normal(y_t[:, None], 1.2, (24, 2))
    V_c, T_c = rng.normal(y_c[:, None], 0.8, (4, 3)), rng.normal(y_c[:, None, None], 1.2, (4, 3, 2))
    touch = np.full((18 + 24 + 4, 3, 2), np.nan)
    touch[18:42, 0], touch[42:] = T, T_c
    vision = np.full((46, 3), np.nan)
    vision[:18], vision[42:] = V, V_c
    X = MultimodalArrays({"vision": vision, "touch": touch})
    return X, np.r_[y_v, y_t, y_c], (V, y_v, T, y_t, V_c, T_c)


def test_multimodal_rows_equal_the_unpaired_dict_convention():
    X, y, (V, y_v, T, y_t, V_c, T_c) = _unpaired_rows()
    train, test = np.arange(42), np.arange(42, 46)
    pair = [("vision", CorradiVisionClassifier(random_state=0)), ("touch", CorradiTouchClassifier(n_components=None))]
    rows = PosteriorProductFusion(pair).fit(X[train], y[train])
    unpaired = PosteriorProductFusion(pair).fit({"vision": V, "touch": T}, {"vision": y_v, "touch": y_t})
    assert rows.n_train_samples_ == unpaired.n_train_samples_ == {"vision": 18, "touch": 24}
    np.testing.assert_allclose(rows.predict_proba(X[test]), unpaired.predict_proba({"vision": V_c, "touch": T_c}))
    assert rows.modalities_used(X[test]).all() and not rows.modalities_used(X[:2]).all()


def test_sequence_prefix_is_the_first_touches():
    X, y, _ = _unpaired_rows()
    fusion = PosteriorProductFusion([("vision", GaussianNB()), ("touch", CorradiTouchClassifier(n_components=None))])
    fitted = fusion.fit(X[:42], y[:42])
    for m in (1, 2, 3):
        piped = make_pipeline(SequencePrefix(m), fusion).fit(X[:42], y[:42])
        cut = MultimodalArrays({"vision": X[42:]["vision"], "touch": X[42:]["touch"][:, :m]})
        np.testing.assert_allclose(piped.predict_proba(X[42:]), fitted.predict_proba(cut))
    with pytest.raises(ValueError, match="not a 3-D sequence"):
        SequencePrefix(1, modality="vision").transform(X)
    with pytest.raises(ValueError, match="positive integer"):
        SequencePrefix(0).fit(X)


def test_object_modality_items_reach_the_estimator_whole():
    # one ragged set of vectors per case (keypoint descriptors): the estimator summarises each set itself
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1], 6)
    items = np.empty(12, dtype=object)
    for i, label in enumerate(y):
        items[i] = rng.normal(3.0 * label, 0.5, (int(rng.integers(2, 6)), 4))
    items[0] = None  # a case without this modality
    summarise = FunctionTransformer(lambda sets: np.stack([np.mean(s, axis=0) for s in sets]))
    X = MultimodalArrays({"vision": items, "touch": rng.normal(y[:, None], 1.0, (12, 2))})
    fusion = PosteriorProductFusion([("vision", make_pipeline(summarise, GaussianNB())), ("touch", "drop")]).fit(X, y)
    assert fusion.n_train_samples_ == {"vision": 11}
    assert fusion.modalities_used(X)[:, 0].tolist() == [False] + [True] * 11
    np.testing.assert_array_equal(fusion.predict(X)[1:], y[1:])
    np.testing.assert_allclose(fusion.predict_proba(X)[0], 0.5)  # no photo, no other modality: uniform
