"""Evaluation across folds and pipelines on several workers: the same Results, folds and resume as the serial run.

Workers are threads here (``joblib.parallel_config(backend="threading")``: real concurrency without starting
processes); the Dask cluster is in ``test_dask.py``.
"""

from __future__ import annotations

import json

import joblib
import pandas as pd
import pytest
from sklearn.ensemble import RandomForestClassifier
from sklearn.pipeline import make_pipeline

from hapticlearn.evaluation import Evaluation
from hapticlearn.features import ChannelStatistics


def _pipelines():
    return {
        "rf": make_pipeline(ChannelStatistics(), RandomForestClassifier(10, random_state=0)),
        "rf_deep": make_pipeline(ChannelStatistics(), RandomForestClassifier(5, max_depth=3, random_state=1)),
    }


def _folds(out) -> dict[str, str]:
    return {str(p.relative_to(out)): p.read_text() for p in sorted((out / "folds").rglob("*.json"))}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    out = tmp_path_factory.mktemp("serial")
    return Evaluation("demo/material", out=out).run(_pipelines()), out


def test_results_and_saved_folds_are_the_same_on_two_workers(serial, tmp_path):
    res_1, out_1 = serial
    with joblib.parallel_config(backend="threading"):
        res_2 = Evaluation("demo/material", out=tmp_path).run(_pipelines(), n_jobs=2)
    pd.testing.assert_frame_equal(res_2.frame, res_1.frame)  # row order included
    assert res_2.folds == res_1.folds and res_2.manifest == res_1.manifest
    assert list(res_1.frame["pipeline"].drop_duplicates()) == ["chance", "majority", "rf", "rf_deep"]
    assert _folds(tmp_path) == _folds(out_1) and len(_folds(tmp_path)) == 4 * 3  # 4 pipelines x 3 folds


def test_parallel_rerun_resumes_the_finished_folds(serial, tmp_path):
    res_1, _ = serial
    with joblib.parallel_config(backend="threading"):
        Evaluation("demo/material", out=tmp_path).run(_pipelines(), n_jobs=2)
        (tmp_path / "results.json").unlink()
        (tmp_path / "folds" / "rf" / "_all" / "fold_1.json").unlink()
        kept = tmp_path / "folds" / "rf" / "_all" / "fold_0.json"
        entry = json.loads(kept.read_text())
        entry["y_pred"] = ["reused"] * len(entry["y_pred"])  # marks a fold that must not be refitted
        kept.write_text(json.dumps(entry))
        res = Evaluation("demo/material", out=tmp_path).run(_pipelines(), n_jobs=2)
    rf = [f for f in res.folds if f["pipeline"] == "rf"]
    assert rf[0]["y_pred"] == ["reused"] * len(rf[0]["y_pred"])  # reused, not refitted
    assert rf[1] == next(f for f in res_1.folds if f["pipeline"] == "rf" and f["fold"] == 1)  # refitted the same
    assert (tmp_path / "folds" / "rf" / "_all" / "fold_1.json").exists()


def test_evaluate_command_passes_n_jobs(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli import app

    config = tmp_path / "eval.yaml"
    config.write_text(
        "task: demo/material\nplots: false\nn_boot: 0\npipelines:\n  rf:\n"
        "    - step: hapticlearn.features.ChannelStatistics\n"
        "    - {step: sklearn.ensemble.RandomForestClassifier, params: {n_estimators: 5}}\n"
    )
    runner = CliRunner()
    one = runner.invoke(app, ["evaluate", str(config), "--out", str(tmp_path / "one")])
    with joblib.parallel_config(backend="threading"):
        two = runner.invoke(app, ["evaluate", str(config), "--out", str(tmp_path / "two"), "--n-jobs", "2"])
    assert one.exit_code == 0 and two.exit_code == 0, two.output
    for name in ("results.csv", "summary.csv", "folds.json"):
        assert (tmp_path / "two" / name).read_text() == (tmp_path / "one" / name).read_text()
    bad = runner.invoke(app, ["evaluate", str(config), "--out", str(tmp_path / "bad"), "--n-jobs", "two"])
    assert bad.exit_code != 0 and "--n-jobs" in bad.output
