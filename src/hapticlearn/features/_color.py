"""Colour histograms of photos: a simple, strong baseline for object appearance."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from ..preprocessing._image_input import collect_images, to_float
from ..preprocessing._images import rgb_to_grey
from ..preprocessing._tags import haptic_tags

__all__ = ["ColourHistogram", "rgb_to_hsv"]

_CHANNELS = {"rgb": ("r", "g", "b"), "hsv": ("h", "s", "v"), "grey": ("grey",)}


def rgb_to_hsv(img: np.ndarray) -> np.ndarray:
    """RGB (float 0–1) to HSV with every channel in 0–1 (hue as a fraction of the circle)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    v = img.max(axis=-1)
    c = v - img.min(axis=-1)
    s = np.where(v > 0, c / np.where(v > 0, v, 1), 0.0)
    safe = np.where(c > 0, c, 1)
    h = np.where(v == r, ((g - b) / safe) % 6, np.where(v == g, (b - r) / safe + 2, (r - g) / safe + 4))
    h = np.where(c > 0, h / 6.0, 0.0)
    return np.stack([h, s, v], axis=-1).astype(np.float32)


class ColourHistogram(TransformerMixin, BaseEstimator):
    """Normalised colour histograms, per channel (concatenated) or joint.

    Parameters
    ----------
    n_bins : int, default=8
        Bins per channel over 0–1 (``uint8`` pixels are divided by 255).
    colour_space : {"rgb", "hsv", "grey"}, default="rgb"
        Grey images are always histogrammed as one ``grey`` channel.
    joint : bool, default=False
        One ``n_bins ** 3`` histogram of colour triples instead of three marginal ones.
    image : str, optional
        Which images of a TrialSet (see :mod:`hapticlearn.preprocessing`).

    Notes
    -----
    Each histogram sums to 1 (per channel when marginal), so the features do not depend on the
    image size. Images of mixed kind (grey and colour) cannot share one column layout: the layout
    is fixed by the first image in ``fit``.

    Examples
    --------
    >>> import numpy as np
    >>> red = np.zeros((1, 4, 4, 3)); red[..., 0] = 1.0
    >>> ColourHistogram(n_bins=2).fit_transform(red)
    array([[0., 1., 1., 0., 1., 0.]])
    """

    _parameter_constraints: dict = {
        "n_bins": [Interval(Integral, 1, 256, closed="both")],
        "colour_space": [StrOptions({"rgb", "hsv", "grey"})],
        "joint": ["boolean"],
        "image": [str, None],
    }

    def __init__(self, *, n_bins=8, colour_space="rgb", joint=False, image=None):
        self.n_bins = n_bins
        self.colour_space = colour_space
        self.joint = joint
        self.image = image

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "images")

    def _space(self, img: np.ndarray) -> str:
        return "grey" if img.ndim == 2 or self.colour_space == "grey" else self.colour_space

    def fit(self, X, y=None):
        """Record the channel layout (colour or grey) from the first image. Returns self."""
        self._validate_params()
        images = collect_images(X, self.image, what="ColourHistogram")
        self.space_ = self._space(images[0])
        self.n_features_out_ = len(self.get_feature_names_out())
        return self

    def _channels(self, img: np.ndarray, i: int) -> np.ndarray:
        space = self._space(img)
        if space != self.space_:
            raise ValueError(f"image {i} is {'grey' if img.ndim == 2 else 'colour'}, but fit saw {self.space_} images")
        f = to_float(img)
        if space == "grey":
            return rgb_to_grey(f).reshape(-1, 1)
        if space == "hsv":
            f = rgb_to_hsv(f)
        return f.reshape(-1, 3)

    def transform(self, X) -> np.ndarray:
        """Histograms, shape ``(n_images, n_features)``."""
        check_is_fitted(self, "space_")
        images = collect_images(X, self.image, what="ColourHistogram")
        out = np.empty((len(images), self.n_features_out_))
        k = self.n_bins
        for i, img in enumerate(images):
            pix = self._channels(img, i)
            bins = np.minimum((np.clip(pix, 0, 1) * k).astype(np.int64), k - 1)  # bin 1.0 with the top bin
            if self.joint and pix.shape[1] == 3:
                flat = (bins[:, 0] * k + bins[:, 1]) * k + bins[:, 2]
                out[i] = np.bincount(flat, minlength=k**3) / len(flat)
            else:
                out[i] = np.concatenate([np.bincount(b, minlength=k) / len(b) for b in bins.T])
        return out

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        """``{space}_{channel}_bin{j}``, or ``{space}_joint_{i}_{j}_{k}``."""
        check_is_fitted(self, "space_")
        k = self.n_bins
        if self.joint and self.space_ != "grey":
            names = [f"{self.space_}_joint_{a}_{b}_{c}" for a in range(k) for b in range(k) for c in range(k)]
        else:
            names = [f"{self.space_}_{ch}_bin{j}" for ch in _CHANNELS[self.space_] for j in range(k)]
        return np.asarray(names, dtype=object)
