"""TouchDisc: calibration frame subtracted, dome square cropped, resized (paper 002's touch preprocessing)."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn.preprocessing import TouchDisc


def _image() -> np.ndarray:
    return np.arange(36.0).reshape(6, 6)


def test_golden_values_with_baseline_and_crop():
    baseline = np.full((6, 6), 2.0)
    out = TouchDisc(baseline=baseline, crop=((2, 6), (0, 4)), size=2).fit_transform([_image()])
    # rows 2..5, columns 0..3, minus 2, averaged over 2 x 2 blocks
    np.testing.assert_allclose(out, [[[15.5 - 2, 17.5 - 2], [27.5 - 2, 29.5 - 2]]])


def test_default_is_the_centred_square_and_rgb_is_averaged():
    img = np.zeros((4, 6, 3))
    img[:, 1:5] = [3.0, 6.0, 9.0]  # the centred 4 x 4 square, channel mean 6
    out = TouchDisc(size=4).transform(img[None])
    assert out.shape == (1, 4, 4) and out.dtype == np.float64
    np.testing.assert_allclose(out, 6.0)


def test_negative_differences_are_kept():
    out = TouchDisc(baseline=np.full((6, 6), 100.0), size=3).transform([_image()])
    assert out.max() < 0 and np.isclose(out.mean(), _image().mean() - 100.0)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"baseline": np.zeros((5, 5))}, "baseline has shape"),
        ({"crop": ((0, 7), (0, 3))}, "does not fit"),
        ({"crop": (1, 2)}, "crop must be"),
    ],
)
def test_bad_input_names_the_field(kwargs, match):
    with pytest.raises(ValueError, match=match):
        TouchDisc(**kwargs).transform([_image()])
