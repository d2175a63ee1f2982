"""Gao et al. 2018 (paper 001): recognising multi-modal haptic images with the grouped CNN.

Task: the five heads of 001 §3.1 (hardness, thermal conductivity, roughness, texture, category) of unfelt objects, a
multioutput target scored with weighted F1 per head. Protocol: 001 §3.7's random object split with every category
on both sides (about 10 of 56 objects held out; ``n_splits`` repeats it). Pipelines: one per image layout of
Tables II-V, each the instances of 001 (both BioTacs of a trial, §3.7, at the five sub-sampling offsets of §3.4,
training and test alike as the paper's 4,600 / 1,000 images, every test image scored), then
:func:`~hapticlearn.preprocessing.haptic_image_pipeline` (§3.2 normalisation, §3.3 electrode PCA, §3.5 trimming,
§3.6 images) and the five-head CNN of §4, all fitted on the training objects of each split by the
:class:`~hapticlearn.evaluation.Evaluation`. The single-modal layouts train and score only the heads their tables
report. As in the paper, the stone and glass objects are dropped (too few).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, MetaEstimatorMixin, clone
from sklearn.utils.validation import check_is_fitted

from ..model_selection import CategoryCoveringObjectSplit
from ..preprocessing import HAPTIC_IMAGE_LAYOUTS, haptic_image_pipeline, subsample_augment
from ..sim import simulate
from ._registry import check_out_dir, register

#: Tables II-V of paper 001 (§5.1, §5.2): weighted F1 in per cent on the real PHAC-2 recordings
PUBLISHED = {
    "PACs (4x32)": {"roughness": 67.4, "texture": 61.4, "category": 64.2},
    "PDCs (4x32)": {"hardness": 46.9, "category": 51.4},
    "Electrodes (16x32)": {"hardness": 47.7, "category": 62.8},
    "TDCs (4x32)": {"thermal_conductivity": 56.4, "category": 59.3},
    "TACs (4x32)": {"thermal_conductivity": 64.0, "category": 68.6},
    "8x32": {"hardness": 58.6, "thermal_conductivity": 62.6, "roughness": 53.8, "texture": 53.5, "category": 60.5},
    "16x32": {"hardness": 58.8, "thermal_conductivity": 63.5, "roughness": 68.3, "texture": 68.8, "category": 69.0},
    "32x32": {"hardness": 73.7, "thermal_conductivity": 67.7, "roughness": 69.9, "texture": 77.5, "category": 74.8},
    "32x16": {"hardness": 55.9, "thermal_conductivity": 68.3, "roughness": 68.9, "texture": 75.6, "category": 67.6},
    "32x8": {"hardness": 57.0, "thermal_conductivity": 67.0, "roughness": 69.4, "texture": 67.4, "category": 67.2},
}
HEADS = ("hardness", "thermal_conductivity", "roughness", "texture", "category")
#: classes per head: hardness 1-6, thermal conductivity 1-6, roughness 1-4, texture 1-3, six categories
HEAD_CLASSES = {"hardness": 6, "thermal_conductivity": 6, "roughness": 4, "texture": 3, "category": 6}
#: table name -> (HapticImage layout, the heads the paper trains on it)
LAYOUTS = {
    "32x32": ("32x32", HEADS),
    "32x16": ("32x16", HEADS),
    "32x8": ("32x8", HEADS),
    "16x32": ("16x32", HEADS),
    "8x32": ("8x32", HEADS),
    "PACs (4x32)": ("pac_4x32", ("roughness", "texture", "category")),
    "PDCs (4x32)": ("pdc_4x32", ("hardness", "category")),
    "Electrodes (16x32)": ("electrodes_16x32", ("hardness", "category")),
    "TDCs (4x32)": ("tdc_4x32", ("thermal_conductivity", "category")),
    "TACs (4x32)": ("tac_4x32", ("thermal_conductivity", "category")),
}
FINGERS = ("biotac0", "biotac1")


def load_trials(size: str = "default", *, random_state: int = 0):
    """The simulated PHAC preset without the stone and glass objects, and its 0-based targets per trial.

    Returns ``(trials, Y, categories)``: ``Y`` has one column per head of :data:`HEADS` (grades minus one,
    the category as an index into ``categories``).
    """
    trials = simulate("phac", size=size, random_state=random_state)
    kept = trials.objects.index[~trials.objects["category"].isin(["stone", "glass"])]
    trials = trials[np.flatnonzero(np.isin(trials.groups, kept))]
    table = trials.objects.loc[trials.groups]
    categories = sorted(table["category"].unique().tolist())
    Y = np.column_stack(
        [table[h].to_numpy(int) - 1 for h in HEADS[:-1]]
        + [table["category"].map({c: k for k, c in enumerate(categories)}).to_numpy(int)]
    )
    return trials, Y, categories


def _load(data_home=None, *, size: str, random_state: int):
    from ..evaluation import TaskData

    trials, Y, _ = load_trials(size, random_state=random_state)
    return TaskData(trials, Y, np.asarray(HEADS, dtype=object), trials.groups, trials.trial_ids, source=trials)


class CategoryCoveringSplit(CategoryCoveringObjectSplit):
    """001 §3.7's object split of the multioutput task: every category (read from the TrialSet) on both sides."""

    def _iter(self, X, y, groups):
        yield from super()._iter(X, X.objects.loc[groups, "category"].to_numpy(), groups)


def make_task(size: str = "default", *, random_state: int = 0):
    """The task: the five heads of the simulated PHAC objects (``size`` ``"tiny"`` or ``"default"``)."""
    from ..evaluation import Task

    return Task(
        "haptic-images/heads",
        dataset="sim:phac",
        target=HEADS,
        kind="multioutput",
        data="simulated",
        loader=_load,
        load_options={"size": size, "random_state": random_state},
        protocol=lambda data, seed: CategoryCoveringSplit(test_size=10 / 56, random_state=seed),
        description="hardness, thermal conductivity, roughness, texture (0-based grades) and category of unfelt "
        "PHAC objects (paper 001, without stone and glass)",
    )


class HapticImageInstances(MetaEstimatorMixin, BaseEstimator):
    """Paper 001's instances of every trial: each BioTac (§3.7) at each sub-sampling offset (§3.4).

    ``fit`` trains ``estimator`` on every instance of the training trials; ``predict`` returns the prediction of
    every instance of the test trials, copy-major, ``n_copies_`` per trial, which
    :class:`~hapticlearn.evaluation.Evaluation` scores one by one (the paper's 1,000 test images). An instance is the
    trial with one BioTac, renamed ``biotac0`` (so one preprocessing serves both), sub-sampled by ``factor`` from one
    offset; ``augment=False`` keeps offset 0 only. ``estimator`` takes a TrialSet and gets the object ids.
    """

    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator, *, factor: int = 5, augment: bool = True, fingers: tuple[str, ...] = FINGERS):
        self.estimator = estimator
        self.factor = factor
        self.augment = augment
        self.fingers = fingers

    def _instances(self, X):
        """``X``'s instances, copy-major: every trial at (finger 0, offset 0), then (finger 0, offset 1), ..."""
        from .._trial import Trial
        from .._trialset import TrialSet

        if not isinstance(X, TrialSet):
            raise TypeError(f"HapticImageInstances needs a TrialSet of BioTac trials, got {type(X).__name__}")
        copies = []
        for finger in self.fingers:
            names = {finger: "biotac0", f"{finger}_pac": "biotac0_pac"}
            for offset in self._offsets():
                for t in subsample_augment(X, factor=self.factor, offsets=[offset])[0]:
                    signals = {ep: {names[m]: s for m, s in ms.items() if m in names} for ep, ms in t.signals.items()}
                    copies.append(Trial(signals, trial_id=f"{t.trial_id}/{finger}", object_id=t.object_id))
        return TrialSet(copies, objects=X.objects, multilabels=X.multilabels)

    def _offsets(self) -> list[int]:
        return list(range(self.factor)) if self.augment else [0]

    def fit(self, X, y, groups=None):
        """Fit ``estimator`` on the instances of ``X``, each with its trial's targets and object id."""
        import sklearn

        instances = self._instances(X)
        self.n_copies_ = len(self.fingers) * len(self._offsets())
        y_all = np.concatenate([np.asarray(y)] * self.n_copies_)
        self.estimator_ = clone(self.estimator)
        if groups is None:
            self.estimator_.fit(instances, y_all)
        else:
            with sklearn.config_context(enable_metadata_routing=True):
                self.estimator_.fit(instances, y_all, groups=np.concatenate([np.asarray(groups)] * self.n_copies_))
        return self

    def predict(self, X) -> np.ndarray:
        """Predictions of every instance of ``X``: ``n_copies_ * len(X)`` rows, copy-major."""
        check_is_fitted(self, "estimator_")
        return self.estimator_.predict(self._instances(X))


def make_pipeline(name: str, *, fast: bool = False, seed: int = 0, augment: bool = True) -> HapticImageInstances:
    """The pipeline of one layout of Tables II-V: instances, 001's preprocessing and images, the CNN of its heads."""
    from sklearn.pipeline import Pipeline

    from ..models.torch import HapticImageCNNClassifier

    layout, heads = LAYOUTS[name]
    cnn = HapticImageCNNClassifier(
        kernels=(5, 3) if HAPTIC_IMAGE_LAYOUTS[layout][1] >= 16 else (3, 2),  # 8-long images need smaller kernels
        max_epochs=2 if fast else 60,
        patience=10,
        random_state=seed,
        classes=[list(range(HEAD_CLASSES[h])) for h in heads],
    )
    return HapticImageInstances(Pipeline([*haptic_image_pipeline(layout).steps, ("cnn", cnn)]), augment=augment)


@register(
    "haptic-images",
    paper="001 Gao et al. 2018, multi-modal haptic images",
    description="five multi-modal and five single-modal haptic image layouts, weighted F1 per head",
    default_data="simulated PHAC preset",
)
def run(
    out_dir,
    *,
    data=None,
    fast: bool = False,
    seed: int = 0,
    layouts: tuple[str, ...] | None = None,
    augment: bool = True,
    n_splits: int = 1,
) -> dict:
    """Run into ``out_dir`` (``results.json``/``.csv``, ``folds.json``, ``published.json``).

    ``fast`` uses the tiny preset, 30 % test objects and 2 epochs. ``augment`` uses the five sub-sampled copies of
    every trial (paper 001 §3.4), otherwise offset 0 only. ``n_splits`` repeats the object split (the paper: one);
    ten test objects make one split's F1 noisy.
    """
    from ..evaluation import Evaluation
    from ..utils import write_json
    from ._neural_data import compare_published

    if data is not None:
        raise ValueError("haptic-images runs on the simulated PHAC preset; --data is not supported yet")
    chosen = tuple(LAYOUTS) if layouts is None else tuple(dict.fromkeys(layouts))
    unknown = sorted(set(chosen) - set(LAYOUTS))
    if unknown:
        raise ValueError(f"layouts: unknown layout(s) {unknown}; choose from {list(LAYOUTS)}")
    if n_splits < 1:
        raise ValueError(f"n_splits must be at least 1, got {n_splits}")
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    task = make_task("tiny" if fast else "default", random_state=seed)
    protocol = CategoryCoveringSplit(test_size=0.3 if fast else 10 / 56, n_repeats=n_splits, random_state=seed)
    pipelines = {name: make_pipeline(name, fast=fast, seed=seed, augment=augment) for name in chosen}
    outputs: dict[str, Any] = {name: LAYOUTS[name][1] for name in chosen if LAYOUTS[name][1] != HEADS}
    results = Evaluation(task, protocol, out=out_dir, random_state=seed).run(pipelines, outputs=outputs)
    comparison = compare_published(
        results,
        "f1_weighted",
        {name: PUBLISHED[name] for name in chosen},
        scale=100,
        ndigits=1,
        note="weighted F1 (%) per head; ours: simulated PHAC trials; published: the real PHAC-2 recordings of "
        "paper 001 (not comparable)",
    )
    comparison["options"] = {
        "fast": fast,
        "seed": seed,
        "layouts": list(chosen),
        "augment": augment,
        "n_splits": n_splits,
    }
    write_json(out_dir / "published.json", comparison, overwrite=False)
    return {**results.to_json(), "published": comparison}
