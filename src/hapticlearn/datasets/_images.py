"""A lazily decoded image file: the ``LazyArray`` of :mod:`hapticlearn._trial` for JPEG/PNG files."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["LazyImage"]

_MODES = {"L": ((), np.uint8), "RGB": ((3,), np.uint8), "RGBA": ((4,), np.uint8), "I;16": ((), np.uint16)}


def _pil_image() -> Any:
    try:
        from PIL import Image
    except ImportError as err:  # pragma: no cover - Pillow comes with the vision/plot extras
        raise ImportError(
            "reading image files needs Pillow: pip install 'hapticlearn[vision]' (or pip install pillow)"
        ) from err
    return Image


class LazyImage:
    """An image file read only when :meth:`load` is called.

    The shape and dtype come from the file header (or are given), so a dataset of thousands of
    photos costs no memory until its pixels are used. Picklable: it holds only the path.

    Parameters
    ----------
    path : str or path-like
        A JPEG or PNG file.
    shape : tuple of int, optional
        ``(height, width)`` or ``(height, width, channels)``; read from the header when omitted.
    dtype : numpy dtype, default=uint8
        The pixel dtype (used only with an explicit ``shape``).
    """

    __slots__ = ("path", "shape", "dtype")

    def __init__(self, path: str | os.PathLike, shape: tuple[int, ...] | None = None, dtype: Any = np.uint8) -> None:
        self.path = Path(path)
        if shape is None:
            shape, dtype = self._header()
        self.shape = tuple(int(s) for s in shape)
        self.dtype = np.dtype(dtype)

    def _header(self) -> tuple[tuple[int, ...], Any]:
        with _pil_image().open(self.path) as im:
            if im.mode not in _MODES:
                raise ValueError(f"{self.path}: unsupported image mode {im.mode!r}")
            extra, dtype = _MODES[im.mode]
            width, height = im.size
        return (height, width, *extra), dtype

    def load(self) -> np.ndarray:
        """Decode the file; the array must have the announced shape and dtype."""
        with _pil_image().open(self.path) as im:
            data = np.asarray(im)
        if data.shape != self.shape or data.dtype != self.dtype:
            raise ValueError(
                f"{self.path}: decoded image has shape {data.shape} and dtype {data.dtype}, "
                f"expected {self.shape} and {self.dtype}"
            )
        return data

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        data = self.load()
        return data if dtype is None else data.astype(dtype)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, LazyImage):
            return NotImplemented
        return self.path == other.path and self.shape == other.shape and self.dtype == other.dtype

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"<LazyImage {self.path.name} {self.shape} {self.dtype}>"
