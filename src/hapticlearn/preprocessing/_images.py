"""Image preprocessing: greyscale, resizing, centre crops, the training augmentation of paper 000 and
the blotting (visual impairment) of paper 002.

Every transformer follows the input contract of :mod:`hapticlearn.preprocessing._image_input`: a list
or array of images, or a TrialSet with ``image=`` naming trial or object images. Outputs are an
array ``(n_images, height, width[, 3])`` when all images share a shape, otherwise a list. ``uint8``
input gives ``uint8`` output; any other input gives ``float32`` in 0–1.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils import check_random_state
from sklearn.utils._param_validation import Interval, StrOptions

from ._image_input import collect_images, stack_if_uniform, to_float, to_uint8
from ._tags import haptic_tags

__all__ = ["Greyscale", "ImageResize", "CentreCrop", "ImageAugmentation", "Blot", "rgb_to_grey"]

_SIZE = [Interval(Integral, 1, None, closed="left"), tuple, list]

#: ITU-R BT.601 luma weights, as used by OpenCV, Pillow and MATLAB's ``rgb2gray``.
_LUMA = np.array([0.299, 0.587, 0.114], dtype=np.float32)


def _cv2():
    try:
        import cv2
    except ImportError as err:  # pragma: no cover - exercised only without the extra
        raise ImportError(
            "image resizing and keypoint descriptors need OpenCV: pip install 'hapticlearn[vision]'"
        ) from err
    return cv2


def rgb_to_grey(img: np.ndarray) -> np.ndarray:
    """Luma (BT.601) of an RGB image in float32 0–1; a grey image is returned as float32 0–1."""
    img = to_float(img)
    if img.ndim == 2:
        return img
    return img @ _LUMA


def _restore_dtype(out: np.ndarray, like: np.ndarray) -> np.ndarray:
    return to_uint8(out) if like.dtype == np.uint8 else out.astype(np.float32, copy=False)


def _size_pair(size) -> tuple[int, int]:
    """``int`` -> ``(size, size)``; ``(h, w)`` kept."""
    if isinstance(size, Integral):
        return int(size), int(size)
    h, w = size
    return int(h), int(w)


def _check_size(size, name: str) -> tuple[int, int]:
    try:
        h, w = _size_pair(size)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be an int or a (height, width) pair, got {size!r}") from None
    if h < 1 or w < 1:
        raise ValueError(f"{name} must be positive, got {size!r}")
    return h, w


def _resize(img: np.ndarray, size: tuple[int, int], interpolation: str = "auto") -> np.ndarray:
    """Resize to ``(height, width)`` with OpenCV; ``auto`` = area averaging to shrink, bilinear to enlarge."""
    cv2 = _cv2()
    h, w = size
    if img.shape[:2] == (h, w):
        return img.copy()
    if interpolation == "auto":
        interpolation = "area" if h * w < img.shape[0] * img.shape[1] else "linear"
    flag = {"area": cv2.INTER_AREA, "linear": cv2.INTER_LINEAR, "cubic": cv2.INTER_CUBIC, "nearest": cv2.INTER_NEAREST}
    src = img if img.dtype in (np.uint8, np.float32) else img.astype(np.float32)
    return cv2.resize(src, (w, h), interpolation=flag[interpolation])


def _centre_crop(img: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    h, w = size
    H, W = img.shape[:2]
    if h > H or w > W:
        raise ValueError(f"cannot crop {h}x{w} from an image of {H}x{W}")
    top, left = (H - h) // 2, (W - w) // 2
    return img[top : top + h, left : left + w]


class _StatelessImageTransformer(TransformerMixin, BaseEstimator):
    """Shared plumbing: ``fit`` only checks parameters and input; ``transform`` needs no fit."""

    def __sklearn_tags__(self):
        tags = haptic_tags(super().__sklearn_tags__(), "images")
        tags.requires_fit = False
        return tags

    def fit(self, X, y=None):
        """Check parameters and input; learns nothing. Returns self."""
        self._validate_params()
        collect_images(X, getattr(self, "image", None), what=type(self).__name__)
        return self

    def transform(self, X):
        self._validate_params()
        images = collect_images(X, getattr(self, "image", None), what=type(self).__name__)
        return stack_if_uniform([self._one(img) for img in images])

    def _one(self, img: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError


class Greyscale(_StatelessImageTransformer):
    """Convert RGB images to grey with BT.601 luma weights (0.299 R + 0.587 G + 0.114 B).

    Paper 002 sets photos to greyscale before its bag of visual words; grey images pass through.

    Parameters
    ----------
    image : str, optional
        Which images of a TrialSet (see the input contract); ignored for lists and arrays.

    Examples
    --------
    >>> import numpy as np
    >>> Greyscale().transform(np.full((1, 2, 2, 3), 255, dtype=np.uint8))[0]
    array([[255, 255],
           [255, 255]], dtype=uint8)
    """

    _parameter_constraints: dict = {"image": [str, None]}

    def __init__(self, *, image=None):
        self.image = image

    def _one(self, img):
        return _restore_dtype(rgb_to_grey(img), img)


class ImageResize(_StatelessImageTransformer):
    """Resize every image to a fixed ``(height, width)`` (OpenCV).

    Parameters
    ----------
    size : int or (int, int), default=300
        Output height and width (an int gives a square); 300 in papers 000 and 002.
    interpolation : {"auto", "area", "linear", "cubic", "nearest"}, default="auto"
        ``auto`` averages pixel areas when shrinking (no aliasing) and interpolates bilinearly when
        enlarging.
    image : str, optional
        Which images of a TrialSet.

    Examples
    --------
    >>> import numpy as np
    >>> ImageResize(size=(4, 6)).transform(np.zeros((2, 8, 8), dtype=np.uint8)).shape
    (2, 4, 6)
    """

    _parameter_constraints: dict = {
        "size": _SIZE,
        "interpolation": [StrOptions({"auto", "area", "linear", "cubic", "nearest"})],
        "image": [str, None],
    }

    def __init__(self, *, size=300, interpolation="auto", image=None):
        self.size = size
        self.interpolation = interpolation
        self.image = image

    def _one(self, img):
        return _resize(img, _check_size(self.size, "size"), self.interpolation)


class CentreCrop(_StatelessImageTransformer):
    """Cut the central ``(height, width)`` window of every image (after resizing: the test-time view of paper 000).

    Parameters
    ----------
    size : int or (int, int), default=224
    resize : int or (int, int), optional
        Resize to this first (paper 000: 300, then crop 224).
    image : str, optional
        Which images of a TrialSet.
    """

    _parameter_constraints: dict = {"size": _SIZE, "resize": [*_SIZE, None], "image": [str, None]}

    def __init__(self, *, size=224, resize=None, image=None):
        self.size = size
        self.resize = resize
        self.image = image

    def _one(self, img):
        if self.resize is not None:
            img = _resize(img, _check_size(self.resize, "resize"))
        return _centre_crop(img, _check_size(self.size, "size")).copy()


def adjust_brightness(img: np.ndarray, factor: float) -> np.ndarray:
    """Scale intensities by ``factor`` (blend with black), float 0–1 in and out, clipped."""
    return np.clip(img * factor, 0.0, 1.0)


def adjust_contrast(img: np.ndarray, factor: float) -> np.ndarray:
    """Blend with the image's mean grey level: ``mean + factor * (img - mean)``, clipped."""
    mean = float(rgb_to_grey(img).mean())
    return np.clip(mean + factor * (img - mean), 0.0, 1.0)


def adjust_saturation(img: np.ndarray, factor: float) -> np.ndarray:
    """Blend with the pixel's own grey level (no effect on grey images), clipped."""
    if img.ndim == 2:
        return img
    grey = rgb_to_grey(img)[..., None]
    return np.clip(grey + factor * (img - grey), 0.0, 1.0)


class ImageAugmentation(TransformerMixin, BaseEstimator):
    """The visual augmentation of paper 000, applied to training images only.

    ``fit_transform`` (what a Pipeline calls on training data) draws, per image, brightness,
    contrast and saturation factors uniformly in their ranges (70–130 % in the paper), resizes to
    ``resize``, takes a random ``crop`` window and flips horizontally with probability ``flip``.
    ``transform`` (test data, and ``predict`` in a Pipeline) is deterministic: resize and centre crop.

    Parameters
    ----------
    brightness, contrast, saturation : (float, float), default=(0.7, 1.3)
        Ranges of the multiplicative factors; ``(1, 1)`` switches one off.
    resize : int or (int, int), default=300
    crop : int or (int, int), default=224
    flip : float, default=0.5
        Probability of a horizontal flip.
    random_state : int, RandomState or None
        Seeds ``fit_transform``; the same seed gives the same augmented images on every call.
    image : str, optional
        Which images of a TrialSet.

    Notes
    -----
    torchvision's ``ColorJitter`` (which the paper's code presumably used) applies the three
    adjustments in a random order; here the order is fixed (brightness, contrast, saturation) so
    that a seed means the same thing everywhere.

    Examples
    --------
    >>> import numpy as np
    >>> images = np.random.default_rng(0).integers(0, 256, (3, 40, 50, 3), dtype=np.uint8)
    >>> aug = ImageAugmentation(resize=32, crop=24, random_state=0)
    >>> aug.fit_transform(images).shape, aug.transform(images).shape
    ((3, 24, 24, 3), (3, 24, 24, 3))
    """

    _parameter_constraints: dict = {
        "brightness": ["array-like"],
        "contrast": ["array-like"],
        "saturation": ["array-like"],
        "resize": [*_SIZE, None],
        "crop": _SIZE,
        "flip": [Interval(Real, 0, 1, closed="both")],
        "random_state": ["random_state"],
        "image": [str, None],
    }

    def __init__(
        self,
        *,
        brightness=(0.7, 1.3),
        contrast=(0.7, 1.3),
        saturation=(0.7, 1.3),
        resize=300,
        crop=224,
        flip=0.5,
        random_state=None,
        image=None,
    ):
        self.brightness = brightness
        self.contrast = contrast
        self.saturation = saturation
        self.resize = resize
        self.crop = crop
        self.flip = flip
        self.random_state = random_state
        self.image = image

    def __sklearn_tags__(self):
        tags = haptic_tags(super().__sklearn_tags__(), "images")
        tags.requires_fit = False
        tags.non_deterministic = self.random_state is None
        return tags

    def _ranges(self) -> dict[str, tuple[float, float]]:
        out = {}
        for name in ("brightness", "contrast", "saturation"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not 0 <= lo <= hi:
                raise ValueError(f"{name} must be a range (low, high) with 0 <= low <= high, got {getattr(self, name)}")
            out[name] = (lo, hi)
        return out

    def fit(self, X, y=None):
        """Check parameters and input; learns nothing. Returns self."""
        self._validate_params()
        self._ranges()
        collect_images(X, self.image, what="ImageAugmentation")
        return self

    def fit_transform(self, X, y=None, **fit_params):
        """Random augmentation of training images (seeded by ``random_state``)."""
        self._validate_params()
        ranges = self._ranges()
        rng = check_random_state(self.random_state)
        crop = _check_size(self.crop, "crop")
        out = []
        for img in collect_images(X, self.image, what="ImageAugmentation"):
            f = to_float(img)
            f = adjust_brightness(f, rng.uniform(*ranges["brightness"]))
            f = adjust_contrast(f, rng.uniform(*ranges["contrast"]))
            f = adjust_saturation(f, rng.uniform(*ranges["saturation"]))
            if self.resize is not None:
                f = _resize(f, _check_size(self.resize, "resize"))
            H, W = f.shape[:2]
            if crop[0] > H or crop[1] > W:
                raise ValueError(f"cannot crop {crop[0]}x{crop[1]} from an image of {H}x{W}; set resize")
            top = int(rng.randint(0, H - crop[0] + 1))
            left = int(rng.randint(0, W - crop[1] + 1))
            f = f[top : top + crop[0], left : left + crop[1]]
            if rng.random_sample() < self.flip:
                f = f[:, ::-1]
            out.append(_restore_dtype(np.ascontiguousarray(f), img))
        return stack_if_uniform(out)

    def transform(self, X):
        """Test-time view: resize and centre crop, no randomness."""
        self._validate_params()
        crop = _check_size(self.crop, "crop")
        out = []
        for img in collect_images(X, self.image, what="ImageAugmentation"):
            if self.resize is not None:
                img = _resize(img, _check_size(self.resize, "resize"))
            out.append(_centre_crop(img, crop).copy())
        return stack_if_uniform(out)


def blot_mask(
    shape: tuple[int, int], *, coverage: float = 0.2, n_circles: tuple[int, int] = (3, 8), rng=None
) -> np.ndarray:
    """Boolean mask of a few random discs covering ``coverage`` of an image of ``shape`` (± 0.5 %).

    Draws a number of circles uniformly in ``n_circles`` (inclusive), centres uniformly over the
    image and relative radii in 0.6–1.4, then scales all radii together (bisection) until the union
    covers the target fraction. Overlaps and edges are accounted for; the union grows with the
    scale, so the search always converges.
    """
    rng = check_random_state(rng)
    H, W = shape
    lo_n, hi_n = n_circles
    n = int(rng.randint(lo_n, hi_n + 1))
    cy = rng.uniform(0, H, n)
    cx = rng.uniform(0, W, n)
    rel = rng.uniform(0.6, 1.4, n)
    base = np.sqrt(coverage * H * W / (np.pi * np.sum(rel**2)))
    yy = np.arange(H, dtype=np.float64)[:, None, None]
    xx = np.arange(W, dtype=np.float64)[None, :, None]
    d2 = (yy - cy) ** 2 + (xx - cx) ** 2  # (H, W, n)

    def mask_at(scale: float) -> np.ndarray:
        return (d2 <= (scale * base * rel) ** 2).any(axis=-1)

    if coverage <= 0:
        return np.zeros((H, W), dtype=bool)
    lo, hi = 0.0, 1.0
    while mask_at(hi).mean() < coverage and hi < 1e3:
        lo, hi = hi, hi * 2
    best = mask_at(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        m = mask_at(mid)
        frac = m.mean()
        if abs(frac - coverage) < abs(best.mean() - coverage):
            best = m
        if abs(frac - coverage) <= 0.005:
            return m
        lo, hi = (mid, hi) if frac < coverage else (lo, mid)
    return best


class Blot(_StatelessImageTransformer):
    """Paint random black discs over images: the visual impairment of paper 002 (~20 % of pixels).

    Parameters
    ----------
    coverage : float, default=0.2
        Fraction of pixels covered (the union of the discs hits it to within half a percent).
    n_circles : (int, int), default=(3, 8)
        Inclusive range of the number of discs per image ("a small random number").
    random_state : int, RandomState or None
        Every call to ``transform`` restarts from this seed, so the same images get the same blots
        (different images in one call get different blots).
    image : str, optional
        Which images of a TrialSet.

    Examples
    --------
    >>> import numpy as np
    >>> out = Blot(random_state=0).transform(np.ones((2, 100, 100)))
    >>> bool(abs((out[0] == 0).mean() - 0.2) < 0.02)
    True
    """

    _parameter_constraints: dict = {
        "coverage": [Interval(Real, 0, 1, closed="left")],
        "n_circles": ["array-like"],
        "random_state": ["random_state"],
        "image": [str, None],
    }

    def __init__(self, *, coverage=0.2, n_circles=(3, 8), random_state=None, image=None):
        self.coverage = coverage
        self.n_circles = n_circles
        self.random_state = random_state
        self.image = image

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.non_deterministic = self.random_state is None
        return tags

    def transform(self, X):
        self._validate_params()
        lo, hi = (int(v) for v in self.n_circles)
        if not 1 <= lo <= hi:
            raise ValueError(f"n_circles must be (low, high) with 1 <= low <= high, got {self.n_circles}")
        rng = check_random_state(self.random_state)
        out = []
        for img in collect_images(X, self.image, what="Blot"):
            mask = blot_mask(img.shape[:2], coverage=self.coverage, n_circles=(lo, hi), rng=rng)
            blotted = img.copy() if img.dtype == np.uint8 else to_float(img)
            blotted[mask] = 0
            out.append(blotted)
        return stack_if_uniform(out)
