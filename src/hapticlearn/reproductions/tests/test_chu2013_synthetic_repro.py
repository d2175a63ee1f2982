"""chu2013_synthetic fast mode end to end on ``sim.simulate("phac", size="tiny")``: learners, flags, F1, splits."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import AdjectiveStratifiedObjectSplit
from hapticlearn.reproductions import get_reproduction
from hapticlearn.reproductions.chu2013 import PUBLISHED, run_synthetic
from hapticlearn.sim import simulate

pytest.importorskip("hmmlearn")

PHAC_EPS = ["squeeze", "hold", "slow_slide", "fast_slide"]


@pytest.fixture(scope="module")
def fast_results(tmp_path_factory):
    out = tmp_path_factory.mktemp("chu2013_synthetic") / "r"
    result = CliRunner().invoke(app, ["reproduce", "chu2013_synthetic", "--fast", "--out", str(out)])
    assert result.exit_code == 0, result.output
    return out, json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def tiny():
    """The very corpus the fast run simulates (seed 0)."""
    return simulate("phac", size="tiny", random_state=0)


def test_registered():
    rep = get_reproduction("chu2013_synthetic")
    assert rep.run is run_synthetic and rep.default_data == "synthetic"


def test_config_describes_the_tiny_preset(fast_results, tiny):
    _, res = fast_results
    config = res["config"]
    assert config["fast"] is True and res["seed"] == 0
    assert config["n_trials"] == len(tiny) == 48 and config["n_objects"] == tiny.n_objects == 16
    assert config["eps"] == PHAC_EPS and config["n_timepoints"] == 10
    assert res["published"] == json.loads(json.dumps(PUBLISHED))


def test_learners_flags_and_f1(fast_results, tiny):
    _, res = fast_results
    table = tiny.multilabels["adjectives"]
    # adjectives with >= 2 positive and >= 2 negative objects; the others cannot be split by object
    usable = [a for a in table.columns if 2 <= int(table[a].sum()) <= len(table) - 2]
    assert res["adjectives"] == usable and 0 < len(usable) < 24
    assert "bumpy" not in usable and "compressible" in usable  # 0 and 7 of 16 objects positive (seed 0)
    learners = res["learners"]
    assert set(learners) == {"static_best_ep", "dynamic_hmm"}  # MiniRocket only outside fast mode
    for name, entry in learners.items():
        assert entry["leaky"] is False, name  # every split is object-held-out: nothing saw test labels
        assert set(entry["per_adjective"]) == set(usable)
        f1s = [v["f1"] for v in entry["per_adjective"].values()]
        assert all(0.0 <= f <= 1.0 for f in f1s)
        assert 0.0 <= entry["mean_f1"] <= 1.0 and entry["mean_f1"] == pytest.approx(np.mean(f1s))
        assert res["summary"][name] == pytest.approx(entry["mean_f1"], abs=5e-4)
        assert entry["wall_s"] >= 0


def test_reported_splits_are_object_disjoint(fast_results, tiny):
    _, res = fast_results
    y_all, adjectives = tiny.labels("adjectives")
    groups = tiny.groups
    learners = res["learners"]
    for adj in res["adjectives"]:
        y = y_all[:, list(adjectives).index(adj)].astype(int)
        reported = learners["static_best_ep"]["per_adjective"][adj]
        assert learners["dynamic_hmm"]["per_adjective"][adj]["test_objects"] == reported["test_objects"]
        test_objects = set(reported["test_objects"])
        test = np.isin(groups, list(test_objects))
        # an object's trials all on one side, and the trial counts in results.json agree with the data
        assert not test_objects & set(groups[~test].tolist()), adj
        assert reported["n_test_positive_trials"] == int(y[test].sum()), adj
        # both classes are represented among the test and the training objects (stratified by object)
        assert 0 < y[test].sum() < test.sum() and 0 < y[~test].sum() < (~test).sum(), adj
        # it is the split the run's splitter draws with the run's seed
        train_idx, test_idx = next(AdjectiveStratifiedObjectSplit(random_state=0).split(None, y, groups))
        assert set(groups[test_idx].tolist()) == test_objects
        assert not set(groups[train_idx].tolist()) & test_objects


def test_refuses_to_overwrite_results(tmp_path):
    (tmp_path / "results.json").write_text('{"mine": 1}')
    with pytest.raises(FileExistsError, match="results.json exists"):
        run_synthetic(tmp_path, fast=True)
    assert json.loads((tmp_path / "results.json").read_text()) == {"mine": 1}
