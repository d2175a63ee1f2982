"""Tests of the small deep fusion networks (early, intermediate, late, low-rank, mixture of experts)."""

from __future__ import annotations

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from hapticlearn import MultimodalArrays  # noqa: E402
from hapticlearn.fusion import DeepFusionClassifier, make_fusion_module  # noqa: E402
from hapticlearn.fusion._deep import FUSION_KINDS  # noqa: E402
from hapticlearn.model_selection import check_object_disjoint  # noqa: E402
from hapticlearn.models.torch import DeepFusionNet  # noqa: E402


@pytest.fixture(autouse=True)
def _one_thread():
    old = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(old)


@pytest.mark.parametrize("kind", FUSION_KINDS)
def test_forward_shape_and_missing_modality(kind):
    torch.manual_seed(0)
    module = make_fusion_module(kind, [5, 3], 4, hidden=8).eval()
    xs = [torch.randn(6, 5), torch.randn(6, 3)]
    mask = torch.ones(6, 2)
    mask[:2, 0] = 0
    out = module(xs, mask)
    assert out.shape == (6, 4) and torch.isfinite(out).all()


@pytest.mark.parametrize("kind", ["late", "moe"])
def test_late_and_moe_with_one_modality_equal_that_expert(kind):
    torch.manual_seed(0)
    module = make_fusion_module(kind, [5, 3], 4, hidden=8).eval()
    xs = [torch.randn(6, 5), torch.randn(6, 3)]
    mask = torch.tensor([[0.0, 1.0]] * 6)
    fused = torch.softmax(module(xs, mask), dim=1)
    expert = torch.softmax(module.experts[1](xs[1]), dim=1)
    torch.testing.assert_close(fused, expert)


def test_intermediate_dim_ratio_sets_embedding_sizes():
    module = make_fusion_module("intermediate", [10, 20], 3, hidden=50, dim_ratio=(1.5, 1.0))
    assert module.embedding_dims == [30, 20]
    with pytest.raises(ValueError, match="dim_ratio"):
        make_fusion_module("late", [10, 20], 3, dim_ratio=(1.5, 1.0))
    with pytest.raises(ValueError, match="kind"):
        make_fusion_module("bogus", [10], 3)


def test_modality_dropout_only_in_training_and_never_of_every_modality():
    torch.manual_seed(0)
    shape = {"vision": (5,), "touch": (3,), "mask": (2,)}
    x = {"vision": torch.randn(200, 5), "touch": torch.randn(200, 3), "mask": torch.ones(200, 2)}
    never = DeepFusionNet(shape, (4,), kind="early", hidden=8, dropout=0.0, modality_dropout=1.0)
    full = never.fusion([x["vision"], x["touch"]], x["mask"])
    torch.testing.assert_close(never.train()(**x), full)  # dropping all would leave nothing: none is dropped
    half = DeepFusionNet(shape, (4,), kind="early", hidden=8, dropout=0.0, modality_dropout=0.5)
    torch.testing.assert_close(half.eval()(**x), half.fusion([x["vision"], x["touch"]], x["mask"]))
    changed = (half.train()(**x) != half.fusion([x["vision"], x["touch"]], x["mask"])).any(dim=1)
    assert 0.3 < changed.float().mean() < 0.7  # P(exactly one of two dropped) = 0.5


def test_deep_fusion_classifier_learns_and_reports_modalities():
    rng = np.random.default_rng(0)
    y = np.repeat([0, 1, 2], 30)
    X = MultimodalArrays(
        {"vision": rng.normal(y[:, None], 0.5, (90, 4)), "touch": rng.normal(y[:, None], 0.5, (90, 2))}
    )
    X["vision"][:10] = np.nan  # some training cases lack a photo
    clf = DeepFusionClassifier(kind="lowrank", hidden=16, max_epochs=40, random_state=0).fit(X, y)
    assert clf.modalities_ == ["vision", "touch"]
    assert clf.score(X, y) > 0.8
    P, used = clf.predict_proba(X, return_modalities=True)
    np.testing.assert_allclose(P.sum(axis=1), 1, rtol=1e-6)
    assert used[:10, 0].sum() == 0 and used[10:].all()
    # a whole modality missing at predict time
    assert clf.predict({"touch": X["touch"]}).shape == (90,)
    again = DeepFusionClassifier(kind="lowrank", hidden=16, max_epochs=40, random_state=0).fit(X, y)
    np.testing.assert_allclose(again.predict_proba(X), P, rtol=1e-5)  # seeded


def test_deep_fusion_early_stops_on_held_out_objects_and_checks_its_input():
    rng = np.random.default_rng(1)
    groups = np.repeat(np.arange(10), 6)
    y = rng.permutation(np.repeat([0, 1], 30))  # nothing to learn: the validation loss soon rises
    X = {"vision": rng.normal(size=(60, 4)), "touch": rng.normal(size=(60, 2))}
    clf = DeepFusionClassifier(max_epochs=300, patience=3, validation_fraction=0.3, random_state=0)
    clf.fit(X, y, groups=groups)
    assert clf.n_epochs_ < 300
    check_object_disjoint(groups[clf.validation_split_[0]], groups[clf.validation_split_[1]])
    X["touch"][0, 0] = np.nan
    with pytest.raises(ValueError, match="'touch' has NaN or infinite values in case 0"):
        clf.predict(X)
    with pytest.raises(TypeError, match="MultimodalArrays"):
        clf.fit(np.zeros((4, 2)), [0, 1, 0, 1])
