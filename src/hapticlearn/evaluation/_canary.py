"""The leakage canary: with labels permuted across objects an honest pipeline must score like chance.

:func:`permute_labels_across_objects` gives every object the labels of another object (each object keeps one
consistent label, so nothing about the task's structure changes but the link between touch and label).
:func:`permutation_interval` is the null interval of a metric for the predictions a pipeline actually made: the
true labels are permuted across the test objects many times while the predictions stay fixed. A pipeline trained
on permuted labels has predictions independent of the test labels, so its score lies in that interval unless
something leaked (a test object in training, a feature computed from labels). No hand-picked threshold.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils import check_random_state

from ._results import Results
from ._scoring import aligned, score
from ._task import TaskData

__all__ = ["permutation_interval", "permute_labels_across_objects"]


def permute_labels_across_objects(data: TaskData, random_state=None) -> TaskData:
    """A copy of ``data`` whose objects carry the labels of a random permutation of the objects.

    Raises if an object's trials disagree on their label (object-level labels are what is permuted).
    """
    groups = np.asarray(data.groups)
    _, first, inverse = np.unique(groups, return_index=True, return_inverse=True)
    y = np.asarray(data.y)
    per_object = y[first]
    if not np.array_equal(per_object[inverse], y):
        raise ValueError("permute_labels_across_objects: some object's trials have different labels")
    perm = check_random_state(random_state).permutation(len(first))
    return TaskData(data.X, per_object[perm][inverse], data.classes, groups, data.trial_ids, source=data.source)


def permutation_interval(
    results: Results,
    pipeline: str,
    metric: str,
    *,
    n_permutations: int = 1000,
    level: float = 0.99,
    random_state=0,
    exclude_overlap: bool = True,
) -> tuple[float, float, float]:
    """``(observed, low, high)``: the fold-mean ``metric`` of ``pipeline`` and the central ``level`` interval of
    its null, with the true labels permuted across the tested objects and the predictions kept: within each
    fold where every fold tests several objects (a stratified design keeps its label counts), else across all
    tested objects with one object -> label map for every fold (leave-one-object-out).

    For per-label protocols the metric is averaged over labels (every label permuted on its own). Folds whose
    objects straddle train and test are left out unless ``exclude_overlap=False`` (they are flagged already, and
    a model may recognise their objects: the null does not apply to them).
    """
    straddling = {(m["scope"], m["fold"]) for m in results.manifest if m["straddling_objects"]}
    entries = [
        e
        for e in results.folds
        if e["pipeline"] == pipeline and not (exclude_overlap and (e["scope"], e["fold"]) in straddling)
    ]
    if not entries:
        raise KeyError(f"no fold of pipeline {pipeline!r} in these results (without straddling objects)")
    per_label = any(e["scope"] for e in entries)
    kind = "binary" if per_label else results.record["kind"]
    classes = np.asarray(results.record["classes"], dtype=object) if not per_label else np.asarray([0, 1])
    folds = []
    for e in entries:
        yt, yp = aligned(e["y_true"], e["y_pred"])
        groups = np.asarray(e["object_ids"], dtype=object)
        _, first, inverse = np.unique(groups, return_index=True, return_inverse=True)
        folds.append((e["scope"], yt, yp, groups, first, inverse))
    # permute within each fold where every fold tests several objects (keeps a stratified design's label counts),
    # else across all tested objects of a scope, one object -> label map for every fold (leave-one-object-out)
    within = all(len(f[4]) >= 2 for f in folds)
    pooled: dict[str, dict] = {}
    for scope, yt, _, groups, first, _ in folds:
        for g, i in zip(groups[first], first):
            pooled.setdefault(scope, {}).setdefault(g, yt[i])
    tables = {sc: (list(m), np.asarray(list(m.values()))) for sc, m in pooled.items()}

    def value(rng: np.random.RandomState | None) -> float:
        relabel = {}
        if rng is not None and not within:
            for sc, (objects, labels) in tables.items():
                relabel[sc] = dict(zip(objects, labels[rng.permutation(len(objects))]))
        out = []
        for sc, yt, yp, groups, first, inverse in folds:
            if rng is not None and within:
                yt = yt[first][rng.permutation(len(first))][inverse]
            elif rng is not None:
                yt = np.asarray([relabel[sc][g] for g in groups])
            out.append(score(metric, kind, yt, yp, classes, groups)[""])
        return float(np.mean(out))

    rng = check_random_state(random_state)
    null = np.array([value(rng) for _ in range(n_permutations)])
    alpha = (1 - level) / 2
    return value(None), float(np.quantile(null, alpha)), float(np.quantile(null, 1 - alpha))
