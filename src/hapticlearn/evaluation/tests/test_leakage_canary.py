"""The leakage canary, on every registered task: permuted labels fall to chance; a leak is caught or flagged.

Labels are permuted across objects (each object keeps one consistent label). An honest pipeline's score must then
lie inside the permutation null of its own predictions (:func:`permutation_interval`, 99 %), not above a
hand-picked threshold. Where whole objects cannot be held out (one physical sample per class), every row must be
flagged ``object_overlap``. A protocol that puts test objects in training is refused by the straddling guard, and
one that declares the overlap is flagged and visibly beats the null (the canary has power).
"""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.ensemble import RandomForestClassifier
from sklearn.model_selection import KFold
from sklearn.pipeline import make_pipeline

from hapticlearn import TrialSet
from hapticlearn.evaluation import (
    Evaluation,
    get_task,
    list_tasks,
    permutation_interval,
    permute_labels_across_objects,
)
from hapticlearn.features import ChannelStatistics
from hapticlearn.model_selection import ObjectOverlapError, WithinObjectTrialSplit
from hapticlearn.models import PerLabelClassifier


class _Summary(TransformerMixin, BaseEstimator):
    """Cheap trial-wise features: channel statistics of the signals, else intensity statistics of the images."""

    def fit(self, X, y=None):
        return self

    def transform(self, X):
        if not isinstance(X, TrialSet):
            return np.asarray(X, dtype=float)
        if X[0].eps:
            return ChannelStatistics().fit_transform(X)
        rows = []
        for trial in X:
            img = np.asarray(next(iter(trial.images.values())), dtype=float)[::8, ::8]
            rows.append([img.mean(), img.std(), *np.quantile(img, [0.1, 0.5, 0.9])])
        return np.asarray(rows)


def _pipeline(multilabel: bool = False):
    forest = RandomForestClassifier(30, max_depth=6, random_state=0, n_jobs=1)
    return make_pipeline(_Summary(), PerLabelClassifier(forest) if multilabel else forest)


REAL = set(list_tasks("real"))


@pytest.mark.parametrize(
    "name", [pytest.param(n, marks=pytest.mark.realdata) if n in REAL else n for n in list_tasks()]
)
def test_permuted_labels_fall_to_chance_or_are_flagged(name, request):
    task = get_task(name)
    data_home = request.getfixturevalue("shared_datasets") if name in REAL else None  # skips where absent
    data = permute_labels_across_objects(task.load(data_home), random_state=1)
    protocol = task.default_protocol(data, random_state=0)
    joint = task.kind == "multilabel" and not getattr(protocol, "per_label", False)
    results = Evaluation(task, protocol=protocol, data=data).run({"honest": _pipeline(joint)})
    frame = results.frame
    if not task.objects_held_out:
        assert frame["object_overlap"].all(), "a within-object protocol must flag every row"
        return
    straddling = {(m["scope"], m["fold"]) for m in results.manifest if m["straddling_objects"]}
    flagged = frame.loc[frame["object_overlap"], ["label", "fold"]].drop_duplicates()
    assert {(r.label, r.fold) for r in flagged.itertuples()} == straddling  # flags exactly the straddling folds
    assert not frame["leaky"].any()
    metric = frame["metric"].iloc[0]
    observed, low, high = permutation_interval(results, "honest", metric, n_permutations=300)
    assert low <= observed <= high, f"{name}: permuted-label {metric} {observed:.3f} outside null [{low:.3f}, {high:.3f}]"


def test_trial_level_folds_are_refused_by_the_guard():
    task = get_task("demo/material")
    with pytest.raises(ObjectOverlapError, match="straddle train and test"):
        Evaluation(task, protocol=KFold(4, shuffle=True, random_state=0)).run({"rf": _pipeline(False)})


def test_a_declared_leak_is_flagged_and_beats_the_null():
    """Within-object folds on permuted labels: the model recognises the objects, so it scores far above chance."""
    task = get_task("demo/material")
    data = permute_labels_across_objects(task.load(), random_state=1)
    protocol = WithinObjectTrialSplit((1, 3), n_repeats=2, random_state=0)
    results = Evaluation(task, protocol=protocol, data=data).run({"rf": _pipeline(False)})
    assert results.frame["object_overlap"].all()
    observed, low, high = permutation_interval(results, "rf", "accuracy", n_permutations=300)
    assert observed > high
