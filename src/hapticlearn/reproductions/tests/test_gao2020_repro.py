"""gao2020 fast mode on the real ``biotac-slide-20mat`` corpus: the two tasks' Results, split honesty, seeds."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("aeon")

from hapticlearn.cli import app
from hapticlearn.evaluation import Results
from hapticlearn.reproductions import gao2020 as gao
from hapticlearn.reproductions import get_reproduction

_REAL_MAKE_CLASSIFIER = gao.make_classifier
N_MATERIALS, N_FAST_TRIALS = 20, 8  # fast mode keeps trials 1-8 of every material
N_TRIALS = N_MATERIALS * N_FAST_TRIALS
# PROVENANCE.md: roughness is 11 smooth / 2 middle_rough / 7 rough materials
ROUGHNESS_MATERIALS = {"middle_rough": 2, "rough": 7, "smooth": 11}
PIPELINES = {"chance", "majority", "static", "minirocket"}


@pytest.fixture(scope="module")
def fast_run(shared_datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("gao2020") / "r"
    returned = gao.run(out, data=shared_datasets, fast=True, seed=0)
    return out, returned, json.loads((out / "results.json").read_text())


@pytest.fixture(scope="module")
def fast_trials(shared_datasets):
    return gao._load(shared_datasets, fast=True)


def _accuracy(results: Results) -> dict[str, float]:
    rows = results.summary(ci=False).query("metric == 'accuracy' and label == ''")
    return dict(zip(rows["pipeline"], rows["mean"]))


def test_registered():
    rep = get_reproduction("gao2020")
    assert rep.default_data == "biotac-slide-20mat" and rep.run is gao.run


def test_index_is_what_run_returned(fast_run):
    out, returned, on_disk = fast_run
    assert on_disk == json.loads(json.dumps(returned, default=str))
    assert on_disk["seed"] == 0 and on_disk["config"]["fast"] is True and on_disk["config"]["n_trials"] == N_TRIALS
    assert on_disk["published"] == {} and "impossible" in on_disk["note"]
    assert set(on_disk["tasks"]) == set(gao.TASKS)
    for folder, entry in on_disk["tasks"].items():
        assert entry["task"] == gao.TASKS[folder] and set(entry["pipelines"]) == PIPELINES
        for pipe, head in entry["pipelines"].items():
            assert on_disk["summary"][f"{folder}/{pipe}"] == head["accuracy"]
            low, high = head["accuracy_ci95"]
            assert 0.0 <= low <= high <= 1.0
        assert (out / folder / "results.csv").is_file() and (out / folder / "folds.json").is_file()


def test_material_is_within_sample_and_flagged(fast_run, fast_trials):
    out, _, index = fast_run
    res = Results.load(out / "material")
    assert res.record["task"]["name"] == "slide20/material" and res.record["task"]["data"] == "real"
    assert res.record["protocol"]["name"] == "WithinObjectTrialSplit" and res.record["protocol"]["object_overlap"]
    assert res.frame["object_overlap"].all() and not res.frame["leaky"].any()
    assert set(res.frame["pipeline"]) == PIPELINES and set(res.frame["metric"]) == set(gao.SCORING)
    (fold,) = res.manifest  # fast mode: one repeat of the 1:4 split
    assert len(fold["straddling_objects"]) == N_MATERIALS  # every material on both sides, by design
    assert fold["n_test"] == 2 * N_MATERIALS and fold["n_train"] == N_TRIALS - 2 * N_MATERIALS
    assert sorted(fold["train_trials"] + fold["test_trials"]) == sorted(fast_trials.trial_ids.tolist())
    tested = fast_trials.groups[np.isin(fast_trials.trial_ids, fold["test_trials"])]
    assert dict(zip(*np.unique(tested, return_counts=True))) == {m: 2 for m in fast_trials.objects.index}
    acc = _accuracy(res)
    assert acc["majority"] == pytest.approx(1 / N_MATERIALS)  # balanced classes: one material's 2 of 40 trials
    # measured before and after the rebuild, fast mode: static 0.875, minirocket 0.975 (chance 0.05)
    assert 0.75 <= acc["static"] <= 1.0 and acc["minirocket"] >= 0.9
    assert index["tasks"]["material"]["pipelines"]["static"]["object_overlap"] is True


def test_roughness_is_leave_one_material_out(fast_run, fast_trials):
    out, _, index = fast_run
    res = Results.load(out / "roughness")
    assert res.record["protocol"]["name"] == "LeaveOneObjectOut" and not res.record["protocol"]["object_overlap"]
    assert not res.frame["object_overlap"].any()
    assert len(res.manifest) == N_MATERIALS
    assert sorted(m["test_objects"][0] for m in res.manifest) == sorted(fast_trials.objects.index)
    for fold in res.manifest:
        assert fold["straddling_objects"] == [] and len(fold["test_objects"]) == 1
        assert len(fold["test_trials"]) == N_FAST_TRIALS and len(fold["train_trials"]) == N_TRIALS - N_FAST_TRIALS
        assert not set(fold["train_trials"]) & set(fold["test_trials"])
    for pipe in PIPELINES:  # every trial tested once, with its own material's roughness
        folds = [f for f in res.folds if f["pipeline"] == pipe]
        assert sorted(t for f in folds for t in f["test_trials"]) == sorted(fast_trials.trial_ids.tolist())
        y_true = np.concatenate([f["y_true"] for f in folds])
        assert dict(zip(*np.unique(y_true, return_counts=True))) == {
            c: n * N_FAST_TRIALS for c, n in ROUGHNESS_MATERIALS.items()
        }
    acc = _accuracy(res)
    # a held-out smooth material leaves 10 smooth of 19 in training, so the majority always says smooth: 11/20
    assert acc["majority"] == pytest.approx(11 / 20)
    assert index["tasks"]["roughness"]["pipelines"]["majority"]["accuracy"] == pytest.approx(0.55)
    # measured before and after the rebuild, fast mode: static 0.456, minirocket 0.544, no better than the majority
    assert 0.3 <= acc["static"] <= 0.65 and 0.35 <= acc["minirocket"] <= 0.7


def _small_models(name, *, random_state=None, **params):
    """The run's pipelines at tiny sizes, so the seed check costs three cheap runs instead of full ones."""
    params = {"n_kernels": 84} if name == "minirocket" else {"n_estimators": 5}
    return _REAL_MAKE_CLASSIFIER(name, random_state=random_state, **params)


def test_same_seed_same_results(fast_trials, tmp_path, monkeypatch):
    # 2 materials of each roughness class (6 leave-one-material-out folds), tiny models: the run's own seeding
    y = fast_trials.labels("roughness")[0].astype(str)
    keep = [g for c in sorted(set(y)) for g in sorted(set(fast_trials.groups[y == c]))[:2]]
    subset = fast_trials[np.isin(fast_trials.groups, keep)]
    monkeypatch.setattr(gao, "_load", lambda data, fast: subset)
    monkeypatch.setattr(gao, "make_classifier", _small_models)

    def predictions(out, seed):
        res = gao.run(tmp_path / out, data="unused", fast=True, seed=seed)
        assert res["seed"] == seed and res["config"]["n_trials"] == 6 * N_FAST_TRIALS
        return {t: [(f["pipeline"], f["test_trials"], f["y_pred"]) for f in Results.load(tmp_path / out / t).folds]
                for t in gao.TASKS}

    first = predictions("a", 0)
    assert len([f for f in first["roughness"] if f[0] == "static"]) == 6
    assert predictions("b", 0) == first
    assert predictions("c", 1) != first  # the seed reaches the material split and the models


def test_refuses_to_overwrite_results(tmp_path, shared_datasets):
    out = tmp_path / "r"
    out.mkdir()
    (out / "results.json").write_text('{"mine": 1}')
    with pytest.raises(FileExistsError, match="results.json exists"):
        gao.run(out, data=shared_datasets, fast=True)
    result = CliRunner().invoke(
        app, ["reproduce", "gao2020", "--data", str(shared_datasets), "--fast", "--out", str(out)]
    )
    assert result.exit_code != 0 and "exists" in result.output
    assert json.loads((out / "results.json").read_text()) == {"mine": 1}
    assert not (out / "material").exists()  # refused before any training
