"""chu2013_synthetic fast mode end to end on ``sim.simulate("phac", size="tiny")``: learners, flags, F1, splits."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import AdjectiveStratifiedObjectSplit, Results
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
    return Results.load(out), json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def tiny():
    """The very corpus the fast run simulates (seed 0)."""
    return simulate("phac", size="tiny", random_state=0)


def test_registered():
    rep = get_reproduction("chu2013_synthetic")
    assert rep.run is run_synthetic and rep.default_data == "synthetic"


def test_record_describes_the_tiny_preset(fast_results, tiny):
    results, record = fast_results
    assert record["reproduction"]["fast"] is True and record["seed"] == 0
    assert results.record["n_trials"] == len(tiny) == 48 and results.record["n_objects"] == tiny.n_objects == 16
    assert record["reproduction"]["eps"] == PHAC_EPS and record["reproduction"]["n_timepoints"] == 10
    assert record["published"] == json.loads(json.dumps(PUBLISHED))
    assert record["task"]["data"] == "simulated"


def test_learners_flags_and_f1(fast_results, tiny):
    results, _ = fast_results
    table = tiny.multilabels["adjectives"]
    # adjectives with >= 2 positive and >= 2 negative objects; the others cannot be split by object
    usable = [a for a in table.columns if 2 <= int(table[a].sum()) <= len(table) - 2]
    assert results.record["adjectives"] == usable and 0 < len(usable) < 24
    assert "bumpy" not in usable and "compressible" in usable  # 0 and 7 of 16 objects positive (seed 0)
    f1 = results.frame.query("metric == 'f1'")
    assert set(f1["pipeline"]) == {"chance", "majority", "static_best_ep", "dynamic_hmm"}  # no MiniRocket when fast
    assert not f1["leaky"].any() and not f1["object_overlap"].any()  # object-held-out, nothing saw test labels
    for name, rows in f1.groupby("pipeline"):
        assert set(rows["label"]) == set(usable), name
        assert rows["value"].between(0, 1).all()
    summary = results.summary(ci=False).query("metric == 'f1' and label == ''").set_index("pipeline")["mean"]
    assert summary["static_best_ep"] == pytest.approx(f1.query("pipeline == 'static_best_ep'")["value"].mean())


def test_splits_are_object_disjoint_and_the_seeds_own(fast_results, tiny):
    results, _ = fast_results
    y_all, adjectives = tiny.labels("adjectives")
    groups = tiny.groups
    for fold in results.manifest:
        y = y_all[:, list(adjectives).index(fold["scope"])].astype(int)
        test_objects = set(fold["test_objects"])
        assert not test_objects & set(fold["train_objects"]), fold["scope"]
        test = np.isin(groups, list(test_objects))
        assert sorted(fold["test_trials"]) == sorted(tiny.trial_ids[test].tolist())
        # both classes among the test and the training objects (stratified by object)
        assert 0 < y[test].sum() < test.sum() and 0 < y[~test].sum() < (~test).sum(), fold["scope"]
        # it is the split the run's splitter draws with the run's seed
        _, test_idx = next(AdjectiveStratifiedObjectSplit(random_state=0).split(None, y, groups))
        assert set(groups[test_idx].tolist()) == test_objects


def test_refuses_to_overwrite_results(tmp_path):
    (tmp_path / "results.json").write_text('{"mine": 1}')
    with pytest.raises(FileExistsError, match="results.json exists"):
        run_synthetic(tmp_path, fast=True)
    assert json.loads((tmp_path / "results.json").read_text()) == {"mine": 1}
