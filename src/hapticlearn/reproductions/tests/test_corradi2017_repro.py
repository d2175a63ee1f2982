"""The corradi2017 reproduction in fast mode on the real VT60 subset: counts, disjointness, saved Results, curve."""

from __future__ import annotations

import json
from collections import Counter

import numpy as np
import pytest

from hapticlearn.evaluation import Results
from hapticlearn.features import BagOfVisualWords, keypoint_descriptors
from hapticlearn.reproductions.corradi2017 import PUBLISHED, run


def test_precomputed_descriptors_give_the_same_words():
    rng = np.random.default_rng(0)
    images = [(rng.random((64, 64)) > 0.5).astype(np.uint8) * 255 for _ in range(4)]
    sets = [keypoint_descriptors(img) for img in images]
    mine = BagOfVisualWords(descriptor="precomputed", n_words=8, random_state=0).fit(sets)
    theirs = BagOfVisualWords(n_words=8, random_state=0).fit(images)
    np.testing.assert_array_equal(mine.transform(sets), theirs.transform(images))
    with pytest.raises(ValueError, match="item 1 has shape"):
        mine.transform([sets[0], np.zeros(128)])


@pytest.fixture(scope="module")
def fast_run(shared_datasets, tmp_path_factory):
    out = tmp_path_factory.mktemp("corradi")
    return out, run(out, data=shared_datasets / "vt60-visuotactile", fast=True, seed=0, curve=[1, 2])


@pytest.mark.realdata
@pytest.mark.parametrize(
    ("task", "n_folds", "n_test", "n_train"),
    # fast: instances 1-3 of 10 classes, 3 photos and 5 touches per object, 2 photos and 2 touches train
    [("instance", 3, 10 * 1, 10 * (2 + 2)), ("class", 3, 10 * 3, 20 * (2 + 2))],
)
def test_counts_manifest_and_disjointness(fast_run, task, n_folds, n_test, n_train):
    out, record = fast_run
    assert record["tasks"][task]["n_rows"] == 150 + 90 + 90  # touches, photos, one case per photo
    assert record["tasks"][task]["data"] == "real"
    assert ("straddle" in record["tasks"][task]["protocol"]) == (task == "instance")
    results = Results.load(out / task)
    assert len(results.manifest) == n_folds == record["tasks"][task]["n_folds"]
    for fold in results.manifest:
        assert (fold["n_test"], fold["n_train"]) == (n_test, n_train)
        assert all("+" in t for t in fold["test_trials"])  # only cases are tested
        recordings = set("+".join(fold["test_trials"]).split("+"))  # the photo and touches of every test case
        assert not recordings & set(fold["train_trials"])  # no photo or touch of a test case trains
        if task == "class":
            assert not set(fold["train_objects"]) & set(fold["test_objects"]) and not fold["straddling_objects"]
            assert len(fold["test_objects"]) == 10 and len({o.split("_")[0] for o in fold["test_objects"]}) == 10
        else:
            assert set(fold["train_objects"]) == set(fold["test_objects"]) and len(fold["test_objects"]) == 10
    frame = results.frame
    assert set(frame["data"]) == {"real"} and frame["object_overlap"].all() == (task == "instance")
    summary = results.summary(ci=False).set_index("pipeline")["mean"]
    assert abs(summary["chance"] - 0.1) < 0.1 and summary["majority"] == pytest.approx(0.1)
    assert summary["vision"] > 0.2 and summary["blotted/vision"] <= summary["vision"]
    assert {"touch/1", "touch/3", "product_loo/3", "blotted/concatenation/1"} <= set(summary.index)


@pytest.mark.realdata
def test_record_published_and_refusal(fast_run, shared_datasets):
    out, record = fast_run
    on_disk = json.loads((out / "results.json").read_text())
    assert on_disk["reproduction"] == "corradi2017" and PUBLISHED["vision"] == {"": 0.86}
    assert on_disk["published"]["pipelines"]["vision"]["all"]["published"] == 0.86
    assert set(on_disk["summary"]) == {"instance", "class"}
    low, high = on_disk["summary"]["class"]["vision"]["ci95"]
    assert low <= on_disk["summary"]["class"]["vision"]["mean"] <= high
    with pytest.raises(FileExistsError):
        run(out, data=shared_datasets / "vt60-visuotactile", fast=True)


def _object(trial_id: str) -> str:
    """The object of a VT60 recording id: ``<object>/<view>`` (photo) or ``<object>_touchNNN`` (touch)."""
    return trial_id.split("/")[0] if "/" in trial_id else trial_id.rsplit("_touch", 1)[0]


@pytest.mark.realdata
def test_learning_curve_one_results_per_budget(fast_run, shared_datasets, tmp_path):
    out, record = fast_run
    curve = json.loads((out / "results.json").read_text())["curve"]
    assert set(curve["points"]) == {"1", "2"} and "Fig. 8" in curve["source"]
    assert sorted(p.name for p in (out / "curve").iterdir()) == ["1", "2"]
    for b in (1, 2):
        results = Results.load(out / "curve" / str(b))
        assert results.record["task"]["data"] == "real" and len(results.manifest) == 3  # fast: 3 instance sets
        for fold in results.manifest:
            photos = Counter(_object(t) for t in fold["train_trials"] if "/" in t)
            touches = Counter(_object(t) for t in fold["train_trials"] if "/" not in t)
            assert set(photos) == set(touches) == set(fold["train_objects"]) and len(photos) == 10
            assert set(photos.values()) == set(touches.values()) == {b}  # b photos and b touches per object
            assert fold["n_test"] == 10 * (3 - b)  # every photo left of 3 per object is a test case
        summary = results.summary(ci=False).set_index("pipeline")["mean"]
        assert {"chance", "majority", "vision", "touch/1", "product/1", "blotted/average/1"} <= set(summary.index)
        assert summary["majority"] == pytest.approx(0.1) and 0 <= summary["chance"] <= 0.4
        point = curve["points"][str(b)]
        assert point["folder"] == f"curve/{b}" and point["majority"] == pytest.approx(0.1)
        assert point["chance"] == pytest.approx(summary["chance"], abs=1e-3)
        for name, row in point["pipelines"].items():
            assert 0 <= row["mean"] <= 1 and row["mean"] == pytest.approx(summary[name], abs=1e-3)
            low, high = row["ci95"]
            assert 0 <= low <= row["mean"] <= high <= 1
            assert row["train_per_object"] == (b if name.endswith(("vision", "touch/1")) else 2 * b)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        assert curve["figure"] is None
    else:
        assert curve["figure"] == "learning_curve.png" and (out / "learning_curve.png").stat().st_size > 0
    with pytest.raises(ValueError, match=r"curve budgets must be in \[1, 2\]"):  # fast: 3 photos per object
        run(tmp_path / "bad", data=shared_datasets / "vt60-visuotactile", fast=True, curve=[1, 3])
