"""The mmm reproduction (paper 000) as Task + pipelines + Evaluation, on the simulated presets."""

import json

import numpy as np
import pytest

from hapticlearn import MultimodalArrays
from hapticlearn.evaluation import SCORERS, Results
from hapticlearn.model_selection import WithinObjectTrialSplit
from hapticlearn.reproductions import mmm


@pytest.fixture
def one_thread():
    torch = pytest.importorskip("torch")
    old = torch.get_num_threads()
    torch.set_num_threads(1)  # two cores shared by the whole suite
    yield
    torch.set_num_threads(old)


def test_exact_match_per_head_scores_each_named_block():
    classes = np.array(["colour__red", "colour__blue", "category__a", "category__b", "loose"])
    y = np.array([[1, 0, 1, 0, 1], [0, 1, 0, 1, 0]])
    pred = np.array([[1, 0, 0, 1, 1], [0, 1, 0, 1, 1]])  # colour right twice, category once, "loose" once
    scores = SCORERS["multilabel"]["exact_match_per_head"](y, pred, classes, np.array(["a", "b"]))
    assert scores == {"category": 0.5, "colour": 1.0, "loose": 0.5}
    assert SCORERS["multilabel"]["exact_match"](y, pred, classes, None) == 0.0


def test_pairs_name_every_label_by_its_head():
    data = mmm.load_pairs(preset="vhac", size="tiny", image_size=32, random_state=0)
    assert isinstance(data.X, MultimodalArrays) and data.X["tactile"].shape == (len(data.y), 4, 300)
    assert data.X["image"].shape == (len(data.y), 3, 32, 32) and data.y.shape == (len(data.y), len(data.classes))
    objects = data.source.objects.loc[data.groups]  # the paired trials' object table
    on = [{c.split("__")[0]: c.split("__", 1)[1] for c in data.classes[row == 1] if "__" in c} for row in data.y]
    assert [o["colour"] for o in on] == objects["colour"].tolist()
    assert [o["shape"] for o in on] == objects["shape"].tolist()
    assert [o["category"] for o in on] == data.groups.tolist()  # the category is the object, as in paper 000


def test_phac2_tactile_step_is_fitted_on_the_training_pairs_only(one_thread):
    from hapticlearn.reproductions._neural_data import mmm_tactile

    data = mmm.load_pairs(preset="phac2", size="tiny", image_size=32, random_state=0)
    assert data.X["tactile"].dtype == object  # raw trials: the haptic images are made inside the pipeline
    pipe = mmm.make_pipelines("phac2", data.classes, methods=["mmm"], fast=True, seed=0)["mmm"]
    train, _ = next(WithinObjectTrialSplit((1, 7), n_repeats=1, random_state=0).split(data.X, None, data.groups))
    Xt = pipe[:-1].fit(data.X[train], data.y[train]).transform(data.X)
    np.testing.assert_allclose(Xt["tactile"], mmm_tactile(data.source, "phac2", fit_rows=train), rtol=1e-6)
    np.testing.assert_array_equal(Xt["image"], data.X["image"])


def test_run_is_an_evaluation_with_the_same_within_object_partitions_for_every_method(tmp_path, one_thread):
    res = mmm.run(tmp_path, fast=True, presets=("vhac",), methods=("mmm", "soft"), n_repeats=2, image_size=16)
    record = res["results"]["vhac"]
    assert list(record["methods"]) == ["chance", "majority", "mmm", "soft"]
    assert res["object_overlap"] is True and "within-object" in res["warning"]
    loaded = Results.load(tmp_path / record["results_dir"])
    assert loaded.frame["object_overlap"].all() and not loaded.frame["leaky"].any()
    assert loaded.record["task"]["data"] == "simulated"
    assert len(loaded.manifest) == 2
    n_objects = loaded.record["n_objects"]
    for fold in loaded.manifest:  # 1:9 of 3 pairs: one pair of every object tested, so every object straddles
        assert fold["n_test"] == n_objects and len(fold["straddling_objects"]) == len(fold["test_objects"]) == n_objects
    by_fold = {}
    for entry in loaded.folds:
        by_fold.setdefault(entry["fold"], set()).add(tuple(entry["test_trials"]))
    assert all(len(tests) == 1 for tests in by_fold.values())  # every pipeline tested on the same pairs
    assert by_fold[0] != by_fold[1]  # two different partitions
    heads = np.array([c.split("__")[0] for c in loaded.record["classes"]])
    for name in ("mmm", "soft", "majority"):  # means over repeats of what the folds predicted
        folds = [e for e in loaded.folds if e["pipeline"] == name]
        same = [np.asarray(e["y_true"]) == np.asarray(e["y_pred"]) for e in folds]
        assert record["methods"][name]["exact_match"] == pytest.approx(np.mean([m.all(axis=1).mean() for m in same]))
        for head in ("colour", "shape", "material", "category"):
            expected = np.mean([m[:, heads == head].all(axis=1).mean() for m in same])
            assert record["methods"][name]["exact_match_per_head"][head] == pytest.approx(expected)
    n_params = {m: r["n_parameters"] for m, r in record["methods"].items()}
    assert n_params["chance"] is None and n_params["soft"] > n_params["mmm"] > 0  # soft: one FC tower per task
    assert json.loads((tmp_path / "results.json").read_text())["summary"]["vhac"]["mmm"]["n_parameters"] > 0
    with pytest.raises(FileExistsError):
        mmm.run(tmp_path, fast=True, presets=("vhac",))


def test_cli_refuses_bad_options_before_training(tmp_path):
    from typer.testing import CliRunner

    from hapticlearn.cli import app

    runner = CliRunner()
    for option in ("methods=[mmm, nope]", "presets=[phac3]"):
        result = runner.invoke(app, ["reproduce", "mmm", "--fast", "--out", str(tmp_path), "-O", option])
        assert result.exit_code == 1, result.output
    assert not any(tmp_path.iterdir())
