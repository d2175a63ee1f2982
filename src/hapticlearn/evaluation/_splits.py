"""Object-held-out splitting and the guard that no object straddles train and test.

Every trial of an object shares its labels, so a trial-level split lets a model recognise the
object instead of its properties. hapticlearn splits by object by default.
"""

from __future__ import annotations

import numpy as np
from sklearn.model_selection import GroupShuffleSplit

__all__ = ["ObjectOverlapError", "check_object_disjoint", "object_train_test_split"]


class ObjectOverlapError(ValueError):
    """Raised when an object has trials on both sides of a split."""


def check_object_disjoint(train_groups, test_groups) -> None:
    """Raise :class:`ObjectOverlapError` if any object id appears in both ``train_groups`` and ``test_groups``."""
    shared = sorted(set(np.asarray(train_groups).tolist()) & set(np.asarray(test_groups).tolist()))
    if shared:
        raise ObjectOverlapError(
            f"{len(shared)} object(s) straddle train and test: {shared[:10]}; results would be leaky"
        )


def object_train_test_split(groups, *, test_size: float = 0.25, stratify=None, random_state: int | None = None):
    """Indices ``(train, test)`` with every object entirely on one side.

    Parameters
    ----------
    groups : array-like of shape (n_trials,)
        Object id of every trial (``TrialSet.groups``).
    test_size : float, default=0.25
        Fraction of *objects* held out.
    stratify : array-like of shape (n_trials,), optional
        A single-label target: then every class with at least two objects has one in test and one
        in train, as far as the object counts allow.
    random_state : int, optional
        Seed.
    """
    groups = np.asarray(groups)
    objects = np.unique(groups)
    if len(objects) < 2:
        raise ValueError(f"need at least 2 objects to hold one out, got {len(objects)}")
    if not 0 < test_size < 1:
        raise ValueError(f"test_size must be in (0, 1), got {test_size}")
    rng = np.random.default_rng(random_state)
    if stratify is None:
        splitter = GroupShuffleSplit(n_splits=1, test_size=test_size, random_state=random_state)
        train, test = next(splitter.split(groups, groups=groups))
    else:
        stratify = np.asarray(stratify)
        label_of = {}
        for g, label in zip(groups, stratify):
            if label_of.setdefault(g, label) != label:
                raise ValueError(f"object {g!r} has trials with different labels; cannot stratify by object")
        test_objects = []
        for label in np.unique(stratify):
            members = rng.permutation([g for g in objects if label_of[g] == label])
            n_test = int(round(test_size * len(members)))
            n_test = min(max(n_test, 1 if len(members) >= 2 else 0), len(members) - 1)
            test_objects.extend(members[:n_test])
        mask = np.isin(groups, test_objects)
        train, test = np.flatnonzero(~mask), np.flatnonzero(mask)
    check_object_disjoint(groups[train], groups[test])
    return train, test
