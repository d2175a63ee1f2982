"""Bag of visual words: local keypoint descriptors quantised by a k-means dictionary (the visual model of paper 002)."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.cluster import KMeans
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ..preprocessing._image_input import collect_images, to_uint8
from ..preprocessing._images import _cv2, rgb_to_grey
from ..utils._parallel import run_batches

__all__ = ["BagOfVisualWords", "keypoint_descriptors", "word_histograms"]


def keypoint_descriptors(img: np.ndarray, descriptor: str = "sift", max_keypoints: int = 500) -> np.ndarray:
    """Local descriptors of one image as float rows: SIFT (128), KAZE (64) or ORB (256 bits as 0/1).

    ORB's binary descriptors are unpacked to bits, so the squared Euclidean distance k-means uses
    is their Hamming distance. At most ``max_keypoints`` keypoints, the strongest first.
    """
    cv2 = _cv2()
    grey = to_uint8(rgb_to_grey(img))
    if descriptor == "sift":
        detector = cv2.SIFT_create(nfeatures=max_keypoints)
    elif descriptor == "orb":
        detector = cv2.ORB_create(nfeatures=max_keypoints)
    elif descriptor == "kaze":
        detector = cv2.KAZE_create()
    else:
        raise ValueError(f"descriptor must be 'sift', 'orb' or 'kaze', got {descriptor!r}")
    keypoints, desc = detector.detectAndCompute(grey, None)
    dim = {"sift": 128, "kaze": 64, "orb": 256}[descriptor]
    if desc is None or not len(keypoints):
        return np.empty((0, dim), dtype=np.float32)
    if len(keypoints) > max_keypoints:  # KAZE has no keypoint budget of its own
        keep = np.argsort([-k.response for k in keypoints], kind="stable")[:max_keypoints]
        desc = desc[keep]
    if descriptor == "orb":
        return np.unpackbits(desc, axis=1).astype(np.float32)
    return desc.astype(np.float32)


def word_histograms(kmeans, descriptors, *, normalise: str | None = "l1") -> np.ndarray:
    """Histogram of visual words per image, ``(n_images, n_words)``, from per-image descriptor arrays.

    An image without descriptors gets an all-zero row; ``normalise`` is ``"l1"``, ``"l2"`` or ``None``.
    """
    n_words = kmeans.n_clusters
    out = np.zeros((len(descriptors), n_words))
    for i, desc in enumerate(descriptors):
        if not len(desc):
            continue
        counts = np.bincount(kmeans.predict(desc), minlength=n_words).astype(float)
        if normalise == "l1":
            counts /= counts.sum()
        elif normalise == "l2":
            counts /= np.linalg.norm(counts)
        out[i] = counts
    return out


#: Images per parallel task of keypoint extraction.
_BATCH = 16


def _descriptor_batch(images, descriptor: str, max_keypoints: int) -> list[np.ndarray]:
    return [keypoint_descriptors(img, descriptor, max_keypoints) for img in images]


class BagOfVisualWords(TransformerMixin, BaseEstimator):
    """Histogram of visual words: keypoint descriptors assigned to the nearest of ``n_words`` k-means centres.

    Parameters
    ----------
    descriptor : {"sift", "orb", "kaze", "precomputed"}, default="sift"
        Local descriptor (OpenCV). Paper 002 uses SURF, which is patented and absent from the free
        OpenCV build; SIFT is the closest free choice. ``"precomputed"``: every input is already one
        image's ``(n_keypoints, dim)`` descriptor array (:func:`keypoint_descriptors`, computed once for
        many fits: the dictionary still learns only from what ``fit`` gets).
    n_words : int, default=100
        Dictionary size (100 in paper 002).
    max_keypoints : int, default=500
        Keypoints per image, the strongest first.
    max_descriptors : int, default=50000
        At most this many descriptors (drawn at random) go into k-means.
    dictionary_images : list or array of images, optional
        Fit the dictionary on these instead of on ``fit``'s ``X`` — paper 002 builds it from a
        separate set of unrelated images. ``fit`` then only checks ``X``.
    normalise : {"l1", "l2"} or None, default="l1"
        Row normalisation of the word counts. An image without keypoints gives a row of zeros.
    random_state : int, RandomState or None
        Seeds the descriptor subsample and k-means.
    image : str, optional
        Which images of a TrialSet (see :mod:`hapticlearn.preprocessing`).
    n_jobs : int or None, default=None
        Parallel workers (joblib) for the keypoint descriptors, over batches of 16 images; ``None``
        is 1 unless inside a ``joblib.parallel_config``. The dictionary and the histograms are the
        same for any ``n_jobs`` (OpenCV's descriptors do not depend on the process they run in).

    Attributes
    ----------
    dictionary_ : ndarray of shape (n_words, descriptor_dim)
        The visual words.
    n_descriptors_fit_ : int
        Descriptors k-means was fit on.
    """

    _parameter_constraints: dict = {
        "descriptor": [StrOptions({"sift", "orb", "kaze", "precomputed"})],
        "n_words": [Interval(Integral, 2, None, closed="left")],
        "max_keypoints": [Interval(Integral, 1, None, closed="left")],
        "max_descriptors": [Interval(Integral, 1, None, closed="left")],
        "dictionary_images": ["array-like", None],
        "normalise": [StrOptions({"l1", "l2"}), None],
        "random_state": ["random_state"],
        "image": [str, None],
        "n_jobs": [Integral, None],
    }

    def __init__(
        self,
        *,
        descriptor="sift",
        n_words=100,
        max_keypoints=500,
        max_descriptors=50000,
        dictionary_images=None,
        normalise="l1",
        random_state=None,
        image=None,
        n_jobs=None,
    ):
        self.descriptor = descriptor
        self.n_words = n_words
        self.max_keypoints = max_keypoints
        self.max_descriptors = max_descriptors
        self.dictionary_images = dictionary_images
        self.normalise = normalise
        self.random_state = random_state
        self.image = image
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.two_d_array = False
        return tags

    def _descriptors(self, X, what: str) -> list[np.ndarray]:
        """One descriptor array per image: computed, or checked when ``descriptor="precomputed"``."""
        if self.descriptor != "precomputed":
            images = collect_images(X, self.image, what=what)
            batches = [images[i : i + _BATCH] for i in range(0, len(images), _BATCH)]
            parts = run_batches(_descriptor_batch, [(b, self.descriptor, self.max_keypoints) for b in batches],
                                n_jobs=self.n_jobs, desc=f"{self.descriptor.upper()} keypoints of the images")
            return [d for part in parts for d in part]
        sets = [np.asarray(d, dtype=np.float32) for d in X]
        for i, d in enumerate(sets):
            if d.ndim != 2 or d.shape[1] != sets[0].shape[1]:
                raise ValueError(f"{what}: descriptor='precomputed' needs one (n_keypoints, dim) array per image "
                                 f"with a common dim; item {i} has shape {d.shape}")
        return sets

    def fit(self, X, y=None):
        """Learn the dictionary (on ``dictionary_images`` if given, else on ``X``). Returns self."""
        self._validate_params()
        sets = self._descriptors(X, "BagOfVisualWords")
        if self.dictionary_images is not None:
            sets = self._descriptors(self.dictionary_images, "BagOfVisualWords (dictionary_images)")
        desc = np.concatenate(sets)
        if len(desc) < self.n_words:
            raise ValueError(
                f"{len(sets)} images gave {len(desc)} {self.descriptor} descriptors, "
                f"fewer than n_words={self.n_words}"
            )
        rng = check_random_state(self.random_state)
        if len(desc) > self.max_descriptors:
            desc = desc[np.sort(rng.choice(len(desc), self.max_descriptors, replace=False))]
        self.kmeans_ = KMeans(n_clusters=self.n_words, n_init=1, random_state=rng).fit(desc)
        self.dictionary_ = self.kmeans_.cluster_centers_
        self.n_descriptors_fit_ = len(desc)
        return self

    def transform(self, X) -> np.ndarray:
        """Word histograms, shape ``(n_images, n_words)``."""
        check_is_fitted(self, "dictionary_")
        return word_histograms(self.kmeans_, self._descriptors(X, "BagOfVisualWords"), normalise=self.normalise)

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        """``bovw_{descriptor}_word{i}``."""
        check_is_fitted(self, "dictionary_")
        return np.asarray([f"bovw_{self.descriptor}_word{i}" for i in range(self.n_words)], dtype=object)
