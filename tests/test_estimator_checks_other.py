"""scikit-learn's data-free estimator checks on the estimators outside ``tests/test_estimator_checks.py``.

Vision features, Corradi's models, the fusion rules, the touch disc and the torch engine take images, descriptor
sets, ``MultimodalArrays`` or tensors, never a 2-D table, so scikit-learn's data checks do not apply to them (their
behaviour on their own input is tested beside each). The checks that need no data do apply. The torch estimators
are skorch ``NeuralNet`` subclasses (the braindecode pattern), which fail three of them by skorch's design; those are
expected failures with the reason, strict, so a fix shows up.
"""

from __future__ import annotations

import pytest
from sklearn.base import clone
from sklearn.naive_bayes import GaussianNB
from sklearn.utils import estimator_checks as ec

from hapticlearn.features import BagOfVisualWords, ZernikeMoments
from hapticlearn.fusion import ConcatenationNNFusion, PosteriorProductFusion, SequencePrefix, WeightedAverageFusion
from hapticlearn.models import CorradiTouchClassifier, CorradiVisionClassifier
from hapticlearn.preprocessing import TouchDisc

torch_models = pytest.importorskip("hapticlearn.models.torch")

DATA_FREE_CHECKS = [
    ec.check_estimator_tags_renamed,
    ec.check_valid_tag_types,
    ec.check_estimator_repr,
    ec.check_no_attributes_set_in_init,
    ec.check_do_not_raise_errors_in_init_or_set_params,
    ec.check_mixin_order,
    ec.check_parameters_default_constructible,
    ec.check_get_params_invariance,
    ec.check_set_params,
]

_fusion_members = {"touch": GaussianNB(), "vision": GaussianNB()}
OTHER = [
    BagOfVisualWords(),
    ZernikeMoments(),
    CorradiTouchClassifier(),
    CorradiVisionClassifier(),
    TouchDisc(),
    PosteriorProductFusion(_fusion_members),
    WeightedAverageFusion(_fusion_members),
    ConcatenationNNFusion(["touch", "vision"]),
    SequencePrefix(),
    torch_models.EfficientNetEmbedding(),
]
TORCH = [
    torch_models.TorchClassifier(torch_models.NicoMLP),
    torch_models.TactileCNNClassifier(),
    torch_models.HapticImageCNNClassifier(),
    torch_models.NicoCNNClassifier(),
    torch_models.NicoLSTMClassifier(),
    torch_models.NicoMLPClassifier(),
    torch_models.VisualClassifier(),
    torch_models.MultitaskClassifier(),
]

#: Why the skorch-based engine fails these checks: NeuralNet's own design, shared with braindecode's classifiers.
SKORCH = {
    "check_no_attributes_set_in_init": "skorch's NeuralNet.__init__ sets history_, initialized_ and virtual_params_",
    "check_set_params": "skorch's NeuralNet.set_params breaks on the check's values (AttributeError in skorch's "
    "own bookkeeping of params to validate)",
}
#: The generic engine's __init__ is skorch's: it joins the given ``callbacks`` with its own, so a non-list fails.
ENGINE = {"check_do_not_raise_errors_in_init_or_set_params": "skorch's NeuralNet.__init__ adds `callbacks` to a list"}
#: A preset fixes its network: ``module`` is set in its __init__ without being one of its arguments.
PRESET = {"check_parameters_default_constructible": "a preset sets `module` (its network), not an argument of its"}


def _name(obj) -> str:
    return getattr(obj, "__name__", None) or type(obj).__name__


@pytest.mark.parametrize("check", DATA_FREE_CHECKS, ids=_name)
@pytest.mark.parametrize("estimator", OTHER, ids=_name)
def test_data_free_checks(estimator, check):
    check(type(estimator).__name__, clone(estimator))


@pytest.mark.parametrize("check", DATA_FREE_CHECKS, ids=_name)
@pytest.mark.parametrize("estimator", TORCH, ids=_name)
def test_data_free_checks_of_the_torch_engine(estimator, check, request):
    expected = {**SKORCH, **(ENGINE if type(estimator) is torch_models.TorchClassifier else PRESET)}
    reason = expected.get(_name(check))
    if reason:
        request.applymarker(pytest.mark.xfail(reason=reason, strict=True))
    check(type(estimator).__name__, clone(estimator))
