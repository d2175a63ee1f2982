"""Protocols the benchmark needs beyond the tasks' defaults: repeated object-grouped k-fold."""

from __future__ import annotations

import numpy as np

from ..model_selection import ObjectGroupKFold, check_split

__all__ = ["RepeatedObjectGroupKFold"]


class RepeatedObjectGroupKFold:
    """``n_repeats`` rounds of :class:`~hapticlearn.model_selection.ObjectGroupKFold`, each with a fresh shuffle.

    Every trial is tested once per round; no object is ever on both sides of a fold.
    """

    allows_object_overlap = False

    def __init__(self, n_splits: int = 5, *, n_repeats: int = 2, random_state=None):
        self.n_splits = n_splits
        self.n_repeats = n_repeats
        self.random_state = random_state

    @property
    def protocol(self) -> str:
        return f"object-grouped {self.n_splits}-fold CV, {self.n_repeats} repeats"

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_splits * self.n_repeats

    def split(self, X=None, y=None, groups=None):
        if self.n_repeats < 1:
            raise ValueError(f"n_repeats must be at least 1, got {self.n_repeats}")
        seeds = np.random.SeedSequence(self.random_state or 0).generate_state(self.n_repeats)
        for seed in seeds:
            for train, test in ObjectGroupKFold(self.n_splits, random_state=int(seed)).split(X, y, groups):
                check_split(self, groups, train, test)
                yield train, test

    def __repr__(self) -> str:
        return (f"RepeatedObjectGroupKFold(n_splits={self.n_splits}, n_repeats={self.n_repeats}, "
                f"random_state={self.random_state!r})")
