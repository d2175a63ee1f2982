"""Evaluation across folds and pipelines on several workers: the same Results, folds and resume as the serial run.

Workers are threads here (``joblib.parallel_config(backend="threading")``: real concurrency without starting
processes); the Dask cluster is in ``test_dask.py``.
"""

from __future__ import annotations

import json
import shutil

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


@pytest.fixture(scope="module")
def on_two_workers(tmp_path_factory):
    out = tmp_path_factory.mktemp("two_workers")
    with joblib.parallel_config(backend="threading"):
        return Evaluation("demo/material", out=out).run(_pipelines(), n_jobs=2), out


def test_results_and_saved_folds_are_the_same_on_two_workers(serial, on_two_workers):
    (res_1, out_1), (res_2, out_2) = serial, on_two_workers
    pd.testing.assert_frame_equal(res_2.frame, res_1.frame)  # row order included
    assert res_2.folds == res_1.folds and res_2.manifest == res_1.manifest
    assert list(res_1.frame["pipeline"].drop_duplicates()) == ["chance", "majority", "rf", "rf_deep"]
    assert _folds(out_2) == _folds(out_1) and len(_folds(out_2)) == 4 * 3  # 4 pipelines x 3 folds


def test_parallel_rerun_resumes_the_finished_folds(serial, on_two_workers, tmp_path):
    res_1, _ = serial
    out = shutil.copytree(on_two_workers[1], tmp_path / "run")
    (out / "results.json").unlink()
    (out / "folds" / "rf" / "_all" / "fold_1.json").unlink()
    kept = out / "folds" / "rf" / "_all" / "fold_0.json"
    entry = json.loads(kept.read_text())
    entry["y_pred"] = ["reused"] * len(entry["y_pred"])  # marks a fold that must not be refitted
    kept.write_text(json.dumps(entry))
    with joblib.parallel_config(backend="threading"):
        res = Evaluation("demo/material", out=out).run(_pipelines(), n_jobs=2)
    rf = [f for f in res.folds if f["pipeline"] == "rf"]
    assert rf[0]["y_pred"] == ["reused"] * len(rf[0]["y_pred"])  # reused, not refitted
    assert rf[1] == next(f for f in res_1.folds if f["pipeline"] == "rf" and f["fold"] == 1)  # refitted the same
    assert (out / "folds" / "rf" / "_all" / "fold_1.json").exists()


def test_evaluate_command_passes_n_jobs(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from hapticlearn.cli import app

    seen = []
    real = Evaluation.run

    def spy(self, pipelines, **kwargs):
        seen.append(kwargs.get("n_jobs"))
        return real(self, pipelines, **kwargs)

    monkeypatch.setattr(Evaluation, "run", spy)
    config = tmp_path / "eval.yaml"
    config.write_text(
        "task: demo/material\nplots: false\nn_boot: 0\npipelines:\n  rf:\n"
        "    - step: hapticlearn.features.ChannelStatistics\n"
        "    - {step: sklearn.ensemble.RandomForestClassifier, params: {n_estimators: 5}}\n"
    )
    runner = CliRunner()
    with joblib.parallel_config(backend="threading"):
        done = runner.invoke(app, ["evaluate", str(config), "--out", str(tmp_path / "two"), "--n-jobs", "2"])
    assert done.exit_code == 0, done.output
    assert seen == [2] and (tmp_path / "two" / "results.csv").exists()
    bad = runner.invoke(app, ["evaluate", str(config), "--out", str(tmp_path / "bad"), "--n-jobs", "two"])
    assert bad.exit_code != 0 and "--n-jobs" in bad.output and seen == [2]
