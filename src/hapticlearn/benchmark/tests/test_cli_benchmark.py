"""``hapticlearn benchmark``, run in-process with typer's CliRunner."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from hapticlearn.cli._app import app

runner = CliRunner()


def test_list_names_tasks_and_pipelines():
    result = runner.invoke(app, ["benchmark", "--out", "unused", "--list", "--json"])
    assert result.exit_code == 0, result.output
    listing = json.loads(result.output)
    assert "tactile_cnn" in listing["slide20/roughness"]
    assert "touch_pixel_pca_svm/1" in listing["vt60/category"]


def test_unknown_task_is_one_line_error(tmp_path):
    result = runner.invoke(app, ["benchmark", "--out", str(tmp_path), "--tasks", "nope"])
    assert result.exit_code == 1
    assert "unknown benchmark task 'nope'" in result.output


def test_demo_run_prints_table_and_only_finished_gathers(tmp_path):
    args = ["benchmark", "--out", str(tmp_path), "-t", "demo/material", "-p", "stats_logreg", "--fast",
            "--threads", "1"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "demo/material (simulated data)" in result.output
    assert (tmp_path / "leaderboard.md").is_file()
    again = runner.invoke(app, ["benchmark", "--out", str(tmp_path), "-t", "demo/material", "--fast",
                                "--only-finished", "--json"])
    assert again.exit_code == 0, again.output
    rows = json.loads(again.output)
    assert [r["pipeline"] for r in rows] == ["stats_logreg"]  # nothing else was computed
