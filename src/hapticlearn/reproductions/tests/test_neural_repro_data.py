"""Data preparation of the neural reproductions: haptic images of paper 001, visual-tactile pairs of paper 000."""

import numpy as np
import pytest

from hapticlearn import TrialSet
from hapticlearn.preprocessing import HapticImage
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


def test_finger_images_stack_both_biotacs_as_instances(phac_trials):
    from hapticlearn.reproductions.haptic_images import finger_images, make_image_preprocessing

    trials = phac_trials[0]
    train = trials[np.arange(len(trials)) % 3 != 0]
    prepared = make_image_preprocessing().fit(train).transform(trials)
    X = finger_images(prepared, "32x32")
    assert X.shape == (2 * len(trials), 32, 32) and X.dtype == np.float32 and np.isfinite(X).all()
    for half, finger in enumerate(("biotac0", "biotac1")):
        expected = HapticImage(layout="32x32", finger=finger).fit_transform(prepared)
        np.testing.assert_allclose(X[half * len(trials) : (half + 1) * len(trials)], expected, rtol=1e-6)
    # the two fingers are different instances, not copies
    assert not np.allclose(X[: len(trials)], X[len(trials) :])
    assert finger_images(prepared, "pac_4x32").shape == (2 * len(trials), 4, 32)


def test_split_images_keep_images_targets_and_objects_aligned(phac_trials):
    from hapticlearn.reproductions.haptic_images import _split_images

    trials, Y, _ = phac_trials
    groups = np.asarray(trials.groups)
    test = np.flatnonzero(np.isin(groups, np.unique(groups)[:3]))
    train = np.setdiff1d(np.arange(len(trials)), test)
    data = _split_images(trials, Y, train, test, augment=True)("32x32")
    row_of = {g: Y[np.flatnonzero(groups == g)[0]] for g in np.unique(groups)}
    for side, rows in (("train", train), ("test", test)):
        X, Y_side, g_side = data[side]
        assert len(X) == len(Y_side) == len(g_side) == 2 * 5 * len(rows)  # 2 BioTacs x 5 copies
        np.testing.assert_array_equal(Y_side, np.stack([row_of[g] for g in g_side]))  # targets follow the object
        half = len(X) // 2
        np.testing.assert_array_equal(g_side[:half], g_side[half:])  # BioTac 1 repeats BioTac 0's order
        assert set(g_side) == set(groups[rows])
    # the images of one trial's five copies differ (different offsets) but stay close
    X_train = data["train"][0]
    assert not np.allclose(X_train[0], X_train[1])


def test_reproduction_fits_its_preprocessing_on_training_objects_only(tmp_path, monkeypatch):
    from hapticlearn.reproductions import haptic_images

    fitted_on = []
    real = haptic_images.make_image_preprocessing

    def spy():
        pipeline = real()
        fit = pipeline.fit

        def recording_fit(X, y=None):
            fitted_on.append(set(X.groups))
            return fit(X)

        pipeline.fit = recording_fit
        return pipeline

    monkeypatch.setattr(haptic_images, "make_image_preprocessing", spy)
    res = haptic_images.run(tmp_path / "h", fast=True, layouts=("8x32", "PDCs (4x32)"), n_splits=2)
    folds = res["split_manifest"]
    assert len(folds) == 2 and len(fitted_on) == 2  # refitted once per split, not per layout
    for fold, objects in zip(folds, fitted_on):
        assert objects == set(fold["train_objects"]) and not objects & set(fold["test_objects"])
    row = res["results"]["PDCs (4x32)"]
    assert len(row["per_split"]) == 2
    for head in ("hardness", "category"):
        values = [s["weighted_f1"][head] for s in row["per_split"]]
        assert row["weighted_f1"][head] == pytest.approx(np.mean(values), abs=0.051)
        assert row["weighted_f1_std"][head] == pytest.approx(np.std(values), abs=0.051)
    with pytest.raises(ValueError, match="n_splits"):
        haptic_images.run(tmp_path / "h3", fast=True, n_splits=0)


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


def test_cli_passes_a_reproductions_own_options(tmp_path):
    import json

    from typer.testing import CliRunner

    from hapticlearn.cli import app

    runner = CliRunner()
    out = tmp_path / "h"
    args = ["reproduce", "haptic-images", "--fast", "--out", str(out), "-O", "layouts=[8x32]", "-O", "augment=false"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    res = json.loads((out / "results.json").read_text())
    assert res["config"]["layouts"] == ["8x32"] and res["config"]["augment"] is False
    (fold,) = res["split_manifest"]
    (split,) = res["results"]["8x32"]["per_split"]
    assert split["n_train_images"] == 2 * fold["n_train"] and split["n_test_images"] == 2 * fold["n_test"]
    bad = runner.invoke(app, ["reproduce", "haptic-images", "--fast", "--out", str(tmp_path / "x"), "-O", "epochs=3"])
    assert bad.exit_code == 1 and "has no such option" in bad.output and "n_splits" in bad.output
    for option, message in [
        ("augment", "KEY=VALUE"),
        ("augment=flase", "augment expects bool, got 'flase'"),
        ("n_splits=2.5", "n_splits expects int"),
    ]:
        bad = runner.invoke(app, ["reproduce", "haptic-images", "--fast", "--out", str(tmp_path / "x"), "-O", option])
        assert bad.exit_code == 1 and message in bad.output, (option, bad.output)
    assert not (tmp_path / "x").exists()  # refused before any work
    listing = runner.invoke(app, ["reproduce", "--list"])
    assert "-O n_splits=...  (default 1)" in listing.output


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
