"""chu2013 fast mode on the real Penn features: Results, manifest with trial ids, leak and overlap flags, averages."""

import json

import pandas as pd
import pytest
from typer.testing import CliRunner

from hapticlearn.cli import app
from hapticlearn.evaluation import Results
from hapticlearn.reproductions import get_reproduction
from hapticlearn.reproductions.chu2013 import PUBLISHED, hmm_channel_groups

N_TRIALS, N_OBJECTS, N_ADJECTIVES = 600, 60, 24
STRADDLING = ["nice", "sticky", "unpleasant"]  # PROVENANCE.md: Penn's splits divide one object's runs 5/5
HONEST = ["static_best_ep", "logreg_all_eps"]


@pytest.fixture(scope="module")
def fast_run(shared_datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("chu2013") / "r"
    args = ["reproduce", "chu2013", "--data", str(shared_datasets), "--fast", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    return out, Results.load(out)


def test_registered():
    assert get_reproduction("chu2013").default_data == "phac2-penn-bolt-features"


def test_results_record(fast_run):
    out, res = fast_run
    record = res.record
    assert record["task"]["name"] == "phac2/adjectives" and record["task"]["data"] == "real"
    assert record["n_trials"] == N_TRIALS and record["n_objects"] == N_OBJECTS and len(record["classes"]) == 24
    assert record["protocol"]["name"] == "PredefinedObjectSplit" and record["protocol"]["per_label"] is True
    assert record["reproduction"]["fast"] is True and record["seed"] == 0
    assert record["published"] == json.loads(json.dumps(PUBLISHED))
    assert sorted(record["straddling_adjectives"]) == STRADDLING
    assert set(res.frame["pipeline"]) == {"chance", "majority", "svm_hmm_scores", *HONEST}
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["headline"] == record["headline"] and len(on_disk["summary"]) == len(res.summary(ci=False))


def test_manifest_has_penn_splits_with_trial_ids(fast_run):
    _, res = fast_run
    assert len(res.manifest) == N_ADJECTIVES  # one Penn train/test split per adjective
    for fold in res.manifest:
        assert len(fold["train_trials"]) + len(fold["test_trials"]) == N_TRIALS
        assert not set(fold["train_trials"]) & set(fold["test_trials"])
        assert bool(fold["straddling_objects"]) is (fold["scope"] in STRADDLING)
    absorbent = next(m for m in res.manifest if m["scope"] == "absorbent")
    # PROVENANCE.md: absorbent's test split is objects 119, 120, 410, 503, 507-509: 70 trials, 20 positive
    assert absorbent["test_objects"] == ["119", "120", "410", "503", "507", "508", "509"]
    assert absorbent["n_test"] == 70 and len(absorbent["test_trials"]) == 70
    fold = next(f for f in res.folds if f["pipeline"] == "static_best_ep" and f["scope"] == "absorbent")
    assert fold["test_trials"] == absorbent["test_trials"] and sum(fold["y_true"]) == 20
    assert fold["chosen"]["estimator_"]["best_ep_"] in {"squeeze", "hold", "slow_slide", "fast_slide"}


def test_leaky_and_overlap_flags(fast_run):
    _, res = fast_run
    f = res.frame
    assert set(f.loc[f["leaky"], "pipeline"]) == {"svm_hmm_scores"}
    assert set(f.loc[f["object_overlap"], "label"]) == set(STRADDLING)
    assert (f["n_test_trials"] + f["n_train_trials"] == N_TRIALS).all()


def test_headline(fast_run):
    _, res = fast_run
    head = res.record["headline"]
    f1 = res.frame.query("metric == 'f1' and label != ''").pivot(index="label", columns="pipeline", values="value")
    summary = res.summary(ci=False).query("metric == 'f1' and label == ''").set_index("pipeline")["mean"]
    disjoint = [a for a in f1.index if a not in STRADDLING]
    for name, h in head.items():
        assert h["leaky"] is (name == "svm_hmm_scores")
        assert h["n_adjectives"] == 24 and h["n_object_disjoint_adjectives"] == 21 and h["n_test_objects"] == 21
        assert h["mean_f1"] == pytest.approx(f1[name].mean(), abs=5e-5) == pytest.approx(summary[name], abs=5e-5)
        assert h["mean_f1_object_disjoint"] == pytest.approx(f1.loc[disjoint, name].mean(), abs=5e-5)
        for key in ("mean_f1", "mean_f1_object_disjoint", "f1_by_object"):
            low, high = h[f"{key}_ci95"]
            assert 0.0 <= low <= h[key] <= high <= 1.0, (name, key)
    assert head["majority"]["mean_f1"] == 0.0  # never says an adjective applies
    # measured before and after the rebuild, fast mode (real data, Penn splits; chance 0.31 by adjective, 0.41 by
    # object): static_best_ep 0.466 / 0.495 by object, logreg 0.534 / 0.582, leaky HMM-SVM 0.829 / 0.765
    chance = head["chance"]
    for name in HONEST:
        assert 0.35 <= head[name]["mean_f1"] <= 0.65 and head[name]["mean_f1"] > chance["mean_f1"] + 0.1
        assert 0.35 <= head[name]["f1_by_object"] <= 0.75 and head[name]["f1_by_object"] > chance["f1_by_object"]
    leaky = head["svm_hmm_scores"]
    assert leaky["mean_f1"] > 0.75 and all(leaky["mean_f1"] > head[n]["mean_f1"] + 0.15 for n in HONEST)


def _per_label_results(folds: list[dict], manifest: list[dict]) -> Results:
    frame = pd.DataFrame({"pipeline": ["p"], "metric": ["f1"], "label": [""], "value": [0.0], "leaky": [False]})
    record = {"task": {"name": "t", "data": "simulated"}, "classes": ["a", "b"], "kind": "multilabel"}
    return Results(frame, manifest, folds, record)


def test_f1_by_object_pools_the_labels_by_trial():
    # label a tests trials 1, 2 (objects x, y); label b tests trials 2, 3 (objects y, y)
    folds = [
        {"pipeline": "p", "scope": "a", "test_trials": [1, 2], "object_ids": ["x", "y"], "y_true": [1, 1],
         "y_pred": [1, 0]},
        {"pipeline": "p", "scope": "b", "test_trials": [2, 3], "object_ids": ["y", "y"], "y_true": [1, 0],
         "y_pred": [1, 1]},
    ]
    res = _per_label_results(folds, [{"scope": "a"}, {"scope": "b"}])
    (row,) = res.f1_by_object(n_boot=50).to_dict(orient="records")
    # trial 1: {a} vs {a} -> 1; trial 2: {a, b} vs {b} -> 2/3; trial 3: {} vs {b} -> 0; object y: (2/3 + 0) / 2
    assert row["value"] == pytest.approx((1 + 1 / 3) / 2)
    assert row["n_objects"] == 2 and row["n_trials"] == 3 and row["leaky"] is False
    folds[1]["test_trials"] = [2, 2]
    with pytest.raises(ValueError, match="tested more than once for label 'b'"):
        _per_label_results(folds, [{"scope": "a"}, {"scope": "b"}]).f1_by_object()
    with pytest.raises(ValueError, match="per-label protocols"):
        _per_label_results(folds, [{"scope": ""}]).f1_by_object()


def test_hmm_channel_groups_follow_penn_sensors():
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


def test_refuses_to_overwrite_results(tmp_path, shared_datasets):
    out = tmp_path / "r"
    out.mkdir()
    (out / "results.json").write_text('{"mine": 1}')
    args = ["reproduce", "chu2013", "--data", str(shared_datasets), "--fast", "--out", str(out)]
    result = CliRunner().invoke(app, args)
    assert result.exit_code != 0 and "exists" in result.output
    assert json.loads((out / "results.json").read_text()) == {"mine": 1} and not (out / "folds").exists()
