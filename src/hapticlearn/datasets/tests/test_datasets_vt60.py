"""vt60-visuotactile: counts, file-name parsing and lazy images, against its PROVENANCE."""

from __future__ import annotations

import pickle

import numpy as np
import pandas as pd
import pytest

from hapticlearn import TrialSet
from hapticlearn.datasets import LazyImage, load_vt60, load_vt60_baseline

pytestmark = pytest.mark.realdata

CLASSES = ["stapler", "bottleempty", "ball", "softtoy", "shoe", "box", "mug", "bottlefull", "bowl", "can"]
TOUCHES = [1, 12, 23, 34, 45, 56, 67, 78, 89, 100, 111]
VIEWS = [f"view{v:02d}" for v in (1, 5, 9, 13, 17, 21, 25, 29, 33, 37)]


@pytest.fixture(scope="module")
def vt60(shared_datasets) -> TrialSet:
    return load_vt60(shared_datasets)


def test_counts_per_class_and_instance(vt60):
    assert len(vt60) == 660 and vt60.n_objects == 60
    objects = vt60.objects
    assert list(dict.fromkeys(objects["category"])) == CLASSES
    assert list(objects["class_id"].drop_duplicates()) == list(range(1, 11))
    per_object = pd.Series(vt60.groups).value_counts()
    assert per_object.eq(11).all() and len(per_object) == 60
    categories = objects.loc[vt60.groups, "category"]
    assert categories.value_counts().eq(66).all()  # e.g. 66 ball touches (6 instances x 11)
    assert (categories == "ball").sum() == 66
    assert objects.groupby("category")["instance"].apply(sorted).map(lambda v: v == [1, 2, 3, 4, 5, 6]).all()
    assert sum(len(v) for v in vt60.object_images.values()) == 600
    assert all(list(v) == VIEWS for v in vt60.object_images.values())
    meta = vt60.metadata
    assert meta.groupby("object_id")["touch"].apply(list).map(lambda v: v == TOUCHES).all()
    assert meta["reserved_by_source"].sum() == 180
    assert objects["name"].nunique() == 54


def test_names_parsed_from_files(vt60):
    meta = vt60.metadata.set_index("trial_id")
    first = meta.loc["stapler_01_touch001"]
    assert (first.probe_x, first.probe_y, first.probe_z) == (40026, 2782, 25936)
    assert vt60.objects.loc["stapler_01", "name"] == "greyred"
    assert vt60.objects.loc["can_06", "name"] == "smallham" and vt60.objects.loc["can_06", "class_id"] == 10
    assert vt60.objects.loc["box_04", "name"] == "manfrotto"
    box = meta.loc["box_04_touch045"]
    assert (box.probe_x, box.probe_y, box.probe_z) == (54286, 910, 23379)
    assert meta["probe_x"].agg(["min", "max"]).tolist() == [32613, 55227]
    assert meta["probe_y"].agg(["min", "max"]).tolist() == [-28893, 26098]
    assert meta["probe_z"].agg(["min", "max"]).tolist() == [5291, 35556]
    assert meta["probe_z"].idxmin() == "bottleempty_06_touch001"


def test_images_are_lazy_and_decode_to_the_documented_pixels(vt60):
    t = vt60["trial_id == 'stapler_01_touch001'"][0]
    lazy = t.images["tactile"]
    assert isinstance(lazy, LazyImage) and lazy.shape == (480, 640) and lazy.dtype == np.uint8
    assert t.image("tactile").mean() == pytest.approx(185.1130, abs=1e-2)
    can = vt60["trial_id == 'can_06_touch111'"][0]
    assert can.image("tactile").mean() == pytest.approx(188.0401, abs=1e-2)
    photo = vt60.object_images["stapler_01"]["view01"]
    assert isinstance(photo, LazyImage) and photo.shape == (300, 300, 3)
    assert vt60.object_image("stapler_01", "view01").mean() == pytest.approx(106.8210, abs=1e-2)
    ball = vt60.object_image("ball_01", "view01").reshape(-1, 3).mean(axis=0)
    np.testing.assert_allclose(ball, [172.642, 94.550, 49.292], atol=1e-2)
    assert pickle.loads(pickle.dumps(lazy)) == lazy


def test_lazy_image_checks_what_it_decodes(vt60, tmp_path):
    path = vt60[0].images["tactile"].path
    assert LazyImage(path).shape == (480, 640)  # from the header
    wrong = LazyImage(path, (300, 300, 3))
    with pytest.raises(ValueError, match="decoded image has shape"):
        wrong.load()


def test_baseline_frame(shared_datasets):
    frame = load_vt60_baseline(shared_datasets)
    assert frame.shape == (480, 640) and frame.dtype == np.uint8
    assert frame.mean() == pytest.approx(182.3013, abs=1e-2)
    assert frame[:, 560:].mean() == pytest.approx(254.8109, abs=1e-2)


def test_photos_pair_with_touches_only_through_the_object(vt60):
    pairs = vt60.sample_pairs(3, random_state=0)
    assert len(pairs) == 600
    for obj, trials in zip(pairs["object_id"][:20], pairs["trials"][:20]):
        assert set(vt60.groups[list(trials)]) == {obj}
    y, classes = vt60.labels("category")
    assert len(classes) == 10 and len(y) == 660
