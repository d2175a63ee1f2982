"""``hapticlearn simulate`` through typer's CliRunner."""

from __future__ import annotations

from typer.testing import CliRunner

from hapticlearn import read_trialset
from hapticlearn.cli import app
from hapticlearn.sim import simulate

runner = CliRunner()


def test_simulate_writes_the_standard_file(tmp_path):
    out = tmp_path / "nico.h5"
    args = ["simulate", "--preset", "nico", "--objects", "4", "--trials", "3", "--seed", "5", "--out", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "12 trials of 4 objects" in result.output
    back = read_trialset(out)
    assert back == simulate("nico", n_objects=4, n_trials=3, random_state=5)
    again = runner.invoke(app, args)  # refuses to overwrite ...
    assert again.exit_code == 1 and "exists" in again.output
    assert runner.invoke(app, args + ["--overwrite"]).exit_code == 0  # ... unless told to


def test_simulate_n_shards_writes_a_corpus_folder(tmp_path):
    out = tmp_path / "corpus"
    args = ["simulate", "--preset", "nico", "--objects", "4", "--trials", "3", "--seed", "5", "--n-shards", "2"]
    result = runner.invoke(app, args + ["--out", str(out)])
    assert result.exit_code == 0, result.output
    assert "12 trials in 2 shards" in result.output
    back = read_trialset(out)
    assert back.n_shards == 2 and len(back) == 12
    whole = simulate("nico", n_objects=4, n_trials=3, random_state=5)
    assert sorted(t.trial_id for t in back) == sorted(t.trial_id for t in whole)
    again = runner.invoke(app, args + ["--out", str(out)])
    assert again.exit_code == 1 and "--overwrite" in again.output
    assert runner.invoke(app, args + ["--out", str(out), "--n-shards", "9"]).exit_code == 1  # 9 shards > 4 objects


def test_simulate_reports_bad_options(tmp_path):
    result = runner.invoke(app, ["simulate", "--preset", "bogus", "--out", str(tmp_path / "x.h5")])
    assert result.exit_code == 2 and "preset" in result.output  # a real choice: typer's usage error lists them
    result = runner.invoke(app, ["simulate", "--preset", "nico"])
    assert result.exit_code == 1 and "--out" in result.output
    result = runner.invoke(app, ["simulate", "--preset", "vt", "--size", "tiny", "--out", str(tmp_path / "x.txt")])
    assert result.exit_code == 1 and ".h5" in result.output
