"""The dome disc of an optical tactile image: calibration frame subtracted, cropped, resized (paper 002).

Corradi's BathTip sensor films the inside of a dome; what a touch changes is the difference from the sensor's
calibration frame (the image of the untouched dome), inside the square around the dome's disc. Zernike
moments (:class:`~hapticlearn.features.ZernikeMoments`) are then taken on that disc.
"""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.utils._param_validation import Interval

from ._image_input import collect_images, stack_if_uniform
from ._images import _cv2, _StatelessImageTransformer

__all__ = ["TouchDisc"]


class TouchDisc(_StatelessImageTransformer):
    """Grey touch image minus the calibration frame, cropped to the dome's square and resized to ``size``.

    Parameters
    ----------
    baseline : array-like of shape (height, width[, channels]), optional
        The sensor's calibration frame (:func:`hapticlearn.datasets.load_vt60_baseline`), subtracted from
        every image (after both are made grey). ``None`` subtracts nothing.
    crop : ((int, int), (int, int)), optional
        ``((row_start, row_stop), (col_start, col_stop))`` of the dome's square (VT60: ``((9, 420), (9, 420))``,
        the disc of centre (214, 214) and radius 205 that the source crops). Default: the centred square.
    size : int, default=104
        Side of the output in pixels (area interpolation).
    image : str, optional
        Which images of a TrialSet (``"tactile"`` for VT60).

    Examples
    --------
    >>> img = np.arange(16.0).reshape(4, 4)
    >>> TouchDisc(baseline=np.ones((4, 4)), crop=((0, 2), (0, 2)), size=1).transform([img])
    array([[[1.5]]])
    """

    _parameter_constraints: dict = {
        "baseline": ["array-like", None],
        "crop": [tuple, list, None],
        "size": [Interval(Integral, 1, None, closed="left")],
        "image": [str, None],
    }

    def __init__(self, *, baseline=None, crop=None, size=104, image=None):
        self.baseline = baseline
        self.crop = crop
        self.size = size
        self.image = image

    def transform(self, X):
        """Discs of shape ``(n_images, size, size)``, float64 (differences from the baseline may be negative)."""
        self._validate_params()
        baseline = None if self.baseline is None else _grey(np.asarray(self.baseline))
        return stack_if_uniform([self._disc(img, baseline) for img in collect_images(X, self.image, what="TouchDisc")])

    def _disc(self, img: np.ndarray, baseline: np.ndarray | None) -> np.ndarray:
        img = _grey(img)
        if baseline is not None:
            if baseline.shape != img.shape:
                raise ValueError(f"TouchDisc: baseline has shape {baseline.shape}, the image {img.shape}")
            img = img - baseline
        if self.crop is None:
            side = min(img.shape)
            r0, c0 = (img.shape[0] - side) // 2, (img.shape[1] - side) // 2
            (r0, r1), (c0, c1) = (r0, r0 + side), (c0, c0 + side)
        else:
            try:
                (r0, r1), (c0, c1) = ((int(a), int(b)) for a, b in self.crop)
            except (TypeError, ValueError):
                raise ValueError(f"TouchDisc: crop must be ((row_start, row_stop), (col_start, col_stop)), "
                                 f"got {self.crop!r}") from None
            if not (0 <= r0 < r1 <= img.shape[0] and 0 <= c0 < c1 <= img.shape[1]):
                raise ValueError(f"TouchDisc: crop {self.crop!r} does not fit an image of shape {img.shape}")
        return _cv2().resize(img[r0:r1, c0:c1], (self.size, self.size), interpolation=_cv2().INTER_AREA)


def _grey(img: np.ndarray) -> np.ndarray:
    """Float64 grey image in the input's own scale (channel mean, as the source's pipeline)."""
    img = np.asarray(img, dtype=np.float64)
    return img.mean(axis=2) if img.ndim == 3 else img
