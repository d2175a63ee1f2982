"""Data preparation of the neural reproductions: instances of paper 001, visual-tactile pairs of paper 000."""

import numpy as np
import pytest

from hapticlearn import TrialSet
from hapticlearn.sim import simulate

pytest.importorskip("torch")


@pytest.fixture(scope="module")
def phac_trials():
    from hapticlearn.reproductions.haptic_images import load_trials

    return load_trials("tiny", random_state=0)


def test_load_trials_drops_stone_and_glass_and_gives_zero_based_targets(phac_trials):
    from hapticlearn.reproductions.haptic_images import HEAD_CLASSES, HEADS

    trials, Y, categories = phac_trials
    assert not set(categories) & {"stone", "glass"} and len(categories) <= HEAD_CLASSES["category"]
    assert Y.shape == (len(trials), len(HEADS))
    for j, head in enumerate(HEADS):
        assert 0 <= Y[:, j].min() and Y[:, j].max() < HEAD_CLASSES[head]
    table = trials.objects.loc[trials.groups]
    np.testing.assert_array_equal(Y[:, 0], table["hardness"].to_numpy(int) - 1)
    assert [categories[k] for k in Y[:, -1]] == table["category"].tolist()


def test_instances_are_each_biotac_at_each_offset_copy_major(phac_trials):
    from hapticlearn.preprocessing import subsample_augment
    from hapticlearn.reproductions.haptic_images import HapticImageInstances

    trials = phac_trials[0][:4]
    instances = HapticImageInstances(None)._instances(trials)
    n = len(trials)
    assert len(instances) == 10 * n
    for copy, (finger, offset) in enumerate((f, o) for f in ("biotac0", "biotac1") for o in range(5)):
        block = instances[np.arange(copy * n, (copy + 1) * n)]
        assert list(block.trial_ids) == [f"{t}#{offset}/{finger}" for t in trials.trial_ids]
        assert list(block.groups) == list(trials.groups)
        expected = subsample_augment(trials, factor=5, offsets=[offset])[0]
        for mine, theirs in zip(block, expected):
            assert set(mine.signals["squeeze"]) == {"biotac0", "biotac0_pac"}  # one finger, under one name
            for ep, modality in (("squeeze", ""), ("hold", "_pac")):
                np.testing.assert_array_equal(
                    mine.signal(ep, f"biotac0{modality}").data, theirs.signal(ep, f"{finger}{modality}").data
                )
    first, second = (instances[i].signal("squeeze", "biotac0").data for i in (0, n))
    assert first.shape == second.shape and not np.allclose(first, second)  # offsets 0 and 1 differ
    with pytest.raises(TypeError, match="needs a TrialSet of BioTac trials, got ndarray"):
        HapticImageInstances(None).fit(np.zeros((2, 3, 4)), np.zeros(2))
    assert list(HapticImageInstances(None, augment=False)._instances(trials).trial_ids) == [
        f"{t}#0/{finger}" for finger in ("biotac0", "biotac1") for t in trials.trial_ids
    ]


def test_split_covers_every_category_and_reads_it_from_the_trials(phac_trials):
    from hapticlearn.reproductions.haptic_images import CategoryCoveringSplit

    trials, Y, _ = phac_trials
    groups = np.asarray(trials.groups)
    splitter = CategoryCoveringSplit(test_size=0.3, n_repeats=3, random_state=0)
    folds = list(splitter.split(trials, None, groups))
    objects_of = {c: set(groups[Y[:, -1] == c]) for c in set(Y[:, -1])}
    shared = {c for c, objects in objects_of.items() if len(objects) >= 2}
    assert len(folds) == 3 and len(shared) >= 2
    assert set(splitter.uncovered_categories_) == {
        str(trials.objects.loc[o, "category"]) for c in set(objects_of) - shared for o in objects_of[c]
    }
    for train, test in folds:
        assert not set(groups[train]) & set(groups[test])
        assert set(Y[train, -1]) == set(Y[:, -1]) and set(Y[test, -1]) == shared  # categories of 2+ objects: both sides
    assert len({tuple(test) for _, test in folds}) == 3  # three different draws


def test_mmm_pairs_leave_out_touches_without_a_photo():
    from hapticlearn.reproductions._neural_data import _pairs

    trials = simulate("phac", size="tiny", random_state=0)  # 3 touches and 8 photos per object
    first = trials.groups[0]
    photos = {g: dict(sorted(v.items())[: 2 if g == first else 8]) for g, v in trials.object_images.items()}
    reduced = TrialSet(list(trials), objects=trials.objects, multilabels=trials.multilabels, object_images=photos)
    paired = _pairs(reduced)
    counts = dict(zip(*np.unique(paired.groups, return_counts=True)))
    assert counts.pop(first) == 2  # two photos: the third touch has no partner
    assert set(counts.values()) == {3} and len(paired) == len(trials) - 1
    assert _pairs(trials) is trials  # nothing to leave out


def test_mmm_pairs_touch_k_with_photo_k():
    from hapticlearn.reproductions._neural_data import _photo_names, load_mmm_pairs

    data = load_mmm_pairs("vhac", "tiny", image_size=32, random_state=0)
    trials, groups = data["trials"], data["groups"]
    first = np.flatnonzero(groups == groups[0])
    views = trials.object_images[groups[0]]
    for k, i in enumerate(first):  # the k-th touch of the object meets its k-th photo, sub-sampled 64 -> 32
        photo = np.asarray(views[_photo_names(views)[k]], dtype=np.float32)[::2, ::2] / 255.0
        np.testing.assert_allclose(data["image"][i], photo.transpose(2, 0, 1))
    assert _photo_names({"view10": 0, "view2": 0, "view1": 0}) == ["view1", "view2", "view10"]
    with pytest.raises(ValueError, match="image_size=24 must divide"):
        load_mmm_pairs("vhac", "tiny", image_size=24)


def test_mmm_tactile_input_uses_paper_001_processing_fitted_on_the_given_rows():
    from hapticlearn.reproductions._neural_data import load_mmm_pairs, mmm_tactile

    data = load_mmm_pairs("phac2", "tiny", random_state=0)
    trials, train = data["trials"], np.arange(0, len(data["Y"]), 2)
    X = mmm_tactile(trials, "phac2", fit_rows=train)
    assert X.shape == (len(trials), 32, 150) and X.dtype == np.float32 and np.isfinite(X).all()
    assert not np.allclose(X, mmm_tactile(trials, "phac2"))  # the fit rows shape the electrode components
    vhac = load_mmm_pairs("vhac", "tiny", random_state=0)
    assert mmm_tactile(vhac["trials"], "vhac").shape == (len(vhac["Y"]), 4, 300)
    assert data["image"].shape[1:] == (3, 32, 32) and data["Y"].shape[0] == len(trials)
