"""`MultimodalArrays`: named arrays that share their first axis, so scikit-learn can slice them by case.

Fusion, deep fusion, multitask nets and Corradi's touch sequences take several inputs per case (touch signals,
a photo, k touches). One object holds them: ``X["touch"]`` is one array, ``X[idx]`` selects cases of every
array at once, exactly as ``cross_validate`` and :class:`~hapticlearn.evaluation.Evaluation` index inputs.
A missing modality of a case is a row of NaN (float arrays) or ``None`` (object arrays), as before.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

__all__ = ["MultimodalArrays"]


class MultimodalArrays(Mapping):
    """Named arrays (``name -> array of shape (n_cases, ...)``) indexed together by case.

    Parameters
    ----------
    arrays : mapping of str to array-like
        Every array has ``n_cases`` rows. Object arrays (ragged inputs, images of different sizes) are kept as
        they are.

    Examples
    --------
    >>> import numpy as np
    >>> X = MultimodalArrays({"touch": np.zeros((4, 2, 10)), "vision": np.ones((4, 8))})
    >>> len(X), X[[0, 2]]["touch"].shape
    (4, (2, 2, 10))
    """

    def __init__(self, arrays: Mapping[str, Any]):
        if not arrays:
            raise ValueError("MultimodalArrays needs at least one array")
        data: dict[str, np.ndarray] = {}
        n = None
        for name, value in arrays.items():
            arr = value if isinstance(value, np.ndarray) else _as_array(value)
            if arr.ndim == 0:
                raise ValueError(f"MultimodalArrays: {name!r} is a scalar, not one row per case")
            if n is None:
                n = len(arr)
            elif len(arr) != n:
                raise ValueError(f"MultimodalArrays: {name!r} has {len(arr)} cases, the others {n}")
            data[str(name)] = arr
        self._arrays = data
        self._n = int(n)

    # -- Mapping of the modalities -----------------------------------------------------------------------
    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __contains__(self, name: object) -> bool:
        return name in self._arrays

    @property
    def shape(self) -> tuple[int]:
        """``(n_cases,)``; lets scikit-learn index it like an array."""
        return (self._n,)

    @property
    def modalities(self) -> list[str]:
        """The names of the arrays, in order."""
        return list(self._arrays)

    # -- cases -----------------------------------------------------------------------------------------
    def __len__(self) -> int:
        """The number of cases (not of modalities): what scikit-learn's splitters count."""
        return self._n

    def __getitem__(self, key):
        """``X["touch"]``: one array; ``X[idx]`` (int array, slice, bool mask, ``(idx, ...)``): those cases."""
        if isinstance(key, str):
            try:
                return self._arrays[key]
            except KeyError:
                raise KeyError(f"no modality {key!r}; this input has {self.modalities}") from None
        if isinstance(key, tuple) and len(key) == 2 and key[1] is Ellipsis:  # scikit-learn's X[idx, ...]
            key = key[0]
        if isinstance(key, (int, np.integer)):
            key = [int(key)]
        return MultimodalArrays({name: arr[key] for name, arr in self._arrays.items()})

    def available(self, name: str) -> np.ndarray:
        """Boolean mask of the cases that have modality ``name`` (not a NaN row, not ``None``)."""
        arr = self[name]
        if arr.dtype == object:
            return np.array([v is not None for v in arr])
        if arr.dtype.kind == "f":
            return ~np.isnan(arr.reshape(len(arr), -1)).all(axis=1)
        return np.ones(len(arr), dtype=bool)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, MultimodalArrays) or self.modalities != other.modalities:
            return False
        return all(np.array_equal(self[k], other[k], equal_nan=self[k].dtype.kind == "f") for k in self)

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        parts = ", ".join(f"{k}: {tuple(v.shape)}" for k, v in self._arrays.items())
        return f"<MultimodalArrays | {self._n} cases | {parts}>"


def _as_array(value: Any) -> np.ndarray:
    """An array of ``value``; a list of unequal rows (or with ``None``) becomes a 1-D object array."""
    try:
        arr = np.asarray(value)
        if arr.dtype != object:
            return arr
    except ValueError:
        pass
    out = np.empty(len(value), dtype=object)
    for i, v in enumerate(value):
        out[i] = v
    return out
