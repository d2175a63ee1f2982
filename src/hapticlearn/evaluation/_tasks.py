"""The built-in tasks: one per prediction problem of every real corpus, and one per simulated preset.

Real corpora load through the datasets' data home (``--data-home``, ``$HAPTICLEARN_DATA``); each task's protocol
is the honest one the corpus allows (objects held out wherever whole objects can be), flagged where it cannot.
"""

from __future__ import annotations

import numpy as np

from ..model_selection import (
    CategoryCoveringObjectSplit,
    LeaveOneObjectOut,
    ObjectGroupKFold,
    ObjectStratifiedGroupKFold,
    PredefinedObjectSplit,
    WithinObjectTrialSplit,
)
from ._task import Task, TaskData, register_task

__all__: list[str] = []


def _penn_static(data_home=None) -> TaskData:
    """Penn's 188 static features of 600 trials, the 24 adjectives of their 60 objects."""
    from ..datasets import load_phac2_penn_features

    feats = load_phac2_penn_features(data_home=data_home)
    X = feats.features().to_numpy(dtype=float)
    classes = np.asarray(feats.adjective_names, dtype=object)
    return TaskData(X, feats.labels(), classes, feats.groups, feats.trial_ids, source=feats)


def penn_splits(data: TaskData, random_state=None) -> PredefinedObjectSplit:
    """Penn's shipped per-adjective train/test splits (three adjectives divide one object's runs, flagged)."""
    feats = data.source
    names = feats.adjective_names
    folds = np.stack([np.where(feats.splits[a].to_numpy() == "test", 0, -1) for a in names], axis=1)
    return PredefinedObjectSplit(folds, allow_object_overlap=[not feats.is_object_disjoint(a) for a in names])


_REAL = [
    Task(
        "phac2/adjectives",
        dataset="phac2-penn-bolt-features",
        target="adjectives",
        kind="multilabel",
        loader=_penn_static,
        protocol=penn_splits,
        description="24 haptic adjectives of 60 PHAC-2 objects from Penn's 188 static features; Penn's own "
        "per-adjective splits (pass ObjectGroupKFold for object-grouped CV over all 60 objects)",
    ),
    Task(
        "pr2-hold/object",
        dataset="pr2-biotac-hold-6obj",
        target="object_id",
        protocol=lambda data, seed: WithinObjectTrialSplit((1, 4), n_repeats=5, random_state=seed),
        objects_held_out=False,
        description="which of 6 PHAC-2 objects is held (raw BioTacs + gripper, 10 holds each); within object",
    ),
    Task(
        "pr2-hold/adjectives",
        dataset="pr2-biotac-hold-6obj",
        target="adjectives",
        kind="multilabel",
        protocol=lambda data, seed: LeaveOneObjectOut(),
        description="the 24 adjectives of a held-out object from its raw hold signals (leave-one-object-out)",
    ),
    Task(
        "slide20/material",
        dataset="biotac-slide-20mat",
        target="material",
        objects_held_out=False,
        description="which of 20 materials is slid over (one physical sample each, so within-sample trial split)",
    ),
    Task(
        "slide20/roughness",
        dataset="biotac-slide-20mat",
        target="roughness",
        kind="graded",
        protocol=lambda data, seed: LeaveOneObjectOut(),
        description="smooth / middle rough / rough of an unseen material (leave-one-material-out)",
    ),
    Task(
        "slide20/thickness",
        dataset="biotac-slide-20mat",
        target="thickness",
        kind="graded",
        protocol=lambda data, seed: LeaveOneObjectOut(),
        description="the thickness class of an unseen material (leave-one-material-out)",
    ),
    Task(
        "vt60/category",
        dataset="vt60-visuotactile",
        target="category",
        protocol=lambda data, seed: ObjectStratifiedGroupKFold(6, random_state=seed),
        description="which of 10 classes an unseen instance belongs to (6 instances per class, one held out)",
    ),
    Task(
        "vt60/instance",
        dataset="vt60-visuotactile",
        target="object_id",
        objects_held_out=False,
        description="which of 60 instances is touched (new touches of known instances; within object)",
    ),
]

_SIMULATED = [
    Task(
        "sim-phac/adjectives",
        dataset="sim:phac",
        target="adjectives",
        kind="multilabel",
        data="simulated",
        protocol=lambda data, seed: ObjectGroupKFold(5, random_state=seed),
        load_options={"size": "tiny", "random_state": 0},
        description="simulated PHAC corpus (BioTacs + gripper, 5 EPs): adjectives of unfelt objects",
    ),
    Task(
        "sim-phac/hardness",
        dataset="sim:phac",
        target="hardness",
        kind="graded",
        data="simulated",
        protocol=lambda data, seed: CategoryCoveringObjectSplit(test_size=0.25, n_repeats=3, random_state=seed),
        load_options={"size": "tiny", "random_state": 0},
        description="simulated PHAC corpus: graded hardness of unfelt objects (paper 001's protocol)",
    ),
    Task(
        "sim-vhac/material",
        dataset="sim:vhac",
        target="material",
        data="simulated",
        protocol=lambda data, seed: ObjectStratifiedGroupKFold(3, random_state=seed),
        load_options={"size": "tiny", "random_state": 0},
        description="simulated VHAC corpus (Kinova + NumaTac grasps, photos): material of unfelt objects",
    ),
    Task(
        "sim-nico/object",
        dataset="sim:nico",
        target="object_id",
        data="simulated",
        objects_held_out=False,
        load_options={"size": "tiny", "random_state": 0},
        description="simulated NICO-hand squeezes (52 steps x 8 channels): which object (paper 003; within object)",
    ),
    Task(
        "sim-vt/category",
        dataset="sim:vt",
        target="category",
        data="simulated",
        protocol=lambda data, seed: ObjectStratifiedGroupKFold(2, random_state=seed),
        load_options={"size": "tiny", "random_state": 0},
        description="simulated optical-touch + photo corpus: category of unfelt objects",
    ),
    Task(
        "demo/material",
        dataset="demo",
        target="material",
        data="simulated",
        protocol=lambda data, seed: ObjectStratifiedGroupKFold(3, random_state=seed),
        load_options={"n_objects": 12, "n_trials": 4, "random_state": 0},
        description="the built-in demo corpus (squeeze and slide of 12 objects): material of unfelt objects",
    ),
]

for _task in _REAL + _SIMULATED:
    register_task(_task)
