"""A restricted unpickler for the Penn PHAC-2 feature pickles (Python 2, protocol 2).

Unpickling calls whatever callable a pickle names, so an ordinary ``pickle.load`` of a file from
the internet can run arbitrary code. :func:`load_penn_pickle` admits exactly the five globals the
dataset's PROVENANCE lists (found there by a static scan of every ``GLOBAL`` opcode of all 100
files) and refuses any other with :class:`UnsafePickleError`, before the global is even imported.
"""

from __future__ import annotations

import collections
import io
import os
import pickle
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["ALLOWED_GLOBALS", "RestrictedUnpickler", "UnsafePickleError", "load_penn_pickle"]

try:  # numpy >= 2 moved the module; the pickles name the old path
    from numpy._core.multiarray import _reconstruct
except ImportError:  # pragma: no cover - numpy 1.x
    from numpy.core.multiarray import _reconstruct  # type: ignore[no-redef]

#: ``(module, name)`` as written in the pickle -> the object it stands for. Nothing else loads.
ALLOWED_GLOBALS: dict[tuple[str, str], Any] = {
    ("collections", "defaultdict"): collections.defaultdict,
    ("__builtin__", "dict"): dict,
    ("numpy.core.multiarray", "_reconstruct"): _reconstruct,
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
}


class UnsafePickleError(pickle.UnpicklingError):
    """A pickle asked for a global (a class or function) outside the allow-list; nothing was run."""


class RestrictedUnpickler(pickle.Unpickler):
    """An unpickler whose ``find_class`` admits only :data:`ALLOWED_GLOBALS`.

    Names are matched exactly as written in the file (no Python 2 -> 3 renaming is applied before
    the check), and persistent ids are refused.
    """

    def __init__(self, file: io.BufferedIOBase, *, source: str = "<pickle>") -> None:
        super().__init__(file, encoding="latin1")
        self.source = source

    def find_class(self, module: str, name: str) -> Any:
        try:
            return ALLOWED_GLOBALS[(module, name)]
        except KeyError:
            allowed = ", ".join(f"{m}.{n}" for m, n in ALLOWED_GLOBALS)
            raise UnsafePickleError(
                f"{self.source}: refusing to load global {module}.{name}: only {allowed} are allowed "
                "in the Penn feature pickles. The file is not one of the published files (run "
                "`hapticlearn datasets verify phac2-penn-bolt-features`); nothing in it was executed."
            ) from None

    def persistent_load(self, pid: Any) -> Any:
        raise UnsafePickleError(f"{self.source}: refusing a persistent id {pid!r}; nothing in it was executed")


def load_penn_pickle(source: str | os.PathLike | bytes) -> Any:
    """Unpickle a Penn feature file (a path, or the bytes of one) with :class:`RestrictedUnpickler`."""
    if isinstance(source, bytes):
        return RestrictedUnpickler(io.BytesIO(source), source="<bytes>").load()
    path = Path(source)
    with open(path, "rb") as f:
        return RestrictedUnpickler(f, source=str(path)).load()
