"""chu2013 fast mode on the real Penn features: structure, leak labels, split facts, and the CLI."""

import json

import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.reproductions import get_reproduction


@pytest.fixture(scope="module")
def fast_results(shared_datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("chu2013")
    result = CliRunner().invoke(
        app, ["reproduce", "chu2013", "--data", str(shared_datasets), "--fast", "--out", str(out / "r")]
    )
    assert result.exit_code == 0, result.output
    return out / "r", json.loads((out / "r" / "results.json").read_text())


def test_registered():
    rep = get_reproduction("chu2013")
    assert rep.default_data == "phac2-penn-bolt-features"


def test_fast_mode_results(fast_results):
    out, res = fast_results
    learners = res["learners"]
    assert {"static_best_ep", "svm_hmm_scores", "logreg_all_eps"} <= set(learners)
    assert learners["svm_hmm_scores"]["leaky"] is True
    assert learners["static_best_ep"]["leaky"] is False and learners["logreg_all_eps"]["leaky"] is False
    for entry in learners.values():
        assert len(entry["per_adjective"]) == 24
        assert 0 <= entry["mean_f1"] <= 1
        f1s = [v["f1"] for v in entry["per_adjective"].values()]
        assert entry["mean_f1"] == pytest.approx(sum(f1s) / 24)
        low, high = entry["mean_f1_ci95_over_adjectives"]
        assert min(f1s) <= low <= entry["mean_f1"] <= high <= max(f1s)
    absorbent = learners["static_best_ep"]["per_adjective"]["absorbent"]
    # PROVENANCE.md: absorbent's test split is objects 119, 120, 410, 503, 507-509: 70 trials, 20 positive
    assert absorbent["test_objects"] == ["119", "120", "410", "503", "507", "508", "509"]
    assert absorbent["n_test_trials"] == 70 and absorbent["n_test_positive_trials"] == 20
    assert absorbent["best_ep"] in {"squeeze", "hold", "slow_slide", "fast_slide"}
    assert sorted(res["straddling_adjectives"]) == ["nice", "sticky", "unpleasant"]
    assert learners["static_best_ep"]["per_adjective"]["nice"]["object_disjoint"] is False
    assert res["published"]["phac2"]["mean_f1"] == 0.77
    assert res["summary"]["best_honest"] != "svm_hmm_scores"
    assert res["seed"] == 0 and res["config"]["fast"] is True
    assert (out / "per_adjective_f1.csv").read_text().count("\n") == 25


def test_hmm_channel_groups_follow_penn_sensors():
    from hapticlearn.reproductions.chu2013 import hmm_channel_groups

    names = [
        "hold/biotac0/PDC",
        "hold/biotac0/TDC",
        "hold/biotac0/TAC",
        "hold/biotac0/E1",
        "hold/biotac0/E19",
        "hold/biotac0_pac/PAC",
        "hold/biotac1/PDC",
        "hold/gripper/aperture",
        "squeeze/biotac0/PDC",
    ]
    assert hmm_channel_groups(names) == {
        "hold/pdc": [0, 6],
        "hold/tac": [2],
        "hold/electrodes": [3, 4],
        "hold/pac": [5],
        "squeeze/pdc": [8],
    }  # TDC and the gripper have no HMM in Penn's pipeline
