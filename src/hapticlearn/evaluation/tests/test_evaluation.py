"""Task, Evaluation and Results: the tidy table, baselines, manifest, routing of groups, resume, files."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.ensemble import RandomForestClassifier
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler

from hapticlearn.evaluation import Evaluation, Results, Task, TaskData, get_task, list_tasks, register_task
from hapticlearn.evaluation._results import COLUMNS
from hapticlearn.features import ChannelStatistics
from hapticlearn.model_selection import LeaveOneObjectOut, ObjectGroupKFold, PredefinedObjectSplit


def _rf():
    return make_pipeline(ChannelStatistics(), RandomForestClassifier(30, random_state=0))


class _Spy(ClassifierMixin, BaseEstimator):
    """Predicts the training majority (of each column of a 2-D y); records what ``fit`` received."""

    __metadata_request__fit = {"groups": True}
    calls: list = []

    def fit(self, X, y, groups=None):
        type(self).calls.append(None if groups is None else np.asarray(groups).tolist())
        y = np.asarray(y)
        columns = y.reshape(len(y), -1).T
        self.classes_ = np.unique(y)
        self.majority_ = [max(np.unique(c), key=lambda v, c=c: (c == v).sum()) for c in columns]
        self.ndim_ = y.ndim
        return self

    def predict(self, X):
        out = np.tile(np.asarray(self.majority_, dtype=object), (len(X), 1))
        return out[:, 0] if self.ndim_ == 1 else out


def _tiny(y, groups) -> TaskData:
    n = len(groups)
    trial_ids = [f"t{i}" for i in range(n)]
    return TaskData(np.arange(n, dtype=float)[:, None], np.asarray(y), np.unique(y), groups, trial_ids)


def test_demo_task_gives_the_tidy_table_with_baselines_and_manifest():
    res = Evaluation("demo/material").run({"rf": _rf()})
    f = res.frame
    assert list(f.columns) == list(COLUMNS)
    assert set(f["pipeline"]) == {"chance", "majority", "rf"}
    assert set(f["metric"]) == {"accuracy", "f1_macro"}
    assert (f["data"] == "simulated").all() and not f["leaky"].any() and not f["object_overlap"].any()
    assert (f["n_train_objects"] + f["n_test_objects"] == 12).all()
    assert (f["n_train_trials"] + f["n_test_trials"] == 48).all()
    trials = get_task("demo/material").load().trial_ids
    tested = []
    for fold in res.manifest:
        assert not set(fold["train_trials"]) & set(fold["test_trials"])
        assert not set(fold["train_objects"]) & set(fold["test_objects"])
        tested += fold["test_trials"]
    assert sorted(tested) == sorted(trials)  # 3-fold CV tests every trial once
    summary = res.summary(n_boot=200)
    rf = summary[(summary.pipeline == "rf") & (summary.metric == "accuracy")].iloc[0]
    assert rf.ci_low <= rf["mean"] <= rf.ci_high
    majority = summary[(summary.pipeline == "majority") & (summary.metric == "accuracy")].iloc[0]
    assert rf["mean"] > majority["mean"]


def test_same_seed_same_table_and_files_round_trip(tmp_path):
    a = Evaluation("demo/material", out=tmp_path / "a", random_state=3).run({"rf": _rf()})
    b = Evaluation("demo/material", random_state=3).run({"rf": _rf()})
    pd.testing.assert_frame_equal(a.frame, b.frame)
    loaded = Results.load(tmp_path / "a")
    pd.testing.assert_frame_equal(loaded.frame, a.frame, check_dtype=False)
    assert loaded.manifest == a.manifest
    assert loaded.record["seed"] == 3 and loaded.record["task"]["name"] == "demo/material"
    with pytest.raises(FileExistsError, match="results.json exists"):
        Evaluation("demo/material", out=tmp_path / "a").run({"rf": _rf()})


def test_majority_baseline_golden_values():
    # objects a, b (class x, 2 trials each), c (class y, 1 trial); leave-one-object-out
    data = _tiny(["x", "x", "x", "x", "y"], ["a", "a", "b", "b", "c"])
    task = Task("tiny", dataset="demo", target="t", data="simulated")
    res = Evaluation(task, protocol=LeaveOneObjectOut(), data=data).run({"spy": _Spy()})
    acc = res.frame[(res.frame.pipeline == "majority") & (res.frame.metric == "accuracy")]["value"].tolist()
    assert acc == [1.0, 1.0, 0.0]  # test a: train b,c -> tie x/y -> 'x' first; test b -> 'x'; test c -> 'x'


def test_summary_ci_bounds_the_pooled_score_not_the_fold_mean():
    # the same folds as above: fold accuracies [1, 1, 0] (mean 2/3), pooled over the 5 test trials 4/5
    data = _tiny(["x", "x", "x", "x", "y"], ["a", "a", "b", "b", "c"])
    task = Task("tiny", dataset="demo", target="t", data="simulated")
    res = Evaluation(task, protocol=LeaveOneObjectOut(), data=data).run({"spy": _Spy()})
    row = res.summary(n_boot=200).query("pipeline == 'majority' and metric == 'accuracy'").iloc[0]
    assert row["mean"] == pytest.approx(2 / 3) and row["pooled"] == pytest.approx(0.8)
    assert row.ci_low <= row.pooled <= row.ci_high


def test_groups_reach_requesting_steps_through_routing():
    _Spy.calls = []
    data = _tiny(["x", "x", "y", "y", "x", "y"], ["a", "a", "b", "b", "c", "c"])
    task = Task("tiny", dataset="demo", target="t", data="simulated")
    protocol = ObjectGroupKFold(3, random_state=0)
    evaluation = Evaluation(task, protocol=protocol, data=data, baselines=False)
    evaluation.run({"spy": make_pipeline(StandardScaler(), _Spy())})
    folds = list(protocol.split(data.X, None, data.groups))
    assert _Spy.calls == [data.groups[train].tolist() for train, _ in folds]


def test_chosen_hyperparameters_are_recorded():
    search = GridSearchCV(RandomForestClassifier(10, random_state=0), {"max_depth": [1, 3]}, cv=2)
    res = Evaluation("demo/material", baselines=False).run({"grid": make_pipeline(ChannelStatistics(), search)})
    chosen = [e["chosen"] for e in res.folds]
    assert all(c["gridsearchcv"]["best_params_"]["max_depth"] in (1, 3) for c in chosen)


def test_per_label_protocol_scores_every_label_on_its_own_split():
    groups = np.array(list("aabbccdd"))
    y = np.array([[1, 0], [1, 0], [0, 1], [0, 1], [1, 1], [1, 1], [1, 1], [1, 1]])
    data = TaskData(np.zeros((8, 1)), y, np.array(["soft", "hard"], dtype=object), groups, [f"t{i}" for i in range(8)])
    folds = np.full((8, 2), -1)
    folds[groups == "a", 0] = 0  # "soft" tested on a, "hard" tested on b
    folds[groups == "b", 1] = 0
    task = Task("tiny-ml", dataset="demo", target="adjectives", kind="multilabel", data="simulated")
    res = Evaluation(task, protocol=PredefinedObjectSplit(folds), data=data).run({"spy": _Spy()})
    f1 = res.frame[(res.frame.pipeline == "majority") & (res.frame.metric == "f1")]
    assert dict(zip(f1["label"], f1["value"])) == {"soft": 1.0, "hard": 1.0}  # both majorities are 1 in training
    assert {m["scope"]: m["test_objects"] for m in res.manifest} == {"soft": ["a"], "hard": ["b"]}
    summary = res.summary(n_boot=50)
    head = summary[(summary.pipeline == "majority") & (summary.metric == "f1") & (summary.label == "")]
    assert head["mean"].item() == 1.0


def test_multioutput_exact_match_golden():
    y = np.array([["red", "ball"], ["red", "cube"], ["blue", "ball"], ["blue", "ball"]])
    data = TaskData(np.zeros((4, 1)), y, np.array(["colour", "shape"], dtype=object), list("abcd"), list("1234"))
    task = Task("tiny-mo", dataset="demo", target=("colour", "shape"), kind="multioutput", data="simulated")
    res = Evaluation(task, protocol=ObjectGroupKFold(2, random_state=0), data=data).run({"spy": _Spy()})
    rows = res.frame[res.frame.pipeline == "majority"]
    assert set(rows["label"]) == {"", "colour", "shape"}
    for e in (e for e in res.folds if e["pipeline"] == "majority"):
        yt, yp = np.asarray(e["y_true"]), np.asarray(e["y_pred"])
        value = rows[(rows.fold == e["fold"]) & (rows.metric == "exact_match")]["value"].item()
        assert value == np.mean((yt == yp).all(axis=1))


def test_resume_reuses_finished_folds(tmp_path):
    _Spy.calls = []
    out = tmp_path / "run"
    first = Evaluation("demo/material", out=out, baselines=False).run({"spy": _Spy()})
    assert len(_Spy.calls) == 3
    (out / "results.json").unlink()  # as if interrupted before the end
    again = Evaluation("demo/material", out=out, baselines=False).run({"spy": _Spy()})
    assert len(_Spy.calls) == 3  # no fold fitted again
    pd.testing.assert_frame_equal(first.frame, again.frame)
    Evaluation("demo/material", out=out, baselines=False, random_state=1, overwrite=True).run({"spy": _Spy()})
    assert len(_Spy.calls) == 6  # another seed, other folds: fitted anew


def test_bad_requests_name_what_is_wrong():
    ev = Evaluation("demo/material")
    with pytest.raises(ValueError, match="reserved for the baselines"):
        ev.run({"chance": _rf()})
    with pytest.raises(ValueError, match="not given: \\['nope'\\]"):
        ev.run({"rf": _rf()}, leaky={"nope"})
    with pytest.raises(ValueError, match="choose from"):
        Evaluation("demo/material", scoring="auc").run({"rf": _rf()})
    with pytest.raises(KeyError, match="unknown task 'no/such'"):
        Evaluation("no/such")
    with pytest.raises(ValueError, match="already registered"):
        register_task(get_task("demo/material"))
    with pytest.raises(ValueError, match="trials \\(groups\\)"):
        TaskData(np.zeros((3, 1)), [0, 1], [0, 1], ["a", "b", "c"], ["1", "2", "3"])


def test_leaky_pipelines_are_labelled_beside_honest_ones():
    res = Evaluation("demo/material").run({"honest": _rf(), "peeked": _rf()}, leaky={"peeked"})
    flags = res.frame.groupby("pipeline")["leaky"].all().to_dict()
    assert flags == {"chance": False, "majority": False, "honest": False, "peeked": True}


def test_every_real_corpus_and_simulated_preset_has_a_task():
    tasks = {get_task(n).dataset for n in list_tasks()}
    from hapticlearn.datasets import list_datasets
    from hapticlearn.sim import PRESETS

    assert set(list_datasets()) <= tasks
    assert {f"sim:{p}" for p in PRESETS} <= tasks
    assert {get_task(n).data for n in list_tasks("simulated")} == {"simulated"}
    assert not get_task("slide20/material").objects_held_out


def test_chance_draws_afresh_in_every_fold():
    groups = np.repeat([f"o{i}" for i in range(20)], 5)
    data = _tiny(np.repeat(np.arange(20) % 4, 5), groups)
    task = Task("tiny-chance", dataset="demo", target="t", data="simulated")
    res = Evaluation(task, protocol=ObjectGroupKFold(5, random_state=0), data=data).run({"spy": _Spy()})
    preds = [tuple(e["y_pred"]) for e in res.folds if e["pipeline"] == "chance"]
    assert len(set(preds)) == 5  # equal-size test folds, yet five different guesses
    again = Evaluation(task, protocol=ObjectGroupKFold(5, random_state=0), data=data).run({"spy": _Spy()})
    assert preds == [tuple(e["y_pred"]) for e in again.folds if e["pipeline"] == "chance"]
