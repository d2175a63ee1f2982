"""Splitters of paired test cases with training samples drawn per object: paper 002's "simulations".

Corradi et al. train each modality on its own unpaired samples (photos; single touches) and test on *cases*
that pair one photo with a few touches of the same object. Here every row of ``X`` (a
:class:`~hapticlearn.MultimodalArrays`) is one of three kinds, read from which modalities it has:

* a **case**: every modality present (a photo and a touch sequence): only ever tested;
* a **training sample** of modality ``m``: only ``m`` present (one photo, or one touch): only ever trained on;
* rows with no modality are never used.

``units`` names the recordings each row is made of (a photo id, touch trial ids); a training sample that shares
a recording with a test case of the fold is never drawn.
Training samples are drawn per object: ``n_train`` per object, or a total ``budget`` spread as evenly as
possible over the training objects (random objects get the remainder) — the learning-efficiency draws of
paper 002's Fig. 8.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sklearn.utils import check_random_state

from ._splits import _ObjectSplitter

__all__ = ["LeaveOneSetOutCases", "WithinSetCases", "balanced_counts"]


def balanced_counts(n_total: int, n_objects: int, rng) -> np.ndarray:
    """``n_total`` spread over ``n_objects``: each gets ``n_total // n_objects``, random ones one more."""
    if n_objects < 1 or n_total < 0:
        raise ValueError(f"need n_objects >= 1 and n_total >= 0, got {n_objects} and {n_total}")
    base, extra = divmod(int(n_total), int(n_objects))
    counts = np.full(n_objects, base)
    counts[check_random_state(rng).choice(n_objects, size=extra, replace=False)] += 1
    return counts


class _CaseSplit(_ObjectSplitter):
    """Shared machinery: row kinds, units, per-object draws of training samples."""

    def __init__(self, sets, *, n_train=None, budget=None, units=None, n_repeats=1, random_state=None):
        self.sets = sets
        self.n_train = n_train
        self.budget = budget
        self.units = units
        self.n_repeats = n_repeats
        self.random_state = random_state

    def __repr__(self) -> str:
        def short(v):
            return f"<{len(v)} rows>" if v is not None and not isinstance(v, (int, str, Mapping)) else repr(v)

        return (
            f"{type(self).__name__}(sets={short(self.sets)}, n_train={self.n_train!r}, budget={self.budget!r}, "
            f"units={short(self.units)}, n_repeats={self.n_repeats}, random_state={self.random_state!r})"
        )

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_repeats * len(np.unique(np.asarray(self.sets)))

    # -- checks and row kinds --------------------------------------------------------------------------------
    def _prepare(self, X, groups):
        if not isinstance(X, Mapping) or not hasattr(X, "available"):
            raise TypeError(f"{type(self).__name__} needs X as MultimodalArrays, got {type(X).__name__}")
        n = len(groups)
        sets = np.asarray(self.sets)
        if sets.shape != (n,):
            raise ValueError(f"sets has {sets.shape} entries, X has {n} rows")
        for g in np.unique(groups):
            if len(np.unique(sets[groups == g])) != 1:
                raise ValueError(f"sets: object {g!r} is in more than one set")
        if self.n_train is not None and self.budget is not None:
            raise ValueError("give n_train (per object) or budget (in total), not both")
        counts = self.n_train if self.budget is None else self.budget
        if counts is not None and (not isinstance(counts, Mapping) or set(counts) - set(X)):
            raise ValueError(f"n_train / budget must map modalities of X {list(X)} to counts, got {counts!r}")
        if self.n_repeats < 1:
            raise ValueError(f"n_repeats must be at least 1, got {self.n_repeats}")
        have = np.column_stack([X.available(m) for m in X])
        kind = np.full(n, "", dtype=object)
        kind[have.all(axis=1)] = "case"
        for j, m in enumerate(X):
            kind[have[:, j] & (have.sum(axis=1) == 1)] = m
        units = [()] * n if self.units is None else [tuple(u) for u in self.units]
        if len(units) != n:
            raise ValueError(f"units has {len(units)} entries, X has {n} rows")
        return sets, kind, units, list(X)

    def _draw(self, rows: np.ndarray, n: int | None, rng, what: str) -> np.ndarray:
        if n is None:
            return rows
        if n > len(rows):
            raise ValueError(f"cannot draw {n} {what} from an object that has {len(rows)}")
        return rng.permutation(rows)[:n]

    def _train(self, objects, kind, groups, modalities, rng, exclude: set) -> np.ndarray:
        """Training samples of ``objects``, per modality: ``n_train`` each, or ``budget`` spread evenly."""
        out = []
        for m in modalities:
            if self.budget is not None:
                counts = balanced_counts(self.budget.get(m, 0), len(objects), rng)
            else:
                counts = [None if self.n_train is None else self.n_train.get(m)] * len(objects)
            for obj, n in zip(objects, counts):
                rows = np.flatnonzero((kind == m) & (groups == obj))
                rows = np.asarray([r for r in rows if not exclude & set(self._units[r])], dtype=int)
                out.append(self._draw(rows, n, rng, f"{m} samples"))
        return np.concatenate(out) if out else np.empty(0, dtype=int)

    def _iter(self, X, y, groups):
        sets, kind, self._units, modalities = self._prepare(X, groups)
        rng = check_random_state(self.random_state)
        for _ in range(self.n_repeats):
            for k in np.unique(sets):
                yield self._fold(sets == k, sets, kind, groups, modalities, rng)


class LeaveOneSetOutCases(_CaseSplit):
    """Hold out one set of objects at a time (paper 002's class task: one instance of every class).

    Fold ``k`` tests every case of the objects of set ``k`` and trains on samples of the objects of the other
    sets, drawn per object (``n_train``) or within a total ``budget``; objects never straddle. ``n_repeats``
    repeats the rotation with fresh draws (``get_n_splits`` = ``n_repeats`` x number of sets).

    Parameters
    ----------
    sets : array-like of shape (n_rows,)
        Set of every row's object (VT60: the instance number within the class).
    n_train : mapping of modality to int, optional
        Training samples per object and modality (default all).
    budget : mapping of modality to int, optional
        Training samples per modality in total, spread evenly over the training objects.
    units : sequence of tuples, optional
        The recordings every row is made of; training samples sharing one with a test case are not drawn.
    n_repeats : int, default=1
    random_state : int, RandomState or None
    """

    protocol = "leave one set of objects out: cases of the held-out objects tested, samples of the others drawn"

    def _fold(self, in_set, sets, kind, groups, modalities, rng):
        test = np.flatnonzero(in_set & (kind == "case"))
        exclude = {u for r in test for u in self._units[r]}
        train_objects = np.unique(groups[~in_set])
        return self._train(train_objects, kind, groups, modalities, rng, exclude), test


class WithinSetCases(_CaseSplit):
    """New samples of known objects within one set at a time (paper 002's instance task, 10 objects).

    Fold ``k`` uses the objects of set ``k`` only. Per object, ``n_train["<first modality>"]`` training samples
    of the first modality of ``X`` (the photos) are drawn; the cases that share no recording with them are
    tested; samples of the other modalities sharing no recording with those cases are drawn for training.
    **Objects straddle train and test by design** (never a recording): results answer "new photos and touches
    of known objects". ``units`` is required.

    Parameters
    ----------
    sets, n_train, budget, units, n_repeats, random_state
        As in :class:`LeaveOneSetOutCases`.
    """

    allows_object_overlap = True
    protocol = "within-set new cases of known objects (objects straddle train and test by design, recordings never)"

    def _fold(self, in_set, sets, kind, groups, modalities, rng):
        if self.units is None:
            raise ValueError("WithinSetCases needs units (the recordings of every row) to keep them out of test")
        objects = np.unique(groups[in_set])
        first, rest = modalities[0], modalities[1:]
        anchor = self._select(first, objects, kind, groups, rng)
        anchor_units = {u for r in anchor for u in self._units[r]}
        test = np.flatnonzero(in_set & (kind == "case"))
        test = np.asarray([r for r in test if not anchor_units & set(self._units[r])], dtype=int)
        exclude = {u for r in test for u in self._units[r]}
        return np.concatenate([anchor, self._train(objects, kind, groups, rest, rng, exclude)]), test

    def _select(self, modality, objects, kind, groups, rng) -> np.ndarray:
        saved = self.n_train if self.budget is None else self.budget
        if saved is None or modality not in saved:
            raise ValueError(f"WithinSetCases needs n_train or budget for {modality!r}: the rest is tested")
        return self._train(objects, kind, groups, [modality], rng, set())

