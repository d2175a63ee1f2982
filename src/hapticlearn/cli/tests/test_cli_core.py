"""The core commands, run in-process with typer's CliRunner."""

from __future__ import annotations

import json

import pytest
from typer.testing import CliRunner

from hapticlearn import __version__, read_trialset
from hapticlearn.cli import app
from hapticlearn.sim import make_demo_trials

runner = CliRunner()


def test_version_and_help():
    result = runner.invoke(app, ["--version"])
    assert result.exit_code == 0 and result.output.strip() == f"hapticlearn {__version__}"
    result = runner.invoke(app, [])
    assert "demo" in result.output and "info" in result.output


def test_sys_info_json_lists_extras():
    result = runner.invoke(app, ["sys-info", "--json"])
    assert result.exit_code == 0
    info = json.loads(result.output)
    assert info["hapticlearn"] == __version__
    assert info["core"]["numpy"] is not None
    assert set(info["extras"]) >= {"torch", "ts", "hmm", "vision", "plot"}


def test_info_describes_a_file(tmp_path):
    path = make_demo_trials(n_objects=3, n_trials=2).save(tmp_path / "demo.h5")
    result = runner.invoke(app, ["info", str(path), "--json"])
    assert result.exit_code == 0, result.output
    info = json.loads(result.output)
    assert info["n_trials"] == 6 and info["n_objects"] == 3
    assert info["eps"] == ["squeeze", "slide"]
    assert info["modalities"]["biotac0_pac"] == {"sfreq": 2200.0, "n_channels": 1, "eps": ["slide"]}
    assert info["tasks"]["material"] == "single"
    table = runner.invoke(app, ["info", str(path)])
    text = " ".join(table.output.split())  # rich wraps lines to the terminal width
    assert table.exit_code == 0 and "biotac0_pac" in text and "6 trials of 3 objects" in text


def test_info_on_a_bad_file_fails_with_one_line(tmp_path):
    bad = tmp_path / "bad.h5"
    bad.write_text("nope")
    result = runner.invoke(app, ["info", str(bad)])
    assert result.exit_code == 1
    assert "not an HDF5 file" in result.output
    assert runner.invoke(app, ["info", str(tmp_path / "absent.h5")]).exit_code == 1


def test_demo_writes_report_and_figure(tmp_path):
    out = tmp_path / "demo"
    result = runner.invoke(app, ["demo", "--out", str(out), "--seed", "3"])
    assert result.exit_code == 0, result.output
    report = json.loads((out / "report.json").read_text())
    for key in ("task", "split", "n_train_objects", "n_test_objects", "accuracy", "chance", "majority", "per_class"):
        assert key in report
    assert report["leaky"] is False and report["config"]["seed"] == 3
    assert report["accuracy"] > report["majority"] + 0.2
    assert report["chance"] == pytest.approx(1 / len(report["classes"]))
    assert set(report["per_class"]) == set(report["classes"])
    assert not set(report["test_objects"]) & set(report.get("train_objects", []))
    assert (out / "confusion_matrix.png").stat().st_size > 1000
    text = " ".join(result.output.split())
    n_classes = len(report["classes"])
    # the headline row: accuracy, uniform chance, the majority class's share of the test trials
    assert f"accuracy {report['accuracy']:.3f} {1 / n_classes:.3f} {report['majority']:.3f}" in text, text
    assert f"tested on {report['n_test_objects']} unfelt objects" in text and "simulated data" in text
    refused = runner.invoke(app, ["demo", "--out", str(out)])  # the default never overwrites
    assert refused.exit_code == 1 and "exists; pass --overwrite" in refused.output


def test_demo_is_reproducible_by_seed(tmp_path):
    from hapticlearn.demo import run_demo

    a = run_demo(tmp_path / "a", seed=5)
    b = run_demo(tmp_path / "b", seed=5)
    for key in ("accuracy", "per_class", "confusion_matrix", "test_objects"):
        assert a[key] == b[key]


def test_saved_demo_corpus_reads_back(tmp_path):
    ts = make_demo_trials(n_objects=2, n_trials=1, random_state=9)
    assert read_trialset(ts.save(tmp_path / "x.h5")) == ts
