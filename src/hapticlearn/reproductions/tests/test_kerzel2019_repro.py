"""kerzel2019 on the evaluation spine: 10-fold within-object CV (flagged), the six models, the published table."""

import json

import numpy as np
import pytest

pytest.importorskip("torch")


def test_models_stop_early_on_squeezes_of_every_object_not_on_held_out_objects():
    from sklearn.base import clone

    from hapticlearn.evaluation._evaluation import _consumes_groups
    from hapticlearn.reproductions.kerzel2019 import PUBLISHED, make_pipelines

    pipelines = make_pipelines(fast=True, seed=3)
    assert list(pipelines) == list(PUBLISHED)
    for model in pipelines.values():
        params = model.get_params()
        assert params["max_epochs"] == 2 and params["random_state"] == 3
        assert params["validation_fraction"] == pytest.approx(1 / 9)
        assert not _consumes_groups(clone(model))  # a held-out object would be a class never trained on


def test_fast_run_writes_loadable_results_flagged_within_object(tmp_path):
    from hapticlearn.evaluation import Results
    from hapticlearn.reproductions import kerzel2019

    res = kerzel2019.run(tmp_path / "k", fast=True, models=("tactile", "mlp"))
    loaded = Results.load(tmp_path / "k")
    frame = loaded.frame
    assert set(frame["pipeline"]) == {"chance", "majority", "tactile", "mlp"}
    assert frame["object_overlap"].all() and not frame["leaky"].any() and set(frame["data"]) == {"simulated"}
    assert res["protocol"]["name"] == "WithinObjectKFold" and res["protocol"]["object_overlap"] is True
    # tiny preset: 16 objects x 8 squeezes, 2 folds; every squeeze tested once, every object on both sides
    assert res["n_trials"] == 128 and res["n_objects"] == 16 and len(loaded.manifest) == 2
    tested = [t for m in loaded.manifest for t in m["test_trials"]]
    assert sorted(tested) == sorted(set(tested)) and len(tested) == 128
    assert all(len(m["straddling_objects"]) == 16 and m["n_test"] == 64 for m in loaded.manifest)
    assert {e["chosen"]["n_epochs_"] for e in loaded.folds if e["pipeline"] == "mlp"} == {2}
    # the published table repeats our fold mean beside the paper's figure, and the baselines
    published = json.loads((tmp_path / "k" / "published.json").read_text())
    assert published == res["published"] and "simulated" in published["note"]
    acc = frame.query("metric == 'accuracy' and label == ''").groupby("pipeline")["value"]
    for name, paper in (("tactile", 0.476), ("mlp", 0.534)):
        row = published["pipelines"][name]["all"]
        assert row["published"] == paper and row["ours"] == round(acc.mean()[name], 3)
        assert row["ours_std"] == round(acc.std()[name], 3)
    assert published["pipelines"]["majority"]["all"]["ours"] == pytest.approx(1 / 16, abs=1e-3)
    assert published["options"] == {"fast": True, "seed": 0, "models": ["tactile", "mlp"]}
    with pytest.raises(FileExistsError, match="results.json exists"):
        kerzel2019.run(tmp_path / "k", fast=True, models=("mlp",))


def test_bad_options_are_refused_before_any_work(tmp_path):
    from hapticlearn.reproductions import kerzel2019

    with pytest.raises(ValueError, match=r"models: unknown model\(s\) \['gru'\]"):
        kerzel2019.run(tmp_path / "x", fast=True, models=("gru",))
    with pytest.raises(ValueError, match="--data is not supported"):
        kerzel2019.run(tmp_path / "x", data="nico.h5")
    assert not (tmp_path / "x").exists()


def test_task_data_are_the_nico_arrays_with_their_trial_ids():
    from hapticlearn.reproductions._neural_data import load_nico_arrays
    from hapticlearn.reproductions.kerzel2019 import make_task

    task = make_task("tiny", random_state=1)
    data = task.load()
    loaded = load_nico_arrays("tiny", random_state=1)
    np.testing.assert_array_equal(data.X, loaded["X"])
    assert data.X.shape == (128, 8, 52) and task.data == "simulated" and not task.objects_held_out
    np.testing.assert_array_equal(data.y, data.groups)  # the class is the object
    assert list(data.classes) == sorted(set(data.groups.tolist())) and len(set(data.trial_ids.tolist())) == 128
