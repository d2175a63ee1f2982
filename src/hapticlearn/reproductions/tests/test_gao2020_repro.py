"""gao2020 fast mode on the real ``biotac-slide-20mat`` corpus: split honesty, result structure, seeds, no overwrite."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

pytest.importorskip("aeon")

from hapticlearn.cli import app
from hapticlearn.evaluation import LeaveOneObjectOut, WithinObjectTrialSplit, split_manifest
from hapticlearn.reproductions import gao2020 as gao
from hapticlearn.reproductions import get_reproduction

_REAL_MAKE_CLASSIFIER = gao.make_classifier
N_MATERIALS, N_FAST_TRIALS = 20, 8  # fast mode keeps trials 1-8 of every material
# PROVENANCE.md: roughness is 11 smooth / 2 middle_rough / 7 rough materials
ROUGHNESS_TRIALS = {"middle_rough": 2 * N_FAST_TRIALS, "rough": 7 * N_FAST_TRIALS, "smooth": 11 * N_FAST_TRIALS}


@pytest.fixture(scope="module")
def fast_results(shared_datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("gao2020") / "r"
    returned = gao.run(out, data=shared_datasets, fast=True, seed=0)
    on_disk = json.loads((out / "results.json").read_text())
    return out, returned, on_disk


@pytest.fixture(scope="module")
def fast_trials(shared_datasets):
    return gao._load(shared_datasets, fast=True)


def test_registered():
    rep = get_reproduction("gao2020")
    assert rep.default_data == "biotac-slide-20mat" and rep.run is gao.run


def test_results_json_matches_the_returned_record(fast_results):
    _, returned, on_disk = fast_results
    assert on_disk["summary"] == returned["summary"]
    assert on_disk["seed"] == 0 and on_disk["config"]["fast"] is True
    assert on_disk["config"]["n_trials"] == N_MATERIALS * N_FAST_TRIALS
    assert on_disk["config"]["protocols"] == {"material": "WithinObjectTrialSplit", "roughness": "LeaveOneObjectOut"}
    assert set(on_disk["tasks"]) == {"material", "roughness"}
    for task, entry in on_disk["tasks"].items():
        assert set(entry["pipelines"]) == {"static", "minirocket"}
        for name, res in entry["pipelines"].items():
            assert on_disk["summary"][f"{task}/{name}"] == pytest.approx(res["mean_accuracy"], abs=5e-4)
            assert all(0.0 <= a <= 1.0 for a in res["accuracy_per_fold"])
            assert res["mean_accuracy"] == pytest.approx(np.mean(res["accuracy_per_fold"]))
            assert 0.0 <= res["macro_f1_pooled"] <= 1.0 and res["std_accuracy"] >= 0.0


def test_material_split_is_flagged_within_object(fast_results, fast_trials):
    _, _, res = fast_results
    material = res["tasks"]["material"]
    assert material["object_overlap"] is True
    assert material["protocol"] == WithinObjectTrialSplit.protocol and "straddle" in material["protocol"]
    assert material["n_classes"] == N_MATERIALS and material["chance"] == pytest.approx(1 / N_MATERIALS)
    assert "impossible" in res["note"] and "within-object" in res["summary"]["note"]
    # what the run's splitter does on this data: every material on both sides, 2 of its 8 trials in test
    manifest = split_manifest(WithinObjectTrialSplit((1, 4), n_repeats=1, random_state=0), groups=fast_trials.groups)
    assert fast_results[2]["tasks"]["material"]["split_manifest"] == manifest  # the results file records its folds
    assert len(manifest) == 1 and len(manifest[0]["straddling_objects"]) == N_MATERIALS
    assert manifest[0]["n_test"] == 2 * N_MATERIALS
    for name, pipe in material["pipelines"].items():
        assert len(pipe["accuracy_per_fold"]) == 1  # fast mode: one repeat
        matrix = np.asarray(pipe["confusion"]["matrix"])
        assert matrix.shape == (N_MATERIALS, N_MATERIALS)
        np.testing.assert_array_equal(matrix.sum(axis=1), 2)  # 2 test trials of each material
        assert pipe["mean_accuracy"] == pytest.approx(np.trace(matrix) / matrix.sum())
        # far above the 5 % chance (measured: static 0.825, minirocket 0.975 on the 2-core dev CPU)
        assert pipe["mean_accuracy"] > 10 * material["chance"], name


def test_roughness_split_is_object_disjoint(fast_results, fast_trials):
    _, _, res = fast_results
    rough = res["tasks"]["roughness"]
    assert rough["object_overlap"] is False and rough["protocol"] == LeaveOneObjectOut.protocol
    assert rough["n_classes"] == 3
    assert rough["chance"] == pytest.approx(ROUGHNESS_TRIALS["smooth"] / (N_MATERIALS * N_FAST_TRIALS))
    # the manifest of the splitter the run names, on the very trials it loaded: no material on both sides
    manifest = split_manifest(LeaveOneObjectOut(), groups=fast_trials.groups)
    assert fast_results[2]["tasks"]["roughness"]["split_manifest"] == manifest
    assert len(manifest) == N_MATERIALS
    assert sorted(m["test_objects"][0] for m in manifest) == sorted(fast_trials.objects.index.astype(str))
    for fold in manifest:
        assert fold["straddling_objects"] == [] and len(fold["test_objects"]) == 1
        assert not set(fold["train_objects"]) & set(fold["test_objects"])
        assert fold["n_test"] == N_FAST_TRIALS
    for pipe in rough["pipelines"].values():
        assert len(pipe["accuracy_per_fold"]) == N_MATERIALS  # one fold per held-out material
        confusion = pipe["confusion"]
        matrix = np.asarray(confusion["matrix"])
        # every trial tested exactly once, with its own material's roughness
        assert dict(zip(confusion["labels"], matrix.sum(axis=1).tolist())) == ROUGHNESS_TRIALS
        assert pipe["mean_accuracy"] == pytest.approx(np.trace(matrix) / matrix.sum())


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

    def tasks(out, seed):
        res = gao.run(tmp_path / out, data="unused", fast=True, seed=seed)
        assert res["seed"] == seed and res["config"]["n_trials"] == 6 * N_FAST_TRIALS
        for entry in res["tasks"].values():
            for pipe in entry["pipelines"].values():
                pipe.pop("wall_s")
        return res["tasks"]

    first = tasks("a", 0)
    assert len(first["roughness"]["pipelines"]["static"]["accuracy_per_fold"]) == 6
    assert tasks("b", 0) == first
    assert tasks("c", 1) != first  # the seed reaches the material split and the models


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
