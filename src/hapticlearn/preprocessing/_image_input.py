"""The input contract shared by every image transformer: lists, arrays or TrialSets of images.

Image transformers accept

- a list (or tuple) of arrays, each ``(height, width)`` (grey) or ``(height, width, 3)`` (RGB);
  shapes may differ;
- an array ``(n_images, height, width)`` or ``(n_images, height, width, 3)``;
- a :class:`~hapticlearn.TrialSet`, with the transformer's ``image`` parameter saying which images:

  * ``image="tactile"`` (any name): the trial image of that name, one per trial, in trial order
    (``trial.image("tactile")``); every trial must have it;
  * ``image="object:<view>"``: the object image ``<view>`` of every object that has it, in the
    order of ``TrialSet.objects``;
  * ``image="object:*"``: every object image, object by object, views in stored order.

  :func:`image_keys` returns the ``(object_id, view)`` of each object-image row so labels can be
  looked up in ``TrialSet.objects``.

Pixel values: ``uint8`` images are 0–255; float images are taken as 0–1. Colour channels are RGB
(OpenCV reads BGR: convert with ``img[..., ::-1]``).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .._trialset import TrialSet

__all__ = ["collect_images", "image_keys", "to_float", "to_uint8", "stack_if_uniform"]

_OBJECT_PREFIX = "object:"


def _object_rows(X: TrialSet, image: str) -> list[tuple[str, str]]:
    view = image[len(_OBJECT_PREFIX) :]
    rows = []
    for obj in X.objects.index:
        views = X.object_images.get(obj, {})
        if view == "*":
            rows.extend((obj, v) for v in views)
        elif view in views:
            rows.append((obj, view))
    if not rows:
        known = sorted({v for d in X.object_images.values() for v in d})
        raise ValueError(f"image={image!r}: no object has that image; object image views are {known}")
    return rows


def image_keys(X: TrialSet, image: str) -> list[tuple[str, str]]:
    """Row keys of ``collect_images(X, image)``: ``(object_id, view)`` for object images, ``(trial_id, image)``
    for trial images."""
    if not isinstance(X, TrialSet):
        raise TypeError(f"image_keys needs a TrialSet, got {type(X).__name__}")
    if image.startswith(_OBJECT_PREFIX):
        return _object_rows(X, image)
    return [(t.trial_id, image) for t in X]


def collect_images(X: Any, image: str | None = None, *, what: str = "transformer") -> list[np.ndarray]:
    """Turn any accepted input into a list of 2-D or 3-D image arrays (see the module docstring)."""
    if isinstance(X, TrialSet):
        if image is None:
            raise ValueError(
                f"{what} got a TrialSet but no image name: pass image='<trial image name>' "
                f"or image='object:<view>' (trial images here: {sorted({k for t in X for k in t.images})})"
            )
        if not len(X):
            raise ValueError(f"{what} got an empty TrialSet")
        if image.startswith(_OBJECT_PREFIX):
            images = [X.object_image(o, v) for o, v in _object_rows(X, image)]
        else:
            images = []
            for t in X:
                if image not in t.images:
                    raise KeyError(f"trial {t.trial_id!r} has no image {image!r}; it has {sorted(t.images)}")
                images.append(t.image(image))
    elif isinstance(X, np.ndarray):
        if X.ndim not in (3, 4):
            raise ValueError(
                f"{what} expects an array (n_images, height, width[, channels]) or a list of images, "
                f"got shape {X.shape}"
            )
        images = list(X)
    elif isinstance(X, Sequence) and not isinstance(X, (str, bytes)):
        images = [np.asarray(img) for img in X]
    else:
        raise TypeError(f"{what} expects a list of images, an image array or a TrialSet, got {type(X).__name__}")
    if not images:
        raise ValueError(f"{what} got no images")
    for i, img in enumerate(images):
        if img.ndim not in (2, 3) or (img.ndim == 3 and img.shape[2] not in (1, 3, 4)):
            raise ValueError(f"image {i}: expected (height, width) or (height, width, 3), got shape {img.shape}")
        if img.shape[0] < 1 or img.shape[1] < 1:
            raise ValueError(f"image {i} is empty (shape {img.shape})")
        if not (np.issubdtype(img.dtype, np.number) or img.dtype == bool):
            raise TypeError(f"image {i}: pixel dtype {img.dtype} is not numeric")
    return [_drop_alpha(img) for img in images]


def _drop_alpha(img: np.ndarray) -> np.ndarray:
    if img.ndim == 3 and img.shape[2] == 4:
        return img[..., :3]
    if img.ndim == 3 and img.shape[2] == 1:
        return img[..., 0]
    return img


def to_float(img: np.ndarray) -> np.ndarray:
    """Float32 copy in 0–1 (``uint8`` / ``uint16`` are divided by their maximum; floats are kept)."""
    if img.dtype == np.uint8:
        return img.astype(np.float32) / 255.0
    if img.dtype == np.uint16:
        return img.astype(np.float32) / 65535.0
    if img.dtype == bool:
        return img.astype(np.float32)
    out = img.astype(np.float32)
    if not np.isfinite(out).all():
        raise ValueError("image contains NaN or inf")
    return out


def to_uint8(img: np.ndarray) -> np.ndarray:
    """``uint8`` view of an image in the contract's scale (floats 0–1 are scaled and clipped)."""
    if img.dtype == np.uint8:
        return img
    return np.clip(np.rint(to_float(img) * 255.0), 0, 255).astype(np.uint8)


def stack_if_uniform(images: Sequence[np.ndarray]) -> np.ndarray | list[np.ndarray]:
    """One array when every image has the same shape and dtype, else the list."""
    first = images[0]
    if all(img.shape == first.shape and img.dtype == first.dtype for img in images):
        return np.stack(images)
    return list(images)
