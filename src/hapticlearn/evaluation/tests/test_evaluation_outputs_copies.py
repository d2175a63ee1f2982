"""Evaluation of pipelines that predict only some outputs of a multioutput task, or several copies per trial."""

import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin

from hapticlearn.evaluation import Evaluation, Results, Task, TaskData
from hapticlearn.model_selection import LeaveOneObjectOut

#: 4 objects x 2 trials; two outputs; the features are the labels themselves
Y = np.array([[0, 1], [0, 1], [1, 0], [1, 0], [0, 0], [0, 0], [1, 1], [1, 1]])
DATA = TaskData(Y.astype(float), Y, np.array(["a", "b"]), np.repeat(["o1", "o2", "o3", "o4"], 2), np.arange(8))
TASK = Task("test/two-outputs", dataset="demo", target=("a", "b"), kind="multioutput", data="simulated")


class Echo(ClassifierMixin, BaseEstimator):
    """Predicts the features of ``columns``; with ``copies=2`` a second, all-zero copy of every case."""

    def __init__(self, columns=(0, 1), copies=1):
        self.columns = columns
        self.copies = copies

    def fit(self, X, y):
        assert np.asarray(y).shape[1] == len(self.columns), "y must hold only this pipeline's outputs"
        self.n_copies_ = self.copies
        return self

    def predict(self, X):
        pred = np.asarray(X)[:, list(self.columns)].astype(int)
        return np.concatenate([pred] + [np.zeros_like(pred)] * (self.copies - 1))


def _run(tmp_path=None, **kwargs):
    return Evaluation(TASK, LeaveOneObjectOut(), scoring=("accuracy",), data=DATA, out=tmp_path).run(**kwargs)


def test_every_test_copy_is_scored_against_its_trial(tmp_path):
    res = _run(tmp_path, pipelines={"echo": Echo(), "twice": Echo(copies=2)})
    acc = res.frame.query("metric == 'accuracy'").groupby(["pipeline", "label"])["value"].mean()
    assert acc[("echo", "a")] == acc[("echo", "b")] == 1.0
    # copy 0 is right, copy 1 predicts 0: right on the half of the trials whose label is 0
    assert acc[("twice", "a")] == acc[("twice", "b")] == pytest.approx(0.75)
    entry = next(e for e in res.folds if e["pipeline"] == "twice")
    assert entry["n_copies"] == 2 and len(entry["y_true"]) == len(entry["object_ids"]) == 4
    assert entry["object_ids"] == ["o1", "o1", "o1", "o1"] and len(entry["test_trials"]) == 2
    assert set(res.frame.query("pipeline == 'twice'")["n_test_trials"]) == {2}
    assert Results.load(tmp_path).summary(n_boot=20).query("pipeline == 'twice'")["ci_low"].notna().all()


def test_a_pipeline_is_trained_and_scored_on_its_own_outputs():
    res = _run(pipelines={"both": Echo(), "b only": Echo(columns=(1,))}, outputs={"b only": ["b"]})
    labels = res.frame.groupby("pipeline")["label"].unique()
    assert set(labels["b only"]) == {"", "b"} and set(labels["both"]) == {"", "a", "b"}
    assert set(labels["majority"]) == {"", "a", "b"}  # the baselines keep every output
    summary = res.summary(n_boot=20).set_index(["pipeline", "label"])
    assert summary.at[("b only", ""), "mean"] == summary.at[("b only", "b"), "mean"] == 1.0
    assert np.isfinite(summary.at[("b only", "b"), "ci_low"])
    assert next(e for e in res.folds if e["pipeline"] == "b only")["outputs"] == ["b"]
    assert res.record["config"]["outputs"] == {"b only": ["b"]}


def test_bad_outputs_and_copies_are_refused_with_the_field_named():
    with pytest.raises(ValueError, match=r"outputs\['e'\]: \['c'\] are not outputs of the task"):
        _run(pipelines={"e": Echo()}, outputs={"e": ["c"]})
    with pytest.raises(ValueError, match="outputs name pipelines that are not given"):
        _run(pipelines={"e": Echo()}, outputs={"x": ["a"]})
    single = Task("test/single", dataset="demo", target="a", data="simulated")
    data = TaskData(Y.astype(float), Y[:, 0], np.array([0, 1]), DATA.groups, DATA.trial_ids)
    with pytest.raises(ValueError, match="outputs: task 'test/single' is single, not multioutput"):
        Evaluation(single, LeaveOneObjectOut(), data=data).run({"e": Echo()}, outputs={"e": ["a"]})

    class Liar(Echo):
        def fit(self, X, y):
            super().fit(X, y)
            self.n_copies_ = 3  # says three copies, predicts two
            return self

    with pytest.raises(ValueError, match=r"predicted shape \(4, 2\) .* \(3 copies of 2 trials\)"):
        _run(pipelines={"liar": Liar(copies=2)})
