"""The leakage canary, on every registered task: permuted labels fall to chance; a leak is caught or flagged.

Labels are permuted across objects (each object keeps one consistent label). An honest pipeline's score must then
stay under the upper bound of the permutation null of its own predictions (:func:`permutation_interval`, its
99.95 % quantile: a 1 % family-wise level over the registered tasks), not under a hand-picked threshold. Where
whole objects cannot be held out (one physical sample per class), every row must be flagged ``object_overlap``.
A protocol that puts test objects in training is refused by the straddling guard, and one that declares the
overlap is flagged and visibly beats the null (the canary has power).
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
from hapticlearn.model_selection import ObjectOverlapError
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
    forest = RandomForestClassifier(15, max_depth=6, random_state=0, n_jobs=1)
    return make_pipeline(_Summary(), PerLabelClassifier(forest) if multilabel else forest)


def _forest(multilabel: bool = False):
    """The classifier alone, for features computed once (trial-wise and label-free, so no fold can leak)."""
    return _pipeline(multilabel)[-1]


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
    features = _Summary().transform(data.X)
    results = Evaluation(task, protocol=protocol, data=data).run({"honest": _forest(joint)}, X={"honest": features})
    frame = results.frame
    if not task.objects_held_out:
        assert frame["object_overlap"].all(), "a within-object protocol must flag every row"
        return
    straddling = {(m["scope"], m["fold"]) for m in results.manifest if m["straddling_objects"]}
    flagged = frame.loc[frame["object_overlap"], ["label", "fold"]].drop_duplicates()
    assert {(r.label, r.fold) for r in flagged.itertuples()} == straddling  # flags exactly the straddling folds
    assert not frame["leaky"].any()
    metric = frame["metric"].iloc[0]
    # one-sided: a leak inflates the score; leave-one-object-out may deflate it (the held-out object's class is
    # the rarer one in training), which is no leak. Upper 99.95 % quantile: about 1 % over all tasks (Bonferroni).
    observed, _, high = permutation_interval(results, "honest", metric, n_permutations=2000, level=0.999)
    assert observed <= high + 1e-9, f"{name}: permuted-label {metric} {observed:.3f} above its null's {high:.3f}"


def test_trial_level_folds_are_refused_by_the_guard():
    task = get_task("demo/material")
    with pytest.raises(ObjectOverlapError, match="straddle train and test"):
        Evaluation(task, protocol=KFold(4, shuffle=True, random_state=0)).run({"rf": _pipeline(False)})


class _TrainsOnTestToo:
    """A deliberate leak: every fold trains on all trials, test trials included, and says so."""

    allows_object_overlap = True
    protocol = "leak: test trials in training"

    def split(self, X, y=None, groups=None):
        n = len(groups)
        for fold in np.array_split(np.arange(n), 3):
            yield np.arange(n), fold


def test_a_declared_leak_is_flagged_and_beats_the_null():
    """Test trials in training on permuted labels: the model remembers them, so it scores far above the null."""
    task = get_task("demo/material")
    data = permute_labels_across_objects(task.load(), random_state=1)
    results = Evaluation(task, protocol=_TrainsOnTestToo(), data=data).run({"rf": _pipeline(False)})
    assert results.frame["object_overlap"].all()
    observed, low, high = permutation_interval(results, "rf", "accuracy", n_permutations=300, exclude_overlap=False)
    assert observed > high
