"""The tactile benchmark tasks: PHAC-2 adjectives (Penn features), PR2 HOLD raw, BioTac sliding, and a demo task.

Each task's ``setup`` loads the data (a few objects in fast mode), picks the honest protocol the corpus allows and
computes the label-free inputs once (trial by trial, cached under the benchmark's ``out``); its pipelines are the
papers' methods as the reproductions build them (``chu2013``, ``gao2020``) beside modern baselines and the tactile
1D CNN trained on the real signals.
"""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.ensemble import HistGradientBoostingClassifier
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import QuantileTransformer, StandardScaler

from ..evaluation import TaskData, get_task
from ..features import PENN_STATIC_NAMES
from ..model_selection import LeaveOneObjectOut, PredefinedObjectSplit, WithinObjectTrialSplit
from ..models import (
    AdjectiveChainClassifier,
    LinearSVMCV,
    PerLabelClassifier,
    SafeBinaryClassifier,
    StaticBestEPClassifier,
    ep_columns_from_names,
    make_classifier,
)
from ..preprocessing import subsample_to
from ._protocols import RepeatedObjectGroupKFold
from ._spec import BenchmarkPipeline, BenchmarkSetup, BenchmarkTask, register_benchmark_task
from ._threshold import ObjectSelectThresholdClassifier, ObjectThresholdClassifier

__all__: list[str] = []

#: Time points every raw series is resampled to (gao2020's 200).
N_TIMEPOINTS = 200
#: Time points of the haptic image (paper 001's 32 x 32 layout has 32).
HAPTIC_IMAGE_POINTS = 32
#: chu2013's fast grid of the boosting learner.
FAST_GRID = {"learning_rate": [0.2], "n_estimators": [20], "max_depth": [2]}


# -- estimators shared by the tasks ----------------------------------------------------------------------------------


def _logreg(seed: int, C: float = 0.1):
    """chu2013's modern baseline: quantile-normalised features (the TDC column has outliers) → balanced logistic."""
    return make_pipeline(
        QuantileTransformer(n_quantiles=100, output_distribution="normal"),
        make_classifier("logistic_regression", random_state=seed, C=C, class_weight="balanced"),
    )


def _hgb(seed: int, fast: bool):
    """Histogram gradient boosting, unweighted: with ``class_weight`` its weighted-percentile binning took minutes
    per fit on this machine (188 features), without it about one CPU second."""
    return HistGradientBoostingClassifier(max_iter=50 if fast else 200, learning_rate=0.1, max_leaf_nodes=15,
                                          random_state=seed)


def _soft_vote(seed: int, fast: bool):
    """Mean of the probabilities of the quantile logistic regression and the boosting (two different biases)."""
    from sklearn.ensemble import VotingClassifier

    return VotingClassifier([("logreg", _logreg(seed)), ("hgb", _hgb(seed, True))], voting="soft")


def _ep_logreg(seed: int, columns: list[int]):
    """The quantile logistic regression on one EP's columns only (feature selection by EP, as paper 004)."""
    from sklearn.compose import ColumnTransformer

    return make_pipeline(ColumnTransformer([("ep", "passthrough", list(columns))]), _logreg(seed))


def _select_threshold(seed: int, fast: bool):
    """Per adjective, the best of logistic regressions (all features, two strengths, each EP alone) and the soft
    vote, with its threshold, chosen by F1 on inner object folds (:class:`ObjectSelectThresholdClassifier`)."""
    candidates = [("logreg", _logreg(seed)), ("logreg_C0.01", _logreg(seed, C=0.01))]
    if not fast:
        candidates.append(("vote", _soft_vote(seed, fast)))
    candidates += [(f"logreg_{ep}", _ep_logreg(seed, cols)) for ep, cols in PENN_EP_COLUMNS.items()]
    return ObjectSelectThresholdClassifier(candidates, cv=3, random_state=seed)


def _rocket(kind: str, seed: int, fast: bool):
    return make_classifier(kind, random_state=seed, n_kernels=1000 if fast else 4000)


def _tactile_cnn(seed: int, fast: bool, *, max_epochs: int = 60):
    """The tactile 1D CNN of paper 000 on real signals, early-stopped on held-out training *objects* (the engine's)."""
    from ..models.torch import TactileCNNClassifier

    return TactileCNNClassifier(max_epochs=3 if fast else max_epochs, lr=1e-3, batch_size=32, patience=10,
                                dropout=0.3, validation_fraction=0.2, random_state=seed, device="cpu")


def _haptic_image_cnn(seed: int, fast: bool, *, max_epochs: int = 60, multilabel: bool = False):
    """The haptic-image CNN of paper 001 on the raw signals as a channels x 32 image (grouped convolutions per
    channel), one head per adjective for the multilabel tasks; the engine's early stopping on training objects."""
    from ..models.torch import HapticImageCNNClassifier

    return HapticImageCNNClassifier(max_epochs=3 if fast else max_epochs, lr=1e-3, batch_size=32, patience=10,
                                    validation_fraction=0.2, category_from_heads=not multilabel, random_state=seed,
                                    device="cpu")


def _float32(X: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(X, dtype=np.float32)


# -- PHAC-2 adjectives, Penn features --------------------------------------------------------------------------------

_PENN_FAST_ADJECTIVES = 4
#: The Penn table's columns: 47 static features of each EP, EP after EP (``squeeze__pdc_rise_count_f0``, ...).
PENN_EP_COLUMNS = ep_columns_from_names([f"{ep}/{name}" for ep in ("squeeze", "hold", "slow_slide", "fast_slide")
                                         for name in PENN_STATIC_NAMES])
_PENN_FAST_OBJECTS = 20


def _penn_data(data_home, fast: bool) -> tuple[TaskData, Any, list[str]]:
    """The Penn static table (all 60 objects; the first adjectives only in fast mode)."""
    data = get_task("phac2/adjectives").load(data_home)
    feats = data.source
    names = list(feats.adjective_names)
    keep = names[:_PENN_FAST_ADJECTIVES] if fast else names
    cols = [names.index(a) for a in keep]
    data = TaskData(data.X, data.y[:, cols], np.asarray(keep, dtype=object), data.groups, data.trial_ids,
                    source=feats)
    return data, feats, keep


def _penn_setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
    data, feats, keep = _penn_data(data_home, fast)
    folds = np.stack([np.where(feats.splits[a].to_numpy() == "test", 0, -1) for a in keep], axis=1)
    protocol = PredefinedObjectSplit(folds, allow_object_overlap=[not feats.is_object_disjoint(a) for a in keep])
    hmm = {a: feats.hmm_scores(a).to_numpy(dtype=float) for a in keep}
    return BenchmarkSetup(data, protocol, {"static": data.X, "hmm_scores": lambda adjective: hmm[adjective]},
                          note="Penn's own per-adjective splits; nice/sticky/unpleasant divide one object's runs "
                          "(object_overlap)")


def _penn_cv_setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
    data, _, _ = _penn_data(data_home, fast)
    if fast:  # a few objects
        objects = np.unique(data.groups)[:_PENN_FAST_OBJECTS]
        rows = np.flatnonzero(np.isin(data.groups, objects))
        data = TaskData(data.X[rows], data.y[rows], data.classes, data.groups[rows], data.trial_ids[rows],
                        source=data.source)
    protocol = RepeatedObjectGroupKFold(5, n_repeats=1 if fast else 2, random_state=seed)
    return BenchmarkSetup(data, protocol, {"static": data.X})


def _penn_pipelines(per_label: bool) -> dict[str, BenchmarkPipeline]:
    """Per-label (Penn splits: every adjective on its own) or multilabel (object CV) versions of the methods."""
    wrap = SafeBinaryClassifier if per_label else PerLabelClassifier

    def best_ep(seed, fast):
        return wrap(StaticBestEPClassifier(PENN_EP_COLUMNS, param_grid=FAST_GRID if fast else None,
                                           cv=2 if fast else 3, random_state=seed))

    pipes = {
        "chu2013_static_best_ep": BenchmarkPipeline(
            best_ep, "static", family="paper", slow=False,
            description="paper 004's boosting per EP, tuned and EP-selected on inner object folds (chu2013)"),
        "logreg_quantile": BenchmarkPipeline(
            lambda seed, fast: wrap(_logreg(seed)), "static",
            description="quantile-normalised 188 static features → class-balanced logistic regression (chu2013)"),
        "logreg_threshold": BenchmarkPipeline(
            lambda seed, fast: wrap(ObjectThresholdClassifier(_logreg(seed), cv=3, random_state=seed)), "static",
            description="the same, its decision threshold tuned for F1 on inner object folds"),
        "ensemble_threshold": BenchmarkPipeline(
            lambda seed, fast: wrap(ObjectThresholdClassifier(_soft_vote(seed, fast), cv=3, random_state=seed)),
            "static", description="soft vote of the logistic regression and boosting, threshold tuned on inner "
            "object folds"),
        "select_threshold": BenchmarkPipeline(
            lambda seed, fast: wrap(_select_threshold(seed, fast)), "static", slow=True,
            description="per adjective: logistic regressions (all features, C 0.1 / 0.01, each EP alone) and the "
            "soft vote, the best with its threshold chosen by F1 on inner object folds"),
        "hgb_static": BenchmarkPipeline(
            lambda seed, fast: wrap(_hgb(seed, fast)), "static",
            description="188 static features → HistGradientBoosting"),
        "random_forest": BenchmarkPipeline(
            lambda seed, fast: wrap(make_classifier("random_forest", random_state=seed, n_estimators=300,
                                                    class_weight="balanced_subsample", min_samples_leaf=2)),
            "static", slow=True, description="class-balanced random forest (chu2013)"),
    }
    if per_label:
        pipes["chu2013_svm_hmm_scores"] = BenchmarkPipeline(
            lambda seed, fast: SafeBinaryClassifier(LinearSVMCV(C_grid=(0.1, 1.0) if fast else
                                                                (0.01, 0.1, 1.0, 10.0), cv=2 if fast else 3,
                                                                random_state=seed)),
            "hmm_scores", family="paper", leaky=True,
            description="paper 004's SVM on Penn's HMM scores; the HMMs were trained on the test objects (LEAKY)")
    else:
        pipes["chain_logreg"] = BenchmarkPipeline(
            lambda seed, fast: AdjectiveChainClassifier(_logreg(seed), order="random", random_state=seed),
            "static", description="classifier chain of the logistic regressions (uses label correlations)")
        pipes["chain_ensemble"] = BenchmarkPipeline(
            lambda seed, fast: ChainEnsemble(_logreg(seed), n_chains=3 if fast else 10, random_state=seed),
            "static", slow=False, description="ensemble of randomly ordered chains, averaged probabilities")
    return pipes


# -- raw tactile series: PR2 HOLD and BioTac sliding ---------------------------------------------------------------


def _raw_inputs(trials, memory, key: str, *, fingers=None) -> dict[str, Any]:
    """The raw series resampled to 200 points, their channel statistics and PHAC static features (label-free)."""

    def compute(key: str, n_trials: int, trials=None):
        from ..features import ChannelStatistics, PHACStaticFeatures

        arr = _float32(trials.to_array(None, None if fingers is None else list(fingers), n_timepoints=N_TIMEPOINTS,
                                       antialias=True))
        stats = ChannelStatistics().fit_transform(trials)
        static = None
        if fingers is not None:  # the BioTac slides: gao2020's PHAC-1 static features of one BioTac
            static = PHACStaticFeatures(eps=["slide"], fingers=tuple(fingers), gripper=None).fit_transform(trials)
        return {"raw": arr, "stats": np.asarray(stats, dtype=float),
                "static": None if static is None else np.asarray(static, dtype=float)}

    cached = memory.cache(compute, ignore=["trials"]) if memory is not None else compute
    # the key names the trials themselves: two fast tasks may pick different materials with the same count
    ids = hashlib.sha256("\n".join(map(str, trials.trial_ids)).encode()).hexdigest()[:16]
    out = cached(f"{key} trials={ids}", len(trials), trials=trials)
    # paper 001's image: every channel sub-sampled (its "compression") to 32 points, channels as rows
    out["haptic_image"] = np.ascontiguousarray(subsample_to(out["raw"], HAPTIC_IMAGE_POINTS))
    return {k: v for k, v in out.items() if v is not None}


def _subset(trials, objects):
    return trials[np.isin(trials.groups, list(objects))]


def _hold_setup(task_name: str):
    def setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
        task = get_task(task_name)
        trials = task.load_trials(data_home)
        if fast:  # 4 objects, 5 holds each
            keep = np.isin(trials.groups, np.unique(trials.groups)[:4])
            keep &= trials.metadata.groupby("object_id").cumcount().to_numpy() < 5
            trials = trials[keep]
        data = task.from_trials(trials)
        protocol = (WithinObjectTrialSplit((1, 4), n_repeats=1 if fast else 5, random_state=seed)
                    if task_name.endswith("object") else LeaveOneObjectOut())
        inputs = _raw_inputs(trials, memory, f"pr2-hold fast={fast}")
        return BenchmarkSetup(data, protocol, inputs)

    return setup


def _slide_setup(task_name: str):
    def setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
        task = get_task(task_name)
        trials = task.load_trials(data_home, trials=range(1, 9) if fast else None)
        if fast:  # 6 materials covering the target's classes (2 of each roughness, 3 of each thickness), 8 slides
            table = trials.objects  # each: every leave-one-material-out fold then trains on both thickness classes
            by = "thickness" if task_name.endswith("thickness") else "roughness"
            picks = table.groupby(by).head(3 if by == "thickness" else 2).index[:6]
            trials = _subset(trials, picks)
        data = task.from_trials(trials)
        if task_name.endswith("material"):
            protocol = WithinObjectTrialSplit((1, 4), n_repeats=1 if fast else 3, random_state=seed)
        else:
            protocol = LeaveOneObjectOut()
        inputs = _raw_inputs(trials, memory, f"slide20 fast={fast}", fingers=("biotac0",))
        return BenchmarkSetup(data, protocol, inputs)

    return setup


def _raw_pipelines(*, multilabel: bool = False, static: bool = False, cnn_epochs: int = 60, within: bool = False):
    """The raw-signal methods; ``within``: a within-object task, whose CNN validates on held-out *trials* (an
    object-disjoint validation split would hold out whole classes of an object-identity task)."""
    wrap = PerLabelClassifier if multilabel else (lambda est: est)
    net = TrialValidated if within else (lambda est: est)
    pipes: dict[str, BenchmarkPipeline] = {}
    if static:
        pipes["gao2020_static_rf"] = BenchmarkPipeline(
            lambda seed, fast: make_classifier("random_forest", random_state=seed, n_estimators=100 if fast else 300),
            "static", family="paper", description="PHAC-1 static features of the BioTac → random forest (gao2020)")
        pipes["static_hgb"] = BenchmarkPipeline(lambda seed, fast: _hgb(seed, fast), "static",
                                                description="PHAC-1 static features → HistGradientBoosting")
    pipes["minirocket"] = BenchmarkPipeline(
        lambda seed, fast: _rocket("minirocket", seed, fast), "raw", family="paper" if static else "classical",
        description="MiniRocket (4 000 kernels, as gao2020) → ridge")
    pipes["multirocket"] = BenchmarkPipeline(lambda seed, fast: _rocket("multirocket", seed, fast), "raw",
                                             slow=True, description="MultiRocket → ridge")
    pipes["stats_hgb"] = BenchmarkPipeline(lambda seed, fast: wrap(_hgb(seed, fast)), "stats",
                                           description="channel statistics → HistGradientBoosting")
    pipes["stats_logreg"] = BenchmarkPipeline(
        lambda seed, fast: wrap(make_pipeline(StandardScaler(), make_classifier(
            "logistic_regression", random_state=seed, C=0.1, class_weight="balanced"))), "stats",
        description="channel statistics → logistic regression")
    pipes["tactile_cnn"] = BenchmarkPipeline(
        lambda seed, fast: net(_tactile_cnn(seed, fast, max_epochs=cnn_epochs)), "raw", family="neural",
        description=f"tactile 1D CNN of paper 000 ({cnn_epochs} epochs max, early stopping on training objects)")
    pipes["haptic_image_cnn"] = BenchmarkPipeline(
        lambda seed, fast: net(_haptic_image_cnn(seed, fast, max_epochs=cnn_epochs, multilabel=multilabel)),
        "haptic_image", family="neural",
        description=f"haptic-image CNN of paper 001 on channels x {HAPTIC_IMAGE_POINTS} images ({cnn_epochs} epochs "
        "max, early stopping on training objects)")
    if multilabel:  # rocket's ridge takes a 0/1 label matrix as it is
        pipes["minirocket"] = BenchmarkPipeline(lambda seed, fast: _rocket("minirocket", seed, fast), "raw",
                                                description="MiniRocket → ridge (one output per adjective)")
    return pipes


class TrialValidated(ClassifierMixin, BaseEstimator):
    """Fit a torch estimator without ``groups``, so its early stopping validates on a stratified share of the
    training *trials*: for within-object tasks, where every object is a class seen in training."""

    def __init__(self, estimator):
        self.estimator = estimator

    def fit(self, X, y):
        self.estimator_ = clone(self.estimator).fit(X, y)
        self.classes_ = self.estimator_.classes_
        return self

    def predict(self, X):
        return self.estimator_.predict(X)

    def predict_proba(self, X):
        return self.estimator_.predict_proba(X)


class ChainEnsemble(ClassifierMixin, BaseEstimator):
    """Ensemble of ``n_chains`` randomly ordered classifier chains; probabilities averaged, cut at 0.5."""

    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator, *, n_chains: int = 10, random_state: int | None = None):
        self.estimator = estimator
        self.n_chains = n_chains
        self.random_state = random_state

    def fit(self, X, y, groups=None):
        seeds = np.random.SeedSequence(self.random_state or 0).generate_state(self.n_chains)
        self.chains_ = [AdjectiveChainClassifier(self.estimator, order="random", random_state=int(s)).fit(
            X, y, groups=groups) for s in seeds]
        self.n_labels_ = np.asarray(y).shape[1]
        return self

    def predict_proba(self, X) -> np.ndarray:
        return np.mean([c.predict_proba(X) for c in self.chains_], axis=0)

    def predict(self, X) -> np.ndarray:
        return (self.predict_proba(X) >= 0.5).astype(int)


# -- the simulated demo task, so the machinery is tested everywhere -------------------------------------------------


def _demo_setup(data_home, fast: bool, seed: int, memory) -> BenchmarkSetup:
    task = get_task("demo/material")
    data = task.load(data_home)
    trials = data.source
    inputs = _raw_inputs(trials, memory, "demo")
    return BenchmarkSetup(data, task.default_protocol(data, seed), inputs)


_TASKS = [
    BenchmarkTask(
        "phac2/adjectives@penn", "phac2/adjectives", _penn_setup, _penn_pipelines(True),
        metric="f1", scoring=("precision", "recall"),
        protocol="Penn's per-adjective train/test splits (3 of 24 divide one object's runs: object_overlap)",
        description="24 PHAC-2 adjectives of unfelt objects from Penn's 188 static features"),
    BenchmarkTask(
        "phac2/adjectives@cv", "phac2/adjectives", _penn_cv_setup, _penn_pipelines(False),
        metric="f1", scoring=("f1_by_object", "exact_match"),
        protocol="object-grouped 5-fold CV over all 60 objects, 2 repeats",
        description="the same adjectives, every object tested (label-correlation methods eligible)"),
    BenchmarkTask(
        "pr2-hold/object", "pr2-hold/object", _hold_setup("pr2-hold/object"), _raw_pipelines(within=True),
        metric="accuracy", scoring=("f1_macro",),
        protocol="within object (1 test : 4 train holds per object, 5 repeats; object_overlap by design)",
        description="which of 6 PHAC-2 objects is held, raw BioTacs + gripper"),
    BenchmarkTask(
        "pr2-hold/adjectives", "pr2-hold/adjectives", _hold_setup("pr2-hold/adjectives"),
        _raw_pipelines(multilabel=True), metric="f1", scoring=("f1_by_object",),
        protocol="leave-one-object-out (6 objects)",
        description="the 24 adjectives of a held-out object from its raw hold signals"),
    BenchmarkTask(
        "slide20/material", "slide20/material", _slide_setup("slide20/material"),
        _raw_pipelines(static=True, cnn_epochs=60, within=True), metric="accuracy", scoring=("f1_macro",),
        protocol="within sample (1 test : 4 train slides per material, 3 repeats; object_overlap by design)",
        description="which of 20 materials (one physical sample each)"),
    BenchmarkTask(
        "slide20/roughness", "slide20/roughness", _slide_setup("slide20/roughness"),
        _raw_pipelines(static=True, cnn_epochs=30), metric="accuracy", scoring=("f1_weighted",),
        protocol="leave-one-material-out (20 materials)",
        description="smooth / middle rough / rough of an unseen material"),
    BenchmarkTask(
        "slide20/thickness", "slide20/thickness", _slide_setup("slide20/thickness"),
        _raw_pipelines(static=True, cnn_epochs=30), metric="accuracy", scoring=("f1_weighted",),
        protocol="leave-one-material-out (20 materials)",
        description="the thickness class of an unseen material"),
    BenchmarkTask(
        "demo/material", "demo/material", _demo_setup,
        {k: v for k, v in _raw_pipelines().items() if k in ("minirocket", "stats_hgb", "stats_logreg", "tactile_cnn")},
        metric="accuracy", protocol="object-stratified 3-fold CV (simulated demo corpus)", real=False,
        description="material of unfelt simulated objects: tests the benchmark machinery everywhere"),
]

for _task in _TASKS:
    register_benchmark_task(_task)
