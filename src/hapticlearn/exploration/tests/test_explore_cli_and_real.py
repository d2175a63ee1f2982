"""``hapticlearn explore`` and the replays of the real corpora (counts checked on the shared datasets)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.exploration import phac2_recordings, pr2_hold_recordings, vt60_recordings


def test_explore_lists_its_tasks_and_refuses_unknown_ones(tmp_path):
    listed = CliRunner().invoke(app, ["explore", "--list"])
    assert listed.exit_code == 0
    assert all(t in listed.output for t in ("phac2/adjectives", "vt60/category", "sim-phac/adjectives"))
    bad = CliRunner().invoke(app, ["explore", "slide20/material", "--out", str(tmp_path / "x")])
    assert bad.exit_code == 1 and "exploration is set up for tasks" in bad.output
    bad = CliRunner().invoke(app, ["explore", "vt60/category", "--policy", "bandit", "--out", str(tmp_path / "y")])
    assert bad.exit_code == 1 and "unknown policy 'bandit'" in bad.output
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.slow
def test_explore_runs_end_to_end_on_simulated_data(tmp_path):
    out = tmp_path / "sim"
    result = CliRunner().invoke(app, ["explore", "sim-phac/adjectives", "--fast", "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    record = json.loads((out / "results.json").read_text())
    assert record["data"] == "simulated" and record["n_objects"] == 12 and record["n_cases"] == 24
    assert {r["policy"] for r in record["final"]} == {"fixed", "fixed_stop", "random", "greedy", "greedy_stop"}
    assert {"met", "budget_1", "all_eps"} <= set(record["goal"])
    assert (out / "report.html").exists() and (out / "curve.png").exists() and (out / "episodes.csv").exists()
    again = CliRunner().invoke(app, ["explore", "sim-phac/adjectives", "--fast", "--out", str(out)])
    assert again.exit_code == 1 and "--overwrite" in again.output


@pytest.mark.realdata
def test_phac2_replay_has_600_trials_of_4_eps(shared_datasets):
    data = phac2_recordings(shared_datasets)
    assert data.X.modalities == ["squeeze", "hold", "slow_slide", "fast_slide"]  # no tap in Penn's files
    assert all(data.X[ep].shape == (600, 1, 47) for ep in data.X)
    assert not any(np.isnan(data.X[ep]).any() for ep in data.X)
    assert data.y.shape == (600, 24) and len(np.unique(data.groups)) == 60
    feats = data.source
    np.testing.assert_array_equal(data.X["hold"][:, 0], feats.static_features("hold").to_numpy(dtype=float))


@pytest.mark.realdata
def test_pr2_hold_replay_has_10_holds_of_6_objects(shared_datasets):
    data = pr2_hold_recordings(shared_datasets)
    assert data.X.modalities == ["hold"] and data.X["hold"].shape == (6, 10, 46)  # 47 columns less the travel
    assert not np.isnan(data.X["hold"]).any()
    assert data.y.shape == (6, 24) and list(data.groups) == list(data.trial_ids) and len(set(data.groups)) == 6
    table = data.source.multilabels["adjectives"]
    np.testing.assert_array_equal(data.y, table.loc[list(data.groups)].to_numpy(dtype=int))


@pytest.mark.realdata
@pytest.mark.slow
def test_vt60_replay_has_11_touches_and_10_photos_per_object(shared_datasets):
    data = vt60_recordings(shared_datasets)
    assert data.X["touch"].shape == (60, 11, 72) and data.X["look"].shape == (60, 10, 24)
    assert not np.isnan(data.X["touch"]).any() and not np.isnan(data.X["look"]).any()
    assert len(np.unique(data.y)) == 10 and (np.unique(data.y, return_counts=True)[1] == 6).all()
    np.testing.assert_allclose(data.X["look"].sum(axis=2), 3.0)  # three HSV histograms, each sums to 1
