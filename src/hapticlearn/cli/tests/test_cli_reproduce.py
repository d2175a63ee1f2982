"""``hapticlearn reproduce``: a table per Results folder, --json, --overwrite and --data-home reach the run."""

from __future__ import annotations

import json

import numpy as np
import pytest
from sklearn.dummy import DummyClassifier
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import Evaluation, Task, TaskData
from hapticlearn.model_selection import LeaveOneObjectOut
from hapticlearn.reproductions import REPRODUCTIONS, Reproduction
from hapticlearn.utils import write_json

runner = CliRunner()
CALLS: list[dict] = []


def _evaluate(out, name: str, overwrite: bool) -> dict:
    y = np.array(["a", "b"] * 4)
    groups = np.repeat(["o1", "o2", "o3", "o4"], 2)
    data = TaskData(np.arange(8.0)[:, None], y, np.array(["a", "b"]), groups, [f"t{i}" for i in range(8)])
    task = Task(f"toy/{name}", dataset="demo", target="t", data="simulated")
    results = Evaluation(task, LeaveOneObjectOut(), scoring="accuracy", out=out / name, data=data,
                         overwrite=overwrite).run({"prior": DummyClassifier(strategy="prior")})
    return {"mean": float(results.summary(ci=False)["mean"].iloc[-1])}


def _run_with_overwrite(out_dir, *, data=None, fast=False, seed=0, overwrite=False, budget=3):
    CALLS.append({"data": data, "fast": fast, "seed": seed, "overwrite": overwrite, "budget": budget})
    record = {"tasks": {t: _evaluate(out_dir, t, overwrite) for t in ("colour", "shape")}, "budget": budget}
    write_json(out_dir / "results.json", record, overwrite=overwrite)
    return record


def _run_without_overwrite(out_dir, *, data=None, fast=False, seed=0):
    if (out_dir / "results.json").exists():
        raise FileExistsError(f"{out_dir / 'results.json'} exists; choose another --out or remove it")
    record = {"tasks": {"colour": _evaluate(out_dir, "colour", False)}}
    write_json(out_dir / "results.json", record)
    return record


@pytest.fixture
def toys(monkeypatch):
    CALLS.clear()
    monkeypatch.setitem(REPRODUCTIONS, "toy", Reproduction("toy", "a toy paper", "two toy tasks", _run_with_overwrite))
    monkeypatch.setitem(REPRODUCTIONS, "toy-fixed", Reproduction("toy-fixed", "p", "d", _run_without_overwrite))


def test_a_table_per_results_folder_and_json_for_machines(tmp_path, toys):
    out = tmp_path / "out"
    shown = runner.invoke(app, ["reproduce", "toy", "-o", str(out), "--data-home", str(tmp_path), "-O", "budget=5"])
    assert shown.exit_code == 0, shown.output
    assert CALLS == [{"data": tmp_path, "fast": False, "seed": 0, "overwrite": False, "budget": 5}]
    text = " ".join(shown.output.split())
    for task in ("colour", "shape"):  # one table per Results folder, titled by task and folder
        assert f"toy/{task} (simulated data) — {task}" in text
    assert text.count("prior accuracy 0.500 ± 0.000") == 2 and "majority" in text and "chance" in text
    assert "every number above is on simulated data" in text
    assert "{" not in shown.output  # no raw JSON for people

    refused = runner.invoke(app, ["reproduce", "toy", "-o", str(out)])
    assert refused.exit_code == 1 and "exists" in refused.output
    again = runner.invoke(app, ["reproduce", "toy", "-o", str(out), "--overwrite", "--json"])
    assert again.exit_code == 0, again.output
    assert CALLS[-1]["overwrite"] is True
    assert json.loads(again.output) == json.loads((out / "results.json").read_text())  # exactly what was written

    via_option = runner.invoke(app, ["reproduce", "toy", "-o", str(out), "-O", "overwrite=true"])
    assert via_option.exit_code == 1 and "no such option" in via_option.output  # it is the --overwrite flag


def test_overwrite_is_refused_where_a_reproduction_cannot_replace_a_run(tmp_path, toys):
    out = tmp_path / "fixed"
    assert runner.invoke(app, ["reproduce", "toy-fixed", "-o", str(out)]).exit_code == 0
    again = runner.invoke(app, ["reproduce", "toy-fixed", "-o", str(out), "--overwrite"])
    assert again.exit_code == 1 and "cannot replace an earlier run" in again.output
    listed = runner.invoke(app, ["reproduce", "--list", "--json"])
    toy = next(r for r in json.loads(listed.output) if r["name"] == "toy")
    assert toy["options"] == {"overwrite": False, "budget": 3}
