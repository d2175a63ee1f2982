"""``hapticlearn datasets list | info | verify | convert``."""

from __future__ import annotations

import json

from typer.testing import CliRunner

from hapticlearn import read_trialset
from hapticlearn.cli import _app
from hapticlearn.datasets import load_pr2_biotac_hold

runner = CliRunner()
PR2 = "pr2-biotac-hold-6obj"


def _run(*args):
    return runner.invoke(_app.app, ["datasets", *args])


def test_list_json(shared_datasets):
    result = _run("list", "--json", "--data-home", str(shared_datasets))
    assert result.exit_code == 0, result.output
    rows = json.loads(result.output)
    assert [r["name"] for r in rows] == [
        "biotac-slide-20mat",
        "phac2-penn-bolt-features",
        "pr2-biotac-hold-6obj",
        "vt60-visuotactile",
    ]
    assert all(r["n_files_present"] == r["n_files"] for r in rows)
    assert all(r["citation"] and r["licence"] and r["source"] for r in rows)


def test_list_table_on_an_empty_home(tmp_path):
    result = _run("list", "--data-home", str(tmp_path))
    assert result.exit_code == 0 and "0/62" in result.output


def test_info(tmp_path):
    result = _run("info", PR2, "--json", "--files", "--data-home", str(tmp_path))
    assert result.exit_code == 0, result.output
    info = json.loads(result.output)
    assert info["folder"] == str(tmp_path.resolve() / PR2)
    assert info["files"]["mat/acrylic_211_01_HOLD.mat"].startswith("3704de00")
    assert info["loader"] == "hapticlearn.datasets.load_pr2_biotac_hold"
    text = _run("info", PR2, "--files")
    assert text.exit_code == 0 and "arahosu/cvpr_imperial2" in text.output
    assert (
        "3704de008089a4d68680f554e0301ac54320e7bad61fa137a3c696591e489a36  mat/acrylic_211_01_HOLD.mat" in text.output
    )


def test_unknown_name_fails_cleanly():
    for command in ("info", "verify"):
        result = _run(command, "phac3")
        assert result.exit_code == 1 and "unknown dataset 'phac3'" in result.output


def test_verify(shared_datasets, tmp_path):
    ok = _run("verify", PR2, "--data-home", str(shared_datasets))
    assert ok.exit_code == 0 and "all 62 files" in ok.output
    missing = _run("verify", PR2, "--data-home", str(tmp_path))
    assert missing.exit_code == 1 and "0 of 62 files" in missing.output and "missing: manifest.csv" in missing.output


def test_convert(shared_datasets, tmp_path):
    out = tmp_path / "pr2.h5"
    args = ("convert", PR2, "--out", str(out), "--data-home", str(shared_datasets))
    first = _run(*args)
    assert first.exit_code == 0, first.output
    assert read_trialset(out) == load_pr2_biotac_hold(shared_datasets)
    again = _run(*args)
    assert again.exit_code == 1 and "overwrite" in again.output
    assert _run(*args, "--overwrite").exit_code == 0
    features = _run("convert", "phac2-penn-bolt-features", "--out", str(tmp_path / "f.h5"))
    assert features.exit_code == 1 and "not recorded signals" in features.output
    absent = _run("convert", PR2, "--out", str(tmp_path / "x.h5"), "--data-home", str(tmp_path / "empty"))
    assert absent.exit_code == 1 and "not found" in absent.output
