"""Zernike moments of optical tactile images, and the Zernike–PCA touch descriptor of paper 002.

The Zernike moment of order ``(n, m)`` of an image ``f`` on the unit disc is

    A_nm = (n + 1) / pi * sum_{pixels in disc} f(x, y) R_nm(rho) exp(-i m theta) dA

with ``R_nm`` the radial polynomial. ``|A_nm|`` does not change when the image rotates about the
disc centre, which suits a dome sensor that touches objects at any angle.

Speed: the basis ``(n + 1) / pi * R_nm(rho) * exp(-i m theta)`` depends only on the image size,
disc and degree, so it is computed once, cached, and applied to a whole batch as one real matrix
product (``benchmarks/bench_zernike.py`` compares it with a per-pixel loop and with mahotas). The
product runs with one BLAS thread (``threadpoolctl``): a (64 x pixels) by (pixels x 2 moments)
product is too small to share, and the default OpenBLAS threading made it several times slower;
``n_jobs`` spreads batches of 64 images over processes instead.
"""

from __future__ import annotations

from functools import lru_cache
from math import factorial
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.decomposition import PCA
from sklearn.pipeline import Pipeline
from sklearn.utils._param_validation import Interval, StrOptions
from threadpoolctl import threadpool_limits

from ..preprocessing._image_input import collect_images
from ..preprocessing._images import _LUMA
from ..utils._parallel import run_batches

__all__ = ["ZernikeMoments", "zernike_pca", "zernike_orders"]


def zernike_orders(degree: int) -> list[tuple[int, int]]:
    """The ``(n, m)`` pairs with ``0 <= m <= n <= degree`` and ``n - m`` even, in mahotas' order."""
    return [(n, m) for n in range(degree + 1) for m in range(n + 1) if (n - m) % 2 == 0]


def _radial_coefficients(n: int, m: int) -> list[tuple[int, float]]:
    """``R_nm(rho) = sum_k c_k rho**p_k`` as ``[(p_k, c_k), ...]``."""
    out = []
    for k in range((n - m) // 2 + 1):
        c = (-1) ** k * factorial(n - k) / (factorial(k) * factorial((n + m) // 2 - k) * factorial((n - m) // 2 - k))
        out.append((n - 2 * k, float(c)))
    return out


def _disc_geometry(shape: tuple[int, int], radius: float, center: tuple[float, float]):
    """Flat indices, rho and theta of the pixels whose centres lie in the disc."""
    H, W = shape
    rows = (np.arange(H, dtype=np.float64) - center[0]) / radius
    cols = (np.arange(W, dtype=np.float64) - center[1]) / radius
    y, x = np.meshgrid(rows, cols, indexing="ij")
    rho = np.hypot(x, y).ravel()
    inside = np.flatnonzero(rho <= 1.0)
    return inside, rho[inside], np.arctan2(y.ravel()[inside], x.ravel()[inside])


def _basis(rho: np.ndarray, theta: np.ndarray, degree: int) -> np.ndarray:
    """Real basis ``(2 * n_moments, n_pixels)``: rows ``2j`` and ``2j + 1`` are the real and imaginary
    parts of ``(n + 1) / pi * R_nm(rho) * exp(-i m theta)`` for the ``j``-th order."""
    powers = np.empty((degree + 1, rho.size))
    powers[0] = 1.0
    for p in range(1, degree + 1):
        powers[p] = powers[p - 1] * rho
    orders = zernike_orders(degree)
    basis = np.empty((2 * len(orders), rho.size))
    for j, (n, m) in enumerate(orders):
        radial = sum(c * powers[p] for p, c in _radial_coefficients(n, m))
        scale = (n + 1) / np.pi * radial
        basis[2 * j] = scale * np.cos(m * theta)
        basis[2 * j + 1] = -scale * np.sin(m * theta)
    return basis


@lru_cache(maxsize=8)
def _cached_basis(shape: tuple[int, int], radius: float, center: tuple[float, float], degree: int):
    inside, rho, theta = _disc_geometry(shape, radius, center)
    basis = _basis(rho, theta, degree)
    basis.setflags(write=False)
    return inside, basis


def _zernike_naive(img: np.ndarray, degree: int, radius: float, center: tuple[float, float]) -> np.ndarray:
    """Reference implementation: a plain per-pixel Python loop, mass-normalised like mahotas.

    Kept for tests and ``benchmarks/bench_zernike.py``; use :class:`ZernikeMoments`.
    """
    H, W = img.shape
    orders = zernike_orders(degree)
    coeffs = [_radial_coefficients(n, m) for n, m in orders]
    acc = [0j] * len(orders)
    total = 0.0
    for r in range(H):
        for c in range(W):
            y, x = (r - center[0]) / radius, (c - center[1]) / radius
            rho = (x * x + y * y) ** 0.5
            if rho > 1.0:
                continue
            value = float(img[r, c])
            total += value
            theta = np.arctan2(y, x)
            for j, (n, m) in enumerate(orders):
                radial = sum(cf * rho**p for p, cf in coeffs[j])
                acc[j] += value * (n + 1) / np.pi * radial * complex(np.cos(m * theta), -np.sin(m * theta))
    return np.abs(np.array(acc)) / total


def _grey64(img: np.ndarray) -> np.ndarray:
    """Grey float64 image in the contract's scale (uint8 / 255), without the float32 round trip."""
    scale = {np.dtype(np.uint8): 255.0, np.dtype(np.uint16): 65535.0}.get(img.dtype, 1.0)
    out = img.astype(np.float64) / scale
    if out.ndim == 3:
        out = out @ _LUMA.astype(np.float64)
    if not np.isfinite(out).all():
        raise ValueError("image contains NaN or inf")
    return out


class ZernikeMoments(TransformerMixin, BaseEstimator):
    """Magnitudes of the Zernike moments of each (grey) image on a disc.

    Parameters
    ----------
    degree : int, default=15
        Largest order ``n``; gives ``(degree // 2 + 1) * (degree - degree // 2 + 1)`` features
        (72 for 15, as in Corradi's MATLAB pipeline; mahotas defaults to 8, 25 features).
    radius : float, optional
        Disc radius in pixels; default half the shorter image side.
    center : (float, float) or "mass", optional
        Disc centre as ``(row, column)`` in pixels; default the image centre. ``"mass"`` uses each
        image's intensity centroid (mahotas' default; slower, the basis cannot be shared).
    normalise : {"standardise", "sum"} or None, default="standardise"
        Intensity normalisation inside the disc before the moments: ``"standardise"`` (zero mean,
        unit variance: invariant to brightness and contrast, as Corradi's pipeline), ``"sum"``
        (divide by the total intensity, mahotas' convention) or ``None`` (raw intensities). With
        ``"standardise"`` and ``None`` the sum is scaled by the pixel area ``1 / radius**2``, so
        the values approximate the continuous integral and do not depend on resolution.
    image : str, optional
        Which images of a TrialSet (``"tactile"``, ``"object:<view>"``…); see the input contract
        in :mod:`hapticlearn.preprocessing`.
    n_jobs : int or None, default=None
        Parallel workers (joblib) over batches of 64 images; ``None`` is 1 unless inside a
        ``joblib.parallel_config``. The batches do not depend on ``n_jobs``: same values bitwise.

    Examples
    --------
    >>> import numpy as np
    >>> disc = np.ones((1, 65, 65))
    >>> z = ZernikeMoments(degree=4, normalise="sum").fit_transform(disc)
    >>> z.shape, round(float(z[0, 0] * np.pi), 6)
    ((1, 9), 1.0)
    """

    _parameter_constraints: dict = {
        "degree": [Interval(Integral, 0, 40, closed="both")],
        "radius": [Interval(Real, 0, None, closed="neither"), None],
        "center": [tuple, list, StrOptions({"mass"}), None],
        "normalise": [StrOptions({"standardise", "sum"}), None],
        "image": [str, None],
        "n_jobs": [Integral, None],
    }

    def __init__(self, *, degree=15, radius=None, center=None, normalise="standardise", image=None, n_jobs=None):
        self.degree = degree
        self.radius = radius
        self.center = center
        self.normalise = normalise
        self.image = image
        self.n_jobs = n_jobs

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.two_d_array = False
        return tags

    def fit(self, X, y=None):
        """Check parameters and input; Zernike moments learn nothing. Returns self."""
        self._validate_params()
        self.n_features_out_ = len(zernike_orders(self.degree))
        collect_images(X, self.image, what="ZernikeMoments")
        return self

    def _geometry(self, shape: tuple[int, int], img: np.ndarray | None = None) -> tuple[float, tuple[float, float]]:
        H, W = shape
        radius = float(self.radius) if self.radius is not None else min(H, W) / 2.0
        if isinstance(self.center, str):
            weights = np.clip(img, 0, None)
            total = weights.sum()
            if total <= 0:
                raise ValueError("center='mass' needs an image with positive intensities")
            rows, cols = np.indices(shape)
            center = (float((rows * weights).sum() / total), float((cols * weights).sum() / total))
        elif self.center is None:
            center = ((H - 1) / 2.0, (W - 1) / 2.0)
        else:
            center = (float(self.center[0]), float(self.center[1]))
        if center[0] - radius < -1.0 or center[1] - radius < -1.0 or center[0] + radius > H or center[1] + radius > W:
            raise ValueError(
                f"the disc (centre {center}, radius {radius}) does not fit in an image of {H}x{W}; "
                "pass a smaller radius or another center"
            )
        return radius, center

    def _normalised(self, pixels: np.ndarray, radius: float, index: list[int]) -> np.ndarray:
        """Apply the intensity normalisation to rows of disc pixels ``(n_images, n_pixels)``."""
        if self.normalise == "sum":
            total = pixels.sum(axis=1, keepdims=True)
            if np.any(total == 0):
                raise ValueError(f"image {index[int(np.flatnonzero(total == 0)[0])]} sums to 0 inside the disc")
            return pixels / total
        if self.normalise == "standardise":
            std = pixels.std(axis=1, keepdims=True)
            std[std == 0] = 1.0  # a constant disc becomes all zeros
            pixels = (pixels - pixels.mean(axis=1, keepdims=True)) / std
        return pixels / radius**2

    def transform(self, X) -> np.ndarray:
        """Zernike magnitudes, shape ``(n_images, n_features)``, columns in :meth:`get_feature_names_out` order."""
        self._validate_params()
        images = [_grey64(img) for img in collect_images(X, self.image, what="ZernikeMoments")]
        n_moments = len(zernike_orders(self.degree))
        out = np.empty((len(images), n_moments))
        if isinstance(self.center, str):
            batches = [list(range(i, min(i + _BATCH, len(images)))) for i in range(0, len(images), _BATCH)]
        else:
            by_shape: dict[tuple[int, int], list[int]] = {}
            for i, img in enumerate(images):
                by_shape.setdefault(img.shape, []).append(i)
            batches = [index[i : i + _BATCH] for index in by_shape.values() for i in range(0, len(index), _BATCH)]
        parts = run_batches(
            _zernike_batch, [(self, [images[i] for i in b], b) for b in batches], n_jobs=self.n_jobs,
            desc="Zernike moments",
        )
        for batch, values in zip(batches, parts):
            out[batch] = values
        return out

    def _batch(self, images: list[np.ndarray], index: list[int]) -> np.ndarray:
        """Magnitudes of a batch of images (one shape unless ``center="mass"``), with one BLAS thread."""
        with threadpool_limits(1, user_api="blas"):
            if isinstance(self.center, str):
                out = np.empty((len(images), len(zernike_orders(self.degree))))
                for row, (i, img) in enumerate(zip(index, images)):
                    radius, center = self._geometry(img.shape, img)
                    inside, rho, theta = _disc_geometry(img.shape, radius, center)
                    pixels = self._normalised(img.ravel()[inside][None, :], radius, [i])
                    out[row] = self._magnitudes(pixels @ _basis(rho, theta, self.degree).T)[0]
                return out
            radius, center = self._geometry(images[0].shape)
            inside, basis = _cached_basis(images[0].shape, radius, center, int(self.degree))
            pixels = np.stack([img.ravel()[inside] for img in images])
            return self._magnitudes(self._normalised(pixels, radius, index) @ basis.T)

    @staticmethod
    def _magnitudes(parts: np.ndarray) -> np.ndarray:
        return np.hypot(parts[:, 0::2], parts[:, 1::2])

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        """``zernike_n{n}_m{m}`` for every order."""
        return np.asarray([f"zernike_n{n}_m{m}" for n, m in zernike_orders(self.degree)], dtype=object)


#: Images per matrix product (bounds memory on large batches) and per parallel task.
_BATCH = 64


def _zernike_batch(fx: ZernikeMoments, images: list[np.ndarray], index: list[int]) -> np.ndarray:
    return fx._batch(images, index)


def zernike_pca(
    n_components: int | float | None = 20,
    *,
    degree: int = 15,
    radius: float | None = None,
    center=None,
    normalise: str | None = "standardise",
    image: str | None = None,
    whiten: bool = False,
    random_state=None,
) -> Pipeline:
    """The touch descriptor of paper 002: Zernike magnitudes followed by PCA (20 components in the paper).

    The PCA is fit on the training images only (it is a Pipeline step), so test touches are
    projected with the training basis, as in the paper.

    Examples
    --------
    >>> import numpy as np
    >>> images = np.random.default_rng(0).random((30, 33, 33))
    >>> zernike_pca(5, degree=6).fit_transform(images).shape
    (30, 5)
    """
    return Pipeline(
        [
            ("zernike", ZernikeMoments(degree=degree, radius=radius, center=center, normalise=normalise, image=image)),
            ("pca", PCA(n_components=n_components, whiten=whiten, random_state=random_state)),
        ]
    )
