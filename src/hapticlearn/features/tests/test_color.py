"""Colour histograms."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from sklearn.base import clone

from hapticlearn import Trial, TrialSet
from hapticlearn.features import ColourHistogram
from hapticlearn.features._color import rgb_to_hsv


def _halves():
    img = np.zeros((4, 6, 3), dtype=np.uint8)
    img[:, :3, 0] = 255  # left half red
    img[:, 3:, 2] = 255  # right half blue
    return img


def test_golden_marginal_and_joint_histograms():
    h = ColourHistogram(n_bins=2).fit(np.stack([_halves()]))
    np.testing.assert_allclose(h.transform([_halves()])[0], [0.5, 0.5, 1.0, 0.0, 0.5, 0.5])
    names = h.get_feature_names_out()
    assert list(names[:3]) == ["rgb_r_bin0", "rgb_r_bin1", "rgb_g_bin0"] and len(names) == 6
    joint = ColourHistogram(n_bins=2, joint=True).fit_transform([_halves()])[0]
    expected = np.zeros(8)
    expected[0b100] = 0.5  # (r=1, g=0, b=0)
    expected[0b001] = 0.5  # (r=0, g=0, b=1)
    np.testing.assert_allclose(joint, expected)


def test_hsv_matches_skimage_and_known_hues():
    skcolor = pytest.importorskip("skimage.color")
    rgb = np.random.default_rng(0).random((20, 30, 3)).astype(np.float32)
    np.testing.assert_allclose(rgb_to_hsv(rgb), skcolor.rgb2hsv(rgb), atol=1e-5)
    primaries = np.eye(3, dtype=np.float32)[None]
    np.testing.assert_allclose(rgb_to_hsv(primaries)[0, :, 0], [0, 1 / 3, 2 / 3], atol=1e-6)
    hist = ColourHistogram(n_bins=3, colour_space="hsv").fit_transform(primaries[None])[0]
    np.testing.assert_allclose(hist[:3], [1 / 3, 1 / 3, 1 / 3])  # one pixel per hue third


def test_histograms_sum_to_one_and_ignore_image_size():
    rng = np.random.default_rng(1)
    img = rng.integers(0, 256, (16, 20, 3), dtype=np.uint8)
    big = img.repeat(3, axis=0).repeat(3, axis=1)  # nearest-neighbour 3x upscale
    h = ColourHistogram(n_bins=8).fit([img])
    a, b = h.transform([img, big])
    np.testing.assert_allclose(a, b)
    np.testing.assert_allclose(a.reshape(3, 8).sum(axis=1), 1.0)


def test_grey_images_and_layout_checks():
    grey = np.linspace(0, 1, 16, dtype=np.float32).reshape(1, 4, 4)
    h = ColourHistogram(n_bins=4).fit(grey)
    assert list(h.get_feature_names_out()) == [f"grey_grey_bin{i}" for i in range(4)]
    np.testing.assert_allclose(h.transform(grey)[0], [0.25, 0.25, 0.25, 0.25])
    with pytest.raises(ValueError, match="fit saw grey"):
        h.transform([_halves()])
    with pytest.raises(Exception, match="not fitted"):
        clone(h).transform(grey)


def test_object_images_of_a_trialset():
    trials = [Trial({}, trial_id=f"t{i}", object_id=f"o{i}") for i in range(2)]
    photos = {"o0": {"front": _halves()}, "o1": {"front": np.full((4, 6, 3), 255, np.uint8)}}
    ts = TrialSet(
        trials, objects=pd.DataFrame({"colour": ["mixed", "white"]}, index=["o0", "o1"]), object_images=photos
    )
    out = ColourHistogram(n_bins=2, image="object:front").fit_transform(ts)
    np.testing.assert_allclose(out[1], [0, 1, 0, 1, 0, 1])
