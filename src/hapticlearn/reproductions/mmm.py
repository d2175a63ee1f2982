"""Zhang et al. (paper 000): object description with multitask-multilabel (MMM) classification.

A composition: a :class:`~hapticlearn.evaluation.Task` per simulated preset (touch ``k`` paired with photo ``k``,
touches without a photo left out), one pipeline per multitask method on the same fused visual-tactile extractor
(fed :class:`~hapticlearn.MultimodalArrays`), and an :class:`~hapticlearn.evaluation.Evaluation` with
:class:`~hapticlearn.model_selection.WithinObjectTrialSplit` (PHAC-2 1:7, VHAC 1:9, five repeats, the same
partitions for every method). The category is the object, as in the paper, so the partitions split an object's
pairs: every score is within-object (``object_overlap``) and says nothing about unseen objects.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin, clone
from sklearn.pipeline import Pipeline
from sklearn.utils.validation import check_is_fitted

from .._multimodal import MultimodalArrays
from ..evaluation import Evaluation, Task, TaskData
from ..model_selection import WithinObjectTrialSplit
from ..utils import logger, run_record, write_json
from ._registry import check_out_dir, register

#: What paper 000's text states (real PHAC-2 / VHAC data); its per-task scores (Figure 9) and parameter counts
#: (Table 6) are in figures the text does not carry.
PUBLISHED = {
    "exact_match_gain_of_mmm": {"value": "5-10 % higher exact match than the other methods", "section": "VI"},
    "partitions": {
        "value": "PHAC-2: one of 8 pairs per object tested (1:7); VHAC: 1:9; five random partitions",
        "section": "IV.C.2",
    },
    "n_parameters": {"value": "hard, soft and cross-stitch sharing differ by about 0.001M (Table 6)", "section": "V.B"},
    "per_task_scores": {
        "value": "Figure 9: AUC for colour, shape, material; accuracy for the category",
        "section": "V.B",
    },
}
#: test:train pairs per object (paper 000, section IV.C.2)
RATIOS = {"phac2": (1, 7), "vhac": (1, 9)}
#: full-mode epochs with Adam at lr 1e-3 (the paper: 250 epochs at lr 2e-5, batch 4)
MAX_EPOCHS = 40
SCORING = ("exact_match", "exact_match_per_head", "f1")
WARNING = (
    "within-object protocol: the partitions split each object's pairs, so every test object has pairs in "
    "training; the scores describe new pairs of known objects, not unseen objects"
)


class ModalityTransformer(TransformerMixin, BaseEstimator):
    """Fit ``transformer`` on one entry of a :class:`~hapticlearn.MultimodalArrays` and replace it by its output."""

    def __init__(self, transformer, *, modality: str = "tactile"):
        self.transformer = transformer
        self.modality = modality

    def fit(self, X, y=None):
        self.transformer_ = clone(self.transformer).fit(X[self.modality], y)
        return self

    def transform(self, X) -> MultimodalArrays:
        check_is_fitted(self)
        return MultimodalArrays({**{k: X[k] for k in X}, self.modality: self.transformer_.transform(X[self.modality])})


class AsTrialSet(TransformerMixin, BaseEstimator):
    """An array of :class:`~hapticlearn.Trial` (an entry of a MultimodalArrays) as a TrialSet; learns nothing."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        from .._trialset import TrialSet

        return TrialSet(list(X))


def load_pairs(data_home=None, *, preset: str, size: str, image_size: int, random_state: int) -> TaskData:
    """Paired cases ``MultimodalArrays(tactile, image)``; PHAC-2's tactile entry holds the raw Trials.

    ``y`` is the merged multi-hot matrix; its labels are named ``head__label`` (heads colour, shape, material,
    category) so that ``exact_match_per_head`` scores every head. ``source`` is the paired TrialSet.
    """
    from ._neural_data import load_mmm_pairs, mmm_tactile

    pairs = load_mmm_pairs(preset, size, image_size=image_size, random_state=random_state)
    trials, groups = pairs["trials"], pairs["groups"]
    if preset == "phac2":  # learned preprocessing: a step of every pipeline, fitted on training pairs
        tactile = np.empty(len(trials), dtype=object)
        tactile[:] = trials.trials
    else:  # nothing learned
        tactile = mmm_tactile(trials, preset)
    table = trials.objects.loc[groups]
    material = trials.multilabels["adjectives" if preset == "phac2" else "materials"].columns
    names = {  # the block order and the sorted names of load_mmm_pairs
        "colour": sorted(set(table["colour"])),
        "shape": sorted(set(table["shape"])),
        "material": list(material),
        "category": sorted(set(groups)),
    }
    classes = np.asarray([f"{head}__{label}" for head, labels in names.items() for label in labels], dtype=object)
    X = MultimodalArrays({"tactile": tactile, "image": pairs["image"]})
    return TaskData(X, pairs["Y"], classes, groups, trials.trial_ids, source=trials)


def _heads(classes) -> dict[str, int]:
    """The blocks of the merged target, in column order: head name -> number of labels."""
    heads = [str(c).split("__", 1)[0] for c in classes]
    return {h: heads.count(h) for h in dict.fromkeys(heads)}


def make_task(preset: str, *, fast: bool, image_size: int, n_repeats: int, seed: int) -> Task:
    """The simulated preset's description task with its within-object protocol."""
    if preset not in RATIOS:
        raise ValueError(f"preset must be one of {sorted(RATIOS)}, got {preset!r}")
    return Task(
        name=f"mmm/{preset}",
        dataset="sim:" + ("phac" if preset == "phac2" else "vhac"),
        target="colour, shape, material, category",
        kind="multilabel",
        data="simulated",
        protocol=lambda data, rs: WithinObjectTrialSplit(RATIOS[preset], n_repeats=n_repeats, random_state=rs),
        objects_held_out=False,
        load_options={
            "preset": preset,
            "size": "tiny" if fast else "default",
            "image_size": image_size,
            "random_state": seed,
        },
        loader=load_pairs,
        description="paper 000: colour, shape, material attributes and category of visual-tactile pairs",
    )


def make_pipelines(preset: str, classes, *, methods, fast: bool, seed: int) -> dict[str, Pipeline]:
    """One pipeline per method; PHAC-2's first step makes the haptic images, fitted on the training pairs."""
    from ..models.torch import MultitaskClassifier
    from ..preprocessing import haptic_image_pipeline

    tasks = [(h, n, "multiclass" if h == "category" else "multilabel") for h, n in _heads(classes).items()]
    steps = []
    if preset == "phac2":  # paper 001's processing, approximating the Gao et al. 2016 one paper 000 cites
        images = Pipeline([("trialset", AsTrialSet()), ("haptic", haptic_image_pipeline("32x150"))])
        steps.append(("tactile", ModalityTransformer(images, modality="tactile")))
    net = {
        "tasks": tasks,
        "visual": "small",
        "max_epochs": 2 if fast else MAX_EPOCHS,
        "lr": 1e-3,
        "batch_size": 16,
        "patience": None,
        "validation_fraction": 0,
        "random_state": seed,
    }
    return {m: Pipeline([*steps, ("net", MultitaskClassifier(method=m, **net))]) for m in methods}


@register(
    "mmm",
    paper="000 Zhang et al., object description from visual and tactile data",
    description="five multitask methods on simulated PHAC-2 / VHAC: exact match, per-head exact match, parameters",
    default_data="simulated PHAC and VHAC presets",
)
def run(
    out_dir,
    *,
    data=None,
    fast: bool = False,
    seed: int = 0,
    presets=("phac2", "vhac"),
    methods: tuple[str, ...] | None = None,
    n_repeats: int | None = None,
    image_size: int = 32,
) -> dict:
    """Run into ``out_dir`` (one Results folder per preset); ``fast``: tiny presets, one repeat, 2 epochs.

    ``methods``: a subset of the five (default all); ``image_size``: the side the simulated 64 x 64 photos are
    sub-sampled to for the small visual CNN.
    """
    from ..models.torch import MULTITASK_METHODS

    if data is not None:
        raise ValueError("mmm runs on the simulated PHAC/VHAC presets; --data is not supported yet")
    methods = list(MULTITASK_METHODS if methods is None else methods)
    if not methods or set(methods) - set(MULTITASK_METHODS):
        raise ValueError(f"methods must be some of {list(MULTITASK_METHODS)}, got {methods}")
    n_repeats = n_repeats or (1 if fast else 5)
    tasks = [make_task(p, fast=fast, image_size=image_size, n_repeats=n_repeats, seed=seed) for p in presets]
    out_dir = check_out_dir(out_dir)  # refused before the training, not after it
    start = time.perf_counter()
    logger.warning("mmm: %s", WARNING)
    table = {}
    for preset, task in zip(presets, tasks):
        evaluation = Evaluation(task, scoring=SCORING, out=out_dir / preset, random_state=seed)
        pipes = make_pipelines(preset, evaluation.load().classes, methods=methods, fast=fast, seed=seed)
        table[preset] = _preset_record(evaluation.run(pipes), pipes, evaluation.load(), task)
    config = dict(fast=fast, presets=list(presets), methods=methods, n_repeats=n_repeats, image_size=image_size)
    results = {
        **run_record({**config, "max_epochs": 2 if fast else MAX_EPOCHS}, seed),
        "reproduction": "mmm",
        "data": "simulated: " + "; ".join(t["source"] for t in table.values()),  # never real data
        "tactile_input": "PHAC-2: 32 x 150 haptic images by paper 001's processing (haptic_image_pipeline, "
        "approximating the Gao et al. 2016 processing paper 000 cites), a pipeline step fitted on each partition's "
        "training pairs; VHAC: PDC and PAC of both NumaTacs resampled to 300",
        "visual_branch": "small CNN from scratch (DenseNet169-on-MINC cannot be had here)",
        "published": PUBLISHED,
        "object_overlap": True,
        "warning": WARNING,
        "results": table,
        "summary": {
            p: {
                m: {"exact_match": round(r["exact_match"], 3), "n_parameters": r["n_parameters"]}
                for m, r in t["methods"].items()
            }
            for p, t in table.items()
        },
        "wall_time_s": time.perf_counter() - start,
    }
    write_json(out_dir / "results.json", results, overwrite=False)
    return results


def _preset_record(results, pipes: dict[str, Pipeline], data: TaskData, task: Task) -> dict[str, Any]:
    """One preset's numbers per pipeline, baselines first: means (and std of exact match) over repeats."""
    summary = results.summary(ci=False).set_index(["pipeline", "metric", "label"])
    s, std = summary["mean"], summary["std"]
    preset, opts = task.load_options["preset"], task.load_options
    heads, n_parameters = _heads(data.classes), _n_parameters(pipes, data)
    per_object = int(np.unique(data.groups, return_counts=True)[1].min())
    n_test = results.manifest[0]["n_test"] // len(np.unique(data.groups))
    methods = {
        p: {
            "exact_match": s[p, "exact_match", ""],
            "exact_match_std": std[p, "exact_match", ""],
            "exact_match_per_head": {h: s[p, "exact_match_per_head", h] for h in heads},
            "f1_mean_over_labels": s[p, "f1", ""],
            "n_parameters": n_parameters.get(p),  # None: a baseline
        }
        for p in dict.fromkeys(results.frame["pipeline"])
    }
    return {
        "source": f"hapticlearn.sim.simulate({task.dataset[4:]!r}, size={opts['size']!r}, "
        f"random_state={opts['random_state']})",
        "results_dir": preset,  # Results.load(out_dir / preset): the tidy table, manifest and predictions
        "protocol": f"{results.record['protocol']['description']}: {n_test} of {per_object} pairs per object "
        f"tested (ratio {RATIOS[preset][0]}:{RATIOS[preset][1]}), repeats: {len(results.manifest)}",
        "n_pairs": len(data.groups),
        "pairs_per_object": per_object,
        "object_overlap": bool(results.frame["object_overlap"].all()),
        "methods": methods,
    }


def _n_parameters(pipes: dict[str, Pipeline], data: TaskData) -> dict[str, int]:
    """Trainable parameters of every method's net on these inputs (built on every pair, not trained)."""
    first = next(iter(pipes.values()))  # the same preprocessing steps in every pipeline
    Xt = clone(first[:-1]).fit_transform(data.X, data.y) if len(first) > 1 else data.X
    return {m: int(clone(p[-1]).set_params(max_epochs=0).fit(Xt, data.y).n_parameters_) for m, p in pipes.items()}
