"""Test helper: writing pickles as the Penn files are, and crafted numpy states, for the unpickler's tests.

Shared by ``test_datasets_safe_pickle.py`` (hand-picked malformed states) and ``test_fuzz_pickle.py`` (generated
ones), so both attack the loader with byte-for-byte the same construction.
"""

from __future__ import annotations

import io
import pickle
from typing import Any

import numpy as np

try:
    from numpy._core.multiarray import _reconstruct
except ImportError:  # pragma: no cover - numpy 1.x
    from numpy.core.multiarray import _reconstruct

__all__ = ["Reduce", "array_pickle", "crafted_dtype", "penn_dumps"]


class Reduce:
    """Pickles as ``func(*args)`` then ``BUILD state``: how a crafted file hands numpy a state of its choosing."""

    def __init__(self, func, args, state) -> None:
        self.func, self.args, self.state = func, args, state


class _PennStylePickler(pickle.Pickler):
    """Writes arrays as Python 2 numpy did: ``_reconstruct`` + a state whose data is a latin-1 str."""

    def reducer_override(self, obj):
        if isinstance(obj, Reduce):
            return obj.func, obj.args, obj.state
        if isinstance(obj, np.ndarray):
            fortran = bool(obj.flags.f_contiguous and not obj.flags.c_contiguous)
            raw = obj.tobytes(order="F" if fortran else "C").decode("latin1")
            return _reconstruct, (np.ndarray, (0,), "b"), (1, obj.shape, obj.dtype, fortran, raw)
        return NotImplemented


def penn_dumps(obj, protocol: int = 2) -> bytes:
    """``obj`` pickled as the Penn files are (Python 2 names, arrays through ``_reconstruct``)."""
    buf = io.BytesIO()
    _PennStylePickler(buf, protocol=protocol).dump(obj)
    return buf.getvalue().replace(b"cnumpy._core.multiarray\n_reconstruct\n", b"cnumpy.core.multiarray\n_reconstruct\n")


def crafted_dtype(spec, state) -> Reduce:
    """``numpy.dtype(spec, False, True)`` then ``__setstate__(state)``: any dtype state a file may claim."""
    return Reduce(np.dtype, (spec, False, True), state)


def array_pickle(state: tuple[Any, ...]) -> bytes:
    """A pickled ``_reconstruct(ndarray, (0,), 'b')`` given the array state ``state`` (version, shape, dtype, ...)."""
    return penn_dumps(Reduce(_reconstruct, (np.ndarray, (0,), "b"), state))
