"""The config runner: pipelines from import paths through Evaluation, a user's module, overrides, resume, errors."""

import json
import sys

import pandas as pd
import pytest
import yaml
from sklearn.ensemble import RandomForestClassifier

from hapticlearn.evaluation import Results, load_config, run_evaluation, validate_config
from hapticlearn.evaluation._runner import _apply_overrides
from hapticlearn.sim import make_demo_trials

STATS = "hapticlearn.features.ChannelStatistics"
TWO = {
    "task": "demo/material",
    "n_boot": 0,
    "pipelines": {
        "rf": [STATS, {"step": "sklearn.ensemble.RandomForestClassifier", "params": {"n_estimators": 10}}],
        "knn": [STATS, "sklearn.preprocessing.StandardScaler", "sklearn.neighbors.KNeighborsClassifier"],
    },
}


def _small_file(tmp_path, multilabel=False):
    """8 simulated objects x 2 trials saved as a user's own TrialSet file."""
    trials = make_demo_trials(n_objects=8, n_trials=2, random_state=0)
    if multilabel:
        hard, rough = [1, 0, 1, 0, 1, 0, 1, 1], [0, 0, 1, 1, 0, 1, 0, 1]
        trials.multilabels = {"adjectives": pd.DataFrame({"hard": hard, "rough": rough}, index=trials.objects.index)}
    return trials.save(tmp_path / "mine.h5")


def test_two_pipelines_from_yaml_on_demo_task_and_resume(tmp_path, monkeypatch):
    (tmp_path / "two.yaml").write_text(yaml.safe_dump(TWO, sort_keys=False))
    out = tmp_path / "run"
    res = run_evaluation(load_config(tmp_path / "two.yaml"), out)

    assert list(dict.fromkeys(res.frame["pipeline"])) == ["chance", "majority", "rf", "knn"]
    assert set(res.frame["metric"]) == {"accuracy", "f1_macro"}  # the default scoring of single-label tasks
    assert (res.frame["data"] == "simulated").all() and (res.frame["task"] == "demo/material").all()
    acc = res.frame[res.frame["metric"] == "accuracy"]
    # demo/material: 12 objects, 3 of foam and fabric, 2 of each other; stratified 3-fold by object
    assert (acc.groupby("pipeline")["n_test_objects"].sum() == 12).all()
    assert acc[acc["pipeline"] == "majority"]["value"].tolist() == [0.25, 0.25, 0.25]
    assert acc[acc["pipeline"] == "rf"]["value"].mean() > 0.5
    for name in ("results.csv", "results.json", "folds.json", "config.json", "summary.csv", "report.html",
                 "scores.png", "confusion.png"):
        assert (out / name).is_file(), name
    assert "simulated data" in (out / "report.html").read_text()
    pd.testing.assert_frame_equal(Results.load(out).frame, res.frame)
    ran = json.loads((out / "config.json").read_text())
    assert ran["seed"] == 0 and ran["python_path"] == [str(tmp_path.resolve())]

    # interrupted run: no results.json and one fold of rf missing; the rerun fits rf on that fold only
    (out / "results.json").unlink()
    (out / "folds" / "rf" / "_all" / "fold_1.json").unlink()
    fits = []
    real_fit = RandomForestClassifier.fit
    monkeypatch.setattr(RandomForestClassifier, "fit", lambda self, *a, **k: fits.append(1) or real_fit(self, *a, **k))
    again = run_evaluation(load_config(tmp_path / "two.yaml"), out)
    assert len(fits) == 1
    pd.testing.assert_frame_equal(again.frame, res.frame)
    with pytest.raises(FileExistsError, match="results.json"):
        run_evaluation(load_config(tmp_path / "two.yaml"), out)


def test_user_module_and_own_file_next_to_the_config(tmp_path):
    (tmp_path / "my_runner_steps.py").write_text(
        "from sklearn.base import BaseEstimator, TransformerMixin\n\n"
        "class SignalMeans(TransformerMixin, BaseEstimator):\n"
        "    def __init__(self, scale=1.0):\n"
        "        self.scale = scale\n\n"
        "    def fit(self, X, y=None):\n"
        "        return self\n\n"
        "    def transform(self, X):\n"
        "        return self.scale * X.to_array(n_timepoints=10).mean(axis=2)\n"
    )
    _small_file(tmp_path)
    config = {
        "task": {"dataset": "mine.h5", "target": "material", "data": "simulated"},
        "protocol": {"name": "group_kfold", "n_splits": 4},
        "plots": False,
        "n_boot": 0,
        "pipelines": {"means": [{"step": "my_runner_steps.SignalMeans", "params": {"scale": 2.0}},
                                {"step": "sklearn.neighbors.KNeighborsClassifier", "params": {"n_neighbors": 1}}]},
    }
    (tmp_path / "own.yaml").write_text(yaml.safe_dump(config))
    res = run_evaluation(load_config(tmp_path / "own.yaml"), tmp_path / "out")
    assert res.record["task"]["name"] == "mine/material"
    assert res.record["task"]["dataset"] == str((tmp_path / "mine.h5").resolve())
    assert "SignalMeans(scale=2.0)" in res.record["config"]["pipelines"]["means"]
    assert res.record["protocol"]["n_folds"] == 4 and res.record["n_objects"] == 8
    assert str(tmp_path.resolve()) not in sys.path  # the config's folder is searched only while it runs
    assert not (tmp_path / "out" / "scores.png").exists()


def test_multilabel_own_file_plots_per_label_f1(tmp_path):
    path = _small_file(tmp_path, multilabel=True)
    config = {
        "task": {"dataset": str(path), "target": "adjectives", "kind": "multilabel", "data": "simulated"},
        "protocol": "leave_one_object_out",
        "scoring": ["f1", "hamming"],
        "n_boot": 0,
        "pipelines": {"knn": [STATS, {"step": "sklearn.neighbors.KNeighborsClassifier", "params": {"n_neighbors": 3}}]},
    }
    res = run_evaluation(validate_config(config), tmp_path / "ml")
    f1 = res.frame[(res.frame["metric"] == "f1") & (res.frame["pipeline"] == "knn")]
    assert set(f1["label"]) == {"", "hard", "rough"} and f1["fold"].nunique() == 8
    assert (tmp_path / "ml" / "per_label_f1.png").is_file() and not (tmp_path / "ml" / "confusion.png").exists()


def test_overrides_set_dotted_keys_with_yaml_values():
    config = {"seed": 0, "protocol": "group_kfold", "pipelines": {"rf": [STATS, {"step": "x.Y"}]}}
    got = _apply_overrides(config, ["pipelines.rf.1.params.n_estimators=50", "seed=3", "scoring=[accuracy]",
                                    "pipelines.rf.0=sklearn.preprocessing.StandardScaler", "plots=false"])
    assert got == {
        "seed": 3,
        "protocol": "group_kfold",
        "plots": False,
        "scoring": ["accuracy"],
        "pipelines": {"rf": ["sklearn.preprocessing.StandardScaler", {"step": "x.Y", "params": {"n_estimators": 50}}]},
    }
    assert config["seed"] == 0 and "params" not in config["pipelines"]["rf"][1]  # the input is left alone
    with pytest.raises(ValueError, match=r"config.pipelines.rf is a list of 2; '2' is not an index"):
        _apply_overrides(config, ["pipelines.rf.2.params.C=1"])
    with pytest.raises(ValueError, match=r"config.protocol is 'group_kfold', not a mapping"):
        _apply_overrides(config, ["protocol.n_splits=3"])
    with pytest.raises(ValueError, match="KEY=VALUE"):
        _apply_overrides(config, ["seed"])


RF = "sklearn.ensemble.RandomForestClassifier"


@pytest.mark.parametrize(
    ("change", "field"),
    [
        ({"pipelines": {"rf": [STATS, "sklearn.ensemble.RandomForst"]}}, r"config.pipelines.rf.1.step: module "
                                                                          r"'sklearn.ensemble' has no 'RandomForst'"),
        ({"pipelines": {"rf": [STATS, "no_such_module_x.Model"]}}, r"config.pipelines.rf.1.step: cannot import"),
        ({"pipelines": {"rf": [STATS, {"step": RF, "params": {"n_trees": 5}}]}}, r"config.pipelines.rf.1.params: .*"
                                                                                  r"n_trees"),
        ({"pipelines": {"rf": [STATS, {"step": RF, "params": {"n_estimators": -1}}]}}, r"config.pipelines.rf.1.params:"
                                                                                        r" The 'n_estimators'"),
        ({"pipelines": {"rf": [RF, STATS]}}, r"config.pipelines.rf.0: RandomForestClassifier has no transform"),
        ({"pipelines": {"rf": [STATS]}}, r"config.pipelines.rf.0: the last step, ChannelStatistics, has no predict"),
        ({"pipelines": {"rf": []}}, r"config.pipelines.rf must be a non-empty list"),
        ({"pipelines": {"chance": [RF]}}, r"config.pipelines.chance: .* baselines"),
        ({"pipelines": {"rf": [STATS, {"step": RF, "param": {}}]}}, r"config.pipelines.rf.1 must be an import path"),
        ({"task": "demo/colour"}, r"config.task: unknown task 'demo/colour'"),
        ({"task": {"dataset": "mine.h5"}}, r"config.task.target"),
        ({"task": {"dataset": "mine.h5", "target": "material", "kind": "ordinal"}}, r"config.task.kind"),
        ({"protocol": {"name": "random_trials"}}, r"config.protocol.name must be one of"),
        ({"protocol": {"name": "group_kfold", "folds": 3}}, r"config.protocol: bad parameters for 'group_kfold'"),
        ({"scoring": ["auc"]}, r"config.scoring: \['auc'\] not defined for single targets"),
        ({"seed": "zero"}, r"config.seed must be an integer"),
        ({"colour": 1}, r"config: unknown field\(s\) \['colour'\]"),
    ],
)
def test_config_errors_name_the_field(change, field):
    with pytest.raises(ValueError, match=field):
        validate_config({**TWO, **change})


def test_load_config_refuses_missing_or_broken_files(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "none.yaml")
    (tmp_path / "bad.yaml").write_text("task: [unclosed\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        load_config(tmp_path / "bad.yaml")


def test_own_task_defaults(tmp_path):
    sim = validate_config({**TWO, "task": {"dataset": "demo", "target": ["material", "roughness"]}})["task"]
    assert (sim["kind"], sim["data"], sim["name"]) == ("multioutput", "simulated", "demo/material+roughness")
    own = validate_config({**TWO, "task": {"dataset": "data/mine.h5", "target": "material"}}, base=tmp_path)["task"]
    assert (own["kind"], own["data"], own["name"]) == ("single", "real", "mine/material")
    assert own["dataset"] == str((tmp_path / "data" / "mine.h5").resolve())
