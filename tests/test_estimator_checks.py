"""scikit-learn's estimator checks on every public estimator and transformer, as far as their declared tags leave
them applicable.

Estimators of 2-D feature tables run every check of :func:`parametrize_with_checks`. For the others (3-D signal
arrays, TrialSets, images: ``input_tags.two_d_array=False``) scikit-learn runs no data check, so they run its
checks that need no data, and the same contract (fit returns self and keeps its parameters, refits and pickles
agree, rows do not interact, ``n_features_in_``, clear errors for bad input) is checked here on their own input.
"""

from __future__ import annotations

import pickle
import warnings

import joblib
import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError, SkipTestWarning
from sklearn.linear_model import LogisticRegression
from sklearn.naive_bayes import GaussianNB
from sklearn.utils import estimator_checks as ec
from sklearn.utils import get_tags

from hapticlearn import TrialSet
from hapticlearn._trial import Signal, Trial
from hapticlearn.features import (
    BagOfVisualWords,
    ChannelStatistics,
    ColourHistogram,
    PHACStaticFeatures,
    RocketFeatures,
    ZernikeMoments,
)
from hapticlearn.fusion import ConcatenationNNFusion, PosteriorProductFusion, SequencePrefix, WeightedAverageFusion
from hapticlearn.models import (
    AdjectiveChainClassifier,
    CorradiTouchClassifier,
    CorradiVisionClassifier,
    DynamicHMMClassifier,
    HMMLikelihoods,
    LinearSVMCV,
    PerLabelClassifier,
    SafeBinaryClassifier,
    StaticAllEPsClassifier,
    StaticBestEPClassifier,
)
from hapticlearn.preprocessing import (
    BaselineZeroing,
    Blot,
    CentreCrop,
    ContactSegmenter,
    ElectrodePCA,
    FingerConcatenation,
    FixedLengthResampler,
    ForceNorm,
    Greyscale,
    HapticImage,
    ImageAugmentation,
    ImageResize,
    PACDownsampler,
    PACStableCrop,
    SignalMinMaxScaler,
    SignalStandardScaler,
    SubsampleAugmenter,
    TouchDisc,
    TrimCompress,
)
from hapticlearn.preprocessing._tags import HapticInputTags

_GRID = {"learning_rate": [0.2], "n_estimators": [5], "max_depth": [1]}
_HMM = {"n_timepoints": 5, "n_symbols": 3, "n_states": 2, "n_iter": 5, "random_state": 0}
_LOGREG = LogisticRegression(max_iter=200)  # takes sparse input: SafeBinaryClassifier must pass it on

#: Estimators of 2-D feature tables: every applicable check of scikit-learn.
TABLE_ESTIMATORS = [
    StaticBestEPClassifier({"a": [0], "b": [1]}, param_grid=_GRID, cv=2, random_state=0),
    StaticAllEPsClassifier(param_grid=_GRID, cv=2, random_state=0),
    LinearSVMCV(C_grid=(1.0,), cv=2, random_state=0),
    SafeBinaryClassifier(_LOGREG),
    PerLabelClassifier(GaussianNB()),
    AdjectiveChainClassifier(GaussianNB()),
    RocketFeatures(n_kernels=84, random_state=0),  # a 2-D array is a collection of univariate series
]

#: Estimators of 3-D arrays ``(n_cases, n_channels, n_timepoints)`` (and TrialSets).
SERIES_ESTIMATORS = [
    ChannelStatistics(stats=("mean", "std", "slope")),
    BaselineZeroing(n_samples=2),
    SignalStandardScaler(),
    SignalMinMaxScaler(),
    ElectrodePCA(n_components=2),
    FixedLengthResampler(n_timepoints=10),
    ForceNorm(channels=(0, 1, 2)),
    PACDownsampler(sfreq=100.0, source_sfreq=200.0),
    PACStableCrop(),
    SubsampleAugmenter(factor=2),
    HMMLikelihoods({"a": [0, 1], "b": [2]}, **_HMM),
    DynamicHMMClassifier({"a": [0, 1], "b": [2]}, C_grid=(1.0,), cv=2, **_HMM),
]

#: Estimators that need several EPs or modalities per case: TrialSets only.
TRIALSET_ESTIMATORS = [
    PHACStaticFeatures(fingers=("biotac0",), gripper=None),
    FingerConcatenation(),
    HapticImage(layout="custom", rows=("PDC", "TDC"), n_timepoints=8, eps=("squeeze", "hold"), resample="linear"),
    TrimCompress(n_timepoints=8),
    ContactSegmenter(ep="hold", threshold=5.0),
]

#: Image transformers: arrays ``(n_images, height, width[, 3])``, lists of images, TrialSet images.
IMAGE_ESTIMATORS = [
    ColourHistogram(n_bins=4),
    Greyscale(),
    ImageResize(size=4),
    CentreCrop(size=4),
    ImageAugmentation(resize=None, crop=4, random_state=0),
    Blot(random_state=0),
]

NON_TABLE = SERIES_ESTIMATORS + TRIALSET_ESTIMATORS + IMAGE_ESTIMATORS

#: Estimators of images, descriptor sets and MultimodalArrays outside features/preprocessing: data-free checks.
try:  # the torch extra ("make test" installs every extra); without it the torch cases are an empty, reported set
    import hapticlearn.models.torch as torch_models
except ImportError:  # pragma: no cover
    torch_models = None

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
]
if torch_models is not None:
    OTHER.append(torch_models.EfficientNetEmbedding())

_ANY_LENGTH = "a 2-D X is (n_cases, n_timepoints), one channel: another number of columns is another series length, "
_ANY_LENGTH += "resampled to the fitted one, not an error"
_MULTILABEL = {
    "check_classifiers_classes": "multilabel only: y is 2-D (n_trials, n_labels), the check fits a 1-D y",
    "check_classifiers_train": "multilabel only: predictions are 2-D (n_trials, n_labels), the check wants 1-D",
}
_EXPECTED_FAILED = {
    "RocketFeatures": {
        "check_n_features_in": "a 2-D X is (n_cases, n_timepoints), one channel: n_features_in_ counts channels",
        "check_n_features_in_after_fitting": _ANY_LENGTH,
        "check_transformer_general": _ANY_LENGTH,
    },
    "PerLabelClassifier": _MULTILABEL,
    "AdjectiveChainClassifier": _MULTILABEL,
}


def _expected_failed(estimator) -> dict[str, str]:
    return _EXPECTED_FAILED.get(type(estimator).__name__, {})


with warnings.catch_warnings():  # "can't test estimator ...": non-2-D input, checked below instead
    warnings.simplefilter("ignore", SkipTestWarning)
    _sklearn_checks = ec.parametrize_with_checks(
        TABLE_ESTIMATORS + NON_TABLE, expected_failed_checks=_expected_failed, xfail_strict=True
    )


@_sklearn_checks
def test_sklearn_estimator_checks(estimator, check):
    """Every scikit-learn check the tags leave applicable (for non-2-D input: only cloning)."""
    check(estimator)


#: scikit-learn's checks that need no data: they apply whatever the input.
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


def _name(obj) -> str:
    return getattr(obj, "__name__", None) or type(obj).__name__


@pytest.mark.parametrize("check", DATA_FREE_CHECKS, ids=_name)
@pytest.mark.parametrize("estimator", NON_TABLE + OTHER, ids=_name)
def test_sklearn_data_free_checks(estimator, check):
    check(type(estimator).__name__, clone(estimator))


# ---------------------------------------------------------------------------------------------------------------
# The contract on each estimator's own input


def _series_data():
    rng = np.random.default_rng(0)
    X = rng.normal(size=(12, 4, 24))
    y = np.tile([0, 1], 6)
    X[y == 1, 0] += np.linspace(0, 3, 24)
    return X, y


_DC = ("PDC", "TDC", "TAC", *(f"E{i}" for i in range(1, 20)))


def _trialset_data():
    """Six trials of three objects: EPs squeeze and hold, two BioTacs (DC at 100 Hz, PAC at 2200 Hz)."""
    rng = np.random.default_rng(0)
    trials = []
    for i in range(6):
        signals = {}
        for ep, n in (("squeeze", 60 + 5 * i), ("hold", 50)):
            signals[ep] = {}
            for f in ("biotac0", "biotac1"):
                dc = np.cumsum(rng.normal(size=(22, n)), axis=1) + 2000.0
                signals[ep][f] = Signal(dc, 100.0, _DC)
                signals[ep][f"{f}_pac"] = Signal(rng.normal(1700, 5, (1, 22 * n)), 2200.0, ("PAC",))
        trials.append(Trial(signals, trial_id=f"t{i}", object_id=f"o{i // 2}"))
    return TrialSet(trials), np.array([0, 0, 1, 1, 0, 1])


def _image_data():
    rng = np.random.default_rng(0)
    return rng.uniform(0, 1, size=(6, 8, 10, 3)).astype(np.float32), np.tile([0, 1], 3)


_DATA = {"array": _series_data, "trialset": _trialset_data, "images": _image_data}


def _input_kinds(estimator) -> list[str]:
    """The inputs an estimator's tags say it takes, as keys of ``_DATA``."""
    tags = get_tags(estimator).input_tags
    if tags.images:
        return ["images"]
    if tags.multimodal:
        return ["trialset"]
    return ["array", "trialset"] if tags.trialset else ["array"]


def _output(estimator, X):
    return estimator.transform(X) if hasattr(estimator, "transform") else estimator.predict(X)


def _assert_same(a, b):
    if isinstance(a, TrialSet):
        assert a == b
    else:
        np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=1e-7, atol=1e-9)


def _take(X, idx):
    return X[idx] if isinstance(X, (np.ndarray, TrialSet)) else [X[i] for i in idx]


def check_fit_returns_self_and_keeps_params(estimator, X, y):
    params = joblib.hash(estimator.get_params())
    before = set(vars(estimator))
    assert estimator.fit(X, y) is estimator
    assert joblib.hash(estimator.get_params()) == params, "fit changed a parameter"
    new = set(vars(estimator)) - before
    assert all(a.endswith("_") or a.startswith("_") for a in new), f"fit set public attributes {sorted(new)}"


def check_unfitted(estimator, X, y):
    if get_tags(estimator).requires_fit:
        with pytest.raises(NotFittedError):
            _output(estimator, X)


def check_refit_and_pickle_agree(estimator, X, y):
    first = _output(clone(estimator).fit(X, y), X)
    estimator.fit(X, y).fit(X, y)
    _assert_same(_output(estimator, X), first)
    _assert_same(_output(pickle.loads(pickle.dumps(estimator)), X), first)


def check_rows_do_not_interact(estimator, X, y):
    """Reordering or subsetting the cases reorders or subsets the output (no case depends on another)."""
    out = _output(estimator.fit(X, y), X)
    order = np.arange(len(y))[::-1]
    _assert_same(_output(estimator, _take(X, order)), _take(out, order))
    _assert_same(_output(estimator, _take(X, [1, 2])), _take(out, [1, 2]))


def check_n_features_in(estimator, X, y):
    estimator.fit(X, y)
    if isinstance(X, TrialSet):
        assert isinstance(estimator.n_features_in_, int) and estimator.n_features_in_ > 0
        return
    assert estimator.n_features_in_ == X.shape[1]
    with pytest.raises(ValueError, match="channels"):
        _output(estimator, X[:, :-1])


def check_rejects_bad_input(estimator, X, y):
    bad = X.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        clone(estimator).fit(bad, y)
    with pytest.raises(ValueError, match="n_timepoints"):
        clone(estimator).fit(X[:, 0], y)
    with pytest.raises(ValueError, match="0 sample"):
        clone(estimator).fit(X[:0], y[:0])


def check_feature_names_out(estimator, X, y):
    """One name per output column (or channel); for TrialSet output, distinct ``ep__modality__channel`` of it."""
    out = _output(estimator.fit(X, y), X)
    names = estimator.get_feature_names_out()
    assert names.dtype == object
    if isinstance(out, TrialSet):
        signals = out[0].signals
        channels = {f"{ep}__{m}__{c}" for ep in signals for m, sig in signals[ep].items() for c in sig.ch_names}
        assert len(set(names)) == len(names) and set(names) <= channels
    else:
        assert len(names) == np.asarray(out).shape[1]


CONTRACT_CHECKS = [
    check_fit_returns_self_and_keeps_params,
    check_unfitted,
    check_refit_and_pickle_agree,
    check_rows_do_not_interact,
]

#: (estimator, input or check) pairs that do not apply, with the reason.
NOT_APPLICABLE = {
    ("Blot", "check_rows_do_not_interact"): "the images of one call draw their blots from one seeded stream, in order",
    ("ForceNorm", "trialset"): "the instance checked names its channels by index, as arrays need",
    ("ContactSegmenter", "check_rows_do_not_interact"): "one recording gives any number of episodes (rows out != in)",
}


def _contract_cases():
    for est in NON_TABLE:
        for kind in _input_kinds(est):
            checks = list(CONTRACT_CHECKS)
            if kind != "images":
                checks.append(check_n_features_in)
            if kind == "array":
                checks.append(check_rejects_bad_input)
            if hasattr(est, "get_feature_names_out"):
                checks.append(check_feature_names_out)
            name = type(est).__name__
            for check in checks:
                reason = NOT_APPLICABLE.get((name, kind)) or NOT_APPLICABLE.get((name, check.__name__))
                marks = [pytest.mark.skip(reason=reason)] if reason else []
                yield pytest.param(est, kind, check, id=f"{name}-{kind}-{check.__name__}", marks=marks)


@pytest.mark.filterwarnings("ignore::RuntimeWarning", "ignore::sklearn.exceptions.ConvergenceWarning")
@pytest.mark.parametrize(("estimator", "kind", "check"), list(_contract_cases()))
def test_contract_on_own_input(estimator, kind, check):
    X, y = _DATA[kind]()
    check(clone(estimator), X, y)


@pytest.mark.parametrize("estimator", TABLE_ESTIMATORS + NON_TABLE, ids=_name)
def test_tags_are_honest(estimator):
    """hapticlearn's input tags everywhere; 2-D arrays only where taken; classifiers take but need no groups."""
    tags = get_tags(estimator)
    assert isinstance(tags.input_tags, HapticInputTags)
    assert tags.input_tags.two_d_array == (estimator in TABLE_ESTIMATORS)
    if tags.classifier_tags is not None:
        assert tags.input_tags.groups and not tags.input_tags.requires_groups
        assert not tags.classifier_tags.multi_class


def test_phac_static_n_features_in_counts_channels():
    """Two EPs of one BioTac (22 DC channels and PAC): 46 input channels, not 2 EPs."""
    X, _ = _trialset_data()
    fx = PHACStaticFeatures(eps=["squeeze", "hold"], fingers=("biotac0",), gripper=None).fit(X)
    assert fx.n_features_in_ == 2 * (22 + 1)


# ---------------------------------------------------------------------------------------------------------------
# The torch engine: skorch ``NeuralNet`` subclasses (the braindecode pattern), which fail three of the data-free
# checks by skorch's design (expected failures, strict); their fitting, pickling and cloning are tested in
# models/torch/tests.

TORCH = [] if torch_models is None else [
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


@pytest.mark.parametrize("check", DATA_FREE_CHECKS, ids=_name)
@pytest.mark.parametrize("estimator", TORCH, ids=_name)
def test_data_free_checks_of_the_torch_engine(estimator, check, request, tmp_path, monkeypatch):
    expected = {**SKORCH, **(ENGINE if type(estimator) is torch_models.TorchClassifier else PRESET)}
    reason = expected.get(_name(check))
    if reason:
        request.applymarker(pytest.mark.xfail(reason=reason, strict=True))
    # check_set_params sets every parameter to values such as +-inf; skorch's Checkpoint callback then creates a
    # folder named after its `dirname` (relative to the working directory): keep that inside tmp_path
    monkeypatch.chdir(tmp_path)
    check(type(estimator).__name__, clone(estimator))
