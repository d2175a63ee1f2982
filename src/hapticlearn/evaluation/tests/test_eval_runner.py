"""The runner end to end on a tiny config, incl. resume from finished folds, and the CLI."""

import json

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import load_config, run_evaluation, validate_config

TINY = {
    "name": "tiny",
    "dataset": "demo",
    "dataset_options": {"n_objects": 8, "n_trials": 3},
    "task": "material",
    "n_timepoints": 40,
    "pipeline": {"features": "statistics", "classifier": "random_forest", "params": {"n_estimators": 20}},
    "split": {"protocol": "group_kfold", "n_splits": 4},
    "metrics": ["accuracy", "f1", "per_label", "confusion", "bootstrap_ci"],
    "seed": 0,
    "plots": False,
}


def test_run_writes_everything_and_resumes(tmp_path, monkeypatch):
    out = tmp_path / "run"
    res = run_evaluation({**TINY, "plots": True}, out)
    for name in ("results.json", "report.html", "per_label_f1.png", "confusion.png", "feature_pca.png"):
        assert (out / name).is_file(), name
    assert sorted(p.name for p in (out / "folds").iterdir()) == sorted(
        [f"fold_{k}.{ext}" for k in range(4) for ext in ("csv", "json")]
    )
    saved = json.loads((out / "results.json").read_text())
    assert saved["seed"] == 0 and "versions" in saved and saved["config"]["task"] == "material"
    assert saved["protocol"]["object_overlap"] is False
    tested = [o for f in saved["split_manifest"] for o in f["test_objects"]]
    assert sorted(tested) == sorted(set(tested)) and len(tested) == 8  # every object tested exactly once
    assert 0 <= res["metrics"]["accuracy"] <= 1
    pooled = sum(np.array(saved["metrics"]["confusion"]["matrix"]).ravel())
    assert pooled == 24
    ci = saved["metrics"]["bootstrap_ci"]
    assert ci["low"] <= ci["estimate"] <= ci["high"] and ci["n_objects"] == 8

    # interrupted run: drop the final results and one fold; the rerun must refit only that fold
    (out / "results.json").unlink()
    (out / "folds" / "fold_2.json").unlink()
    fits = []
    from sklearn.ensemble import RandomForestClassifier

    real_fit = RandomForestClassifier.fit
    monkeypatch.setattr(RandomForestClassifier, "fit", lambda self, *a, **k: fits.append(1) or real_fit(self, *a, **k))
    again = run_evaluation({**TINY, "plots": True}, out)
    assert len(fits) == 1
    assert again["metrics"]["accuracy"] == pytest.approx(res["metrics"]["accuracy"])
    with pytest.raises(FileExistsError):
        run_evaluation({**TINY, "plots": True}, out)
    with pytest.raises(ValueError, match="different config"):
        (out / "results.json").unlink()
        run_evaluation({**TINY, "seed": 1}, out)


def test_within_object_protocol_is_flagged(tmp_path):
    cfg = {**TINY, "split": {"protocol": "within_object", "ratio": [1, 2], "n_repeats": 2}, "metrics": ["accuracy"]}
    res = run_evaluation(cfg, tmp_path / "w")
    assert res["protocol"]["object_overlap"] is True and "straddle" in res["protocol"]["warning"]
    assert all(f["straddling_objects"] for f in res["split_manifest"])


def test_multilabel_task(tmp_path):
    from hapticlearn.sim import make_demo_trials

    ts = make_demo_trials(n_objects=6, n_trials=3, random_state=0)
    objs = ts.objects.index
    table = __import__("pandas").DataFrame({"hard": [1, 0, 1, 0, 1, 0], "rough": [0, 0, 1, 1, 0, 1]}, index=objs)
    ts.multilabels = {"adjectives": table}
    path = ts.save(tmp_path / "ml.h5")
    cfg = {
        **TINY,
        "dataset": str(path),
        "dataset_options": {},
        "task": "adjectives",
        "pipeline": {"features": "statistics", "classifier": "logistic_regression", "multilabel": "chain"},
        "split": {"protocol": "group_kfold", "n_splits": 3},
        "metrics": ["accuracy", "f1", "per_label", "hamming", "auc"],
    }
    res = run_evaluation(cfg, tmp_path / "ml")
    assert set(res["metrics"]["per_label"]) == {"hard", "rough"}
    assert res["protocol"]["n_folds"] == 3 and 0 <= res["metrics"]["hamming_loss"] <= 1


def test_config_validation_names_the_field(tmp_path):
    with pytest.raises(ValueError, match="config.split.protocol"):
        validate_config({**TINY, "split": {"protocol": "random_trials"}})
    with pytest.raises(ValueError, match="unknown field"):
        validate_config({**TINY, "colour": 1})
    with pytest.raises(ValueError, match="features: raw"):
        validate_config({**TINY, "pipeline": {"classifier": "minirocket"}})
    with pytest.raises(ValueError, match="config.task"):
        validate_config({k: v for k, v in TINY.items() if k != "task"})
    with pytest.raises(FileNotFoundError):
        load_config(tmp_path / "none.yaml")


def test_cli_evaluate(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text(yaml.safe_dump({**TINY, "split": {"protocol": "group_kfold", "n_splits": 2}}))
    result = CliRunner().invoke(app, ["evaluate", str(cfg), "--out", str(tmp_path / "o")])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "o" / "results.json").is_file()
    again = CliRunner().invoke(app, ["evaluate", str(cfg), "--out", str(tmp_path / "o")])
    assert again.exit_code != 0 and "exists" in again.output
