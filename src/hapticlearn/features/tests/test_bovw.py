"""Bag of visual words (paper 002's visual model, with SIFT / ORB / KAZE instead of SURF)."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone

pytest.importorskip("cv2")
data = pytest.importorskip("skimage.data")

from hapticlearn.features import BagOfVisualWords  # noqa: E402
from hapticlearn.features._bovw import keypoint_descriptors  # noqa: E402
from hapticlearn.preprocessing import ImageResize  # noqa: E402


@pytest.fixture(scope="module")
def images():
    """Twelve 128 x 128 grey patches of scikit-image's bundled photos (bundled, no download)."""
    sources = [data.camera(), data.astronaut(), data.coins(), data.brick(), data.gravel(), data.rocket()]
    patches = [src[:256, :256] for src in sources] + [src[-256:, -256:] for src in sources]
    return ImageResize(size=128).transform(patches)


def test_descriptor_dimensions():
    img = data.camera()[:200, :200]
    sift, kaze, orb = (keypoint_descriptors(img, d, 40) for d in ("sift", "kaze", "orb"))
    assert sift.shape[1] == 128 and kaze.shape[1] == 64 and orb.shape[1] == 256
    assert len(kaze) == 40  # KAZE finds more; our cap keeps the 40 strongest
    assert 35 <= len(sift) <= 40 and 0 < len(orb) <= 40  # OpenCV's own budgets (ties, image borders)
    assert set(np.unique(orb)) <= {0.0, 1.0}
    assert keypoint_descriptors(np.zeros((64, 64), np.uint8), "sift").shape == (0, 128)  # nothing to detect


def test_histograms_shapes_names_and_normalisation(images):
    bovw = BagOfVisualWords(n_words=12, max_keypoints=60, random_state=0).fit(images)
    out = bovw.transform(images)
    assert out.shape == (12, 12) and bovw.dictionary_.shape == (12, 128)
    np.testing.assert_allclose(out.sum(axis=1), 1.0)
    assert bovw.get_feature_names_out()[3] == "bovw_sift_word3"
    blank = bovw.transform([np.zeros((128, 128), np.uint8)])
    assert np.all(blank == 0)  # no keypoints: an empty histogram, not NaN
    l2 = clone(bovw).set_params(normalise="l2").fit(images).transform(images)
    np.testing.assert_allclose(np.linalg.norm(l2, axis=1), 1.0)


def test_seeded_and_fit_on_subset_differs(images):
    a = BagOfVisualWords(n_words=10, max_keypoints=40, random_state=1).fit(images)
    b = clone(a).fit(images)
    np.testing.assert_array_equal(a.dictionary_, b.dictionary_)
    sub = clone(a).fit(images[:6])
    assert sub.n_descriptors_fit_ < a.n_descriptors_fit_
    assert not np.allclose(np.sort(sub.dictionary_, axis=0), np.sort(a.dictionary_, axis=0))


def test_dictionary_from_a_separate_image_set(images):
    separate, target = images[:6], images[6:]
    pre = BagOfVisualWords(n_words=8, max_keypoints=40, random_state=0).fit(separate)
    bovw = BagOfVisualWords(n_words=8, max_keypoints=40, random_state=0, dictionary_images=separate).fit(target)
    np.testing.assert_array_equal(bovw.dictionary_, pre.dictionary_)
    np.testing.assert_allclose(bovw.transform(target), pre.transform(target))


@pytest.mark.parametrize("descriptor", ["orb", "kaze"])
def test_other_descriptors(images, descriptor):
    bovw = BagOfVisualWords(descriptor=descriptor, n_words=6, max_keypoints=30, random_state=0)
    out = bovw.fit_transform(images[:6])
    assert out.shape == (6, 6)
    assert bovw.dictionary_.shape[1] == {"orb": 256, "kaze": 64}[descriptor]


def test_too_few_descriptors_is_a_clear_error():
    with pytest.raises(ValueError, match="fewer than n_words=100"):
        BagOfVisualWords().fit([np.zeros((32, 32), np.uint8)])
