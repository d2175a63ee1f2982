"""``hapticlearn evaluate CONFIG.yaml``: --seed and -O change what they should; errors exit 1 naming the field."""

import json

import pandas as pd
import yaml
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import Results
from hapticlearn.sim import make_demo_trials

CONFIG = {
    "task": {"dataset": "mine.h5", "target": "material", "data": "simulated"},
    "protocol": {"name": "group_kfold", "n_splits": 4},
    "plots": False,
    "n_boot": 0,
    "pipelines": {
        "rf": [
            "hapticlearn.features.ChannelStatistics",
            {"step": "sklearn.ensemble.RandomForestClassifier", "params": {"n_estimators": 5}},
        ]
    },
}


def _evaluate(tmp_path, out, *args):
    return CliRunner().invoke(app, ["evaluate", str(tmp_path / "c.yaml"), "--out", str(tmp_path / out), *args])


def test_seed_and_overrides(tmp_path):
    make_demo_trials(n_objects=8, n_trials=2, random_state=0).save(tmp_path / "mine.h5")
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(CONFIG, sort_keys=False))
    for out in ("a", "b"):
        result = _evaluate(tmp_path, out, "--seed", "1")
        assert result.exit_code == 0, result.output
    assert "simulated data" in result.output and "majority" in result.output and "chance" in result.output
    assert "rf accuracy" in " ".join(result.output.split())  # the headline table, pipeline by metric
    a, b = Results.load(tmp_path / "a"), Results.load(tmp_path / "b")
    pd.testing.assert_frame_equal(a.frame, b.frame)  # same seed, same table

    result = _evaluate(tmp_path, "c", "--seed", "2", "-O", "pipelines.rf.1.params.n_estimators=7",
                       "-O", "protocol.n_splits=2")
    assert result.exit_code == 0, result.output
    c = Results.load(tmp_path / "c")
    ran = json.loads((tmp_path / "c" / "config.json").read_text())
    assert ran["seed"] == 2 and ran["pipelines"]["rf"][1]["params"] == {"n_estimators": 7}
    assert "n_estimators=7" in c.record["config"]["pipelines"]["rf"]
    assert "random_state=2" in c.record["config"]["pipelines"]["rf"]  # --seed reaches a step's unset random_state
    assert c.record["seed"] == 2 and c.record["protocol"]["n_folds"] == 2
    assert "random_state=1" in a.record["config"]["pipelines"]["rf"]
    # the seed also shuffles the object folds
    folds = _evaluate(tmp_path, "d", "--seed", "2")
    assert folds.exit_code == 0, folds.output
    d = Results.load(tmp_path / "d")
    assert [m["test_objects"] for m in d.manifest] != [m["test_objects"] for m in a.manifest]

    again = _evaluate(tmp_path, "a", "--seed", "1")
    assert again.exit_code == 1 and "exists" in again.output and "--overwrite" in again.output
    # --overwrite reruns (every fold reused), --json prints exactly what results.json holds, nothing else on stdout
    as_json = _evaluate(tmp_path, "a", "--seed", "1", "--overwrite", "--json")
    assert as_json.exit_code == 0, as_json.output
    assert json.loads(as_json.stdout) == json.loads((tmp_path / "a" / "results.json").read_text())
    pd.testing.assert_frame_equal(Results.load(tmp_path / "a").frame, b.frame)


def test_errors_exit_1_naming_the_field(tmp_path):
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(CONFIG))
    bad_step = _evaluate(tmp_path, "o", "-O", "pipelines.rf.1.step=sklearn.ensemble.RandomForst")
    assert bad_step.exit_code == 1 and "config.pipelines.rf.1.step" in bad_step.output
    bad_task = _evaluate(tmp_path, "o", "-O", "task=demo/colour")
    assert bad_task.exit_code == 1 and "config.task: unknown task" in bad_task.output
    bad_key = _evaluate(tmp_path, "o", "-O", "pipelines.rf.5.params.C=1")
    assert bad_key.exit_code == 1 and "config.pipelines.rf is a list of 2" in bad_key.output
    missing = CliRunner().invoke(app, ["evaluate", str(tmp_path / "none.yaml")])
    assert missing.exit_code == 1 and "not found" in missing.output
    assert not (tmp_path / "o").exists()
