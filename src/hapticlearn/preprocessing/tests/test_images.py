"""Image preprocessing: input contract, greyscale, resize, crops, augmentation (paper 000), blotting (paper 002)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.pipeline import make_pipeline

from hapticlearn import Signal, Trial, TrialSet
from hapticlearn.preprocessing import (
    Blot,
    CentreCrop,
    Greyscale,
    ImageAugmentation,
    ImageResize,
    blot_mask,
    collect_images,
    image_keys,
)


def _rgb(n=3, h=40, w=50, seed=0):
    return np.random.default_rng(seed).integers(0, 256, (n, h, w, 3), dtype=np.uint8)


def _image_trialset():
    rng = np.random.default_rng(1)
    sig = Signal(np.zeros((1, 5)), 100.0, ["x"])
    trials = [
        Trial(
            {"tap": {"biotac0": sig}},
            trial_id=f"t{i}",
            object_id=f"o{i % 2}",
            images={"tactile": rng.integers(0, 256, (20, 24), dtype=np.uint8)},
        )
        for i in range(4)
    ]
    photos = {
        "o0": {"front": _rgb(1, 10, 12, 2)[0], "side": _rgb(1, 10, 12, 3)[0]},
        "o1": {"front": _rgb(1, 10, 12, 4)[0]},
    }
    return TrialSet(trials, objects=pd.DataFrame({"category": ["a", "b"]}, index=["o0", "o1"]), object_images=photos)


# -- input contract -------------------------------------------------------------------------
def test_collect_images_from_trialset_trial_and_object_images():
    ts = _image_trialset()
    tactile = collect_images(ts, "tactile")
    assert len(tactile) == 4 and np.array_equal(tactile[2], ts[2].image("tactile"))
    front = collect_images(ts, "object:front")
    assert len(front) == 2 and np.array_equal(front[1], ts.object_image("o1", "front"))
    assert image_keys(ts, "object:*") == [("o0", "front"), ("o0", "side"), ("o1", "front")]
    assert image_keys(ts, "tactile")[0] == ("t0", "tactile")


def test_collect_images_errors_name_the_problem():
    ts = _image_trialset()
    with pytest.raises(ValueError, match="no image name"):
        collect_images(ts)
    with pytest.raises(KeyError, match="trial 't0' has no image 'camera'"):
        collect_images(ts, "camera")
    with pytest.raises(ValueError, match="no object has that image"):
        collect_images(ts, "object:top")
    with pytest.raises(ValueError, match="image 1"):
        collect_images([np.zeros((4, 4)), np.zeros((4, 4, 5))])
    with pytest.raises(ValueError, match="expects an array"):
        collect_images(np.zeros((4, 4)))


def test_transformers_accept_trialsets():
    ts = _image_trialset()
    out = ImageResize(size=8, image="tactile").fit_transform(ts)
    assert out.shape == (4, 8, 8) and out.dtype == np.uint8
    grey = Greyscale(image="object:*").fit_transform(ts)
    assert grey.shape == (3, 10, 12)


# -- greyscale, resize, crop ----------------------------------------------------------------
def test_greyscale_uses_bt601_weights():
    img = np.zeros((1, 1, 3, 3), dtype=np.float32)
    img[0, 0, 0, 0] = img[0, 0, 1, 1] = img[0, 0, 2, 2] = 1.0
    np.testing.assert_allclose(Greyscale().transform(img)[0, 0], [0.299, 0.587, 0.114], rtol=1e-6)
    grey = np.arange(12, dtype=np.uint8).reshape(1, 3, 4)
    assert np.array_equal(Greyscale().transform(grey), grey)


def test_resize_shapes_and_constant_images_stay_constant():
    images = [np.full((30, 40, 3), 77, np.uint8), np.full((50, 20, 3), 77, np.uint8)]
    out = ImageResize(size=(12, 16)).transform(images)
    assert out.shape == (2, 12, 16, 3) and (out == 77).all()
    assert ImageResize(size=64).transform(images).shape == (2, 64, 64, 3)


def test_centre_crop_takes_the_middle():
    img = np.arange(36, dtype=np.float32).reshape(1, 6, 6)
    out = CentreCrop(size=2).transform(img)
    np.testing.assert_array_equal(out[0], [[14, 15], [20, 21]])
    assert CentreCrop(size=224, resize=300).transform(_rgb(1, 120, 90)).shape == (1, 224, 224, 3)
    with pytest.raises(ValueError, match="cannot crop"):
        CentreCrop(size=10).transform(img)


# -- augmentation (paper 000) ---------------------------------------------------------------
def test_augmentation_paper_defaults_and_test_time_view():
    images = _rgb(4, 120, 160)
    aug = ImageAugmentation(random_state=0)
    train = aug.fit_transform(images)
    assert train.shape == (4, 224, 224, 3) and train.dtype == np.uint8
    test = aug.transform(images)
    expected = CentreCrop(size=224, resize=300).transform(images)
    assert np.array_equal(test, expected)  # deterministic resize 300 + centre crop 224 at test time
    assert np.array_equal(aug.transform(images), test)


def test_augmentation_is_seeded_and_random_across_seeds():
    images = _rgb(5, 60, 60)
    a = ImageAugmentation(resize=40, crop=32, random_state=3)
    first = a.fit_transform(images)
    assert np.array_equal(first, clone(a).fit_transform(images))
    other = ImageAugmentation(resize=40, crop=32, random_state=4).fit_transform(images)
    assert not np.array_equal(first, other)


def test_augmentation_factors_stay_in_range():
    # brightness only, constant grey image, no crop/flip effects: output/input must lie in [0.7, 1.3]
    images = np.full((50, 8, 8), 0.5, dtype=np.float32)
    aug = ImageAugmentation(contrast=(1, 1), saturation=(1, 1), resize=None, crop=8, flip=0.0, random_state=0)
    ratios = aug.fit_transform(images)[:, 0, 0] / 0.5
    assert ratios.min() >= 0.7 - 1e-6 and ratios.max() <= 1.3 + 1e-6
    assert ratios.max() - ratios.min() > 0.3  # factors really vary
    # saturation 0 turns colour into its grey level; contrast 0 into the mean grey
    colour = _rgb(1, 8, 8).astype(np.float32) / 255
    desat = ImageAugmentation(brightness=(1, 1), contrast=(1, 1), saturation=(0, 0), resize=None, crop=8, flip=0)
    grey = desat.fit_transform(colour)[0]
    np.testing.assert_allclose(grey[..., 0], grey[..., 2], atol=1e-6)


def test_augmentation_flip_probability_one_mirrors():
    img = np.arange(16, dtype=np.float32).reshape(1, 4, 4) / 16
    aug = ImageAugmentation(brightness=(1, 1), contrast=(1, 1), saturation=(1, 1), resize=None, crop=4, flip=1.0)
    np.testing.assert_allclose(aug.fit_transform(img)[0], img[0, :, ::-1])


def test_augmentation_only_on_training_data_in_a_pipeline():
    images = _rgb(3, 50, 50)
    pipe = make_pipeline(ImageAugmentation(resize=40, crop=32, random_state=0), Greyscale())
    train_out = pipe.fit_transform(images)
    test_out = pipe.transform(images)
    assert train_out.shape == test_out.shape == (3, 32, 32)
    assert np.array_equal(test_out, Greyscale().transform(CentreCrop(size=32, resize=40).transform(images)))
    assert not np.array_equal(train_out, test_out)


# -- blotting (paper 002) -------------------------------------------------------------------
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), h=st.integers(40, 160), w=st.integers(40, 160))
def test_blot_covers_twenty_percent(seed, h, w):
    mask = blot_mask((h, w), coverage=0.2, rng=seed)
    assert abs(mask.mean() - 0.2) <= 0.02


def test_blot_is_black_seeded_and_differs_between_images():
    images = np.full((3, 100, 120, 3), 200, dtype=np.uint8)
    out = Blot(random_state=7).transform(images)
    for img in out:
        black = (img == 0).all(axis=-1)
        assert abs(black.mean() - 0.2) <= 0.02
        assert ((img == 0) | (img == 200)).all()
    assert np.array_equal(out, Blot(random_state=7).transform(images))  # identical by seed
    assert not np.array_equal(out[0], out[1])  # each image its own blots
    assert not np.array_equal(out, Blot(random_state=8).transform(images))
    assert (images == 200).all()  # input untouched


def test_blot_number_of_circles_is_respected():
    # one circle of 5 % of the image: a single connected black region
    from scipy import ndimage

    mask = blot_mask((200, 200), coverage=0.05, n_circles=(1, 1), rng=0)
    assert ndimage.label(mask)[1] == 1
    with pytest.raises(ValueError, match="n_circles"):
        Blot(n_circles=(0, 2)).transform(np.ones((1, 10, 10)))


@pytest.mark.parametrize(
    "estimator, bad",
    [
        (Greyscale(), {"image": 3}),
        (ImageResize(size=(8, 8)), {"interpolation": "bicubic"}),
        (CentreCrop(size=4), {"size": 0}),
        (ImageAugmentation(random_state=0), {"flip": 1.5}),
        (Blot(random_state=0), {"coverage": 1.0}),
    ],
)
def test_estimator_contract(estimator, bad):
    from sklearn.utils._param_validation import InvalidParameterError

    twin = clone(estimator)
    assert twin.get_params() == estimator.get_params()
    with pytest.raises(InvalidParameterError):
        clone(estimator).set_params(**bad).fit(np.zeros((2, 8, 8), np.uint8))
