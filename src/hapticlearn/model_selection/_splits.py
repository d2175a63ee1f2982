"""Object-held-out splitting and the guard that no object straddles train and test.

Every trial of an object shares its labels, so a trial-level split lets a model recognise the
object instead of its properties. hapticlearn splits by object by default.
"""

from __future__ import annotations

import numpy as np
from sklearn.model_selection import GroupShuffleSplit
from sklearn.utils import check_random_state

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


def object_train_test_split(groups, *, test_size: float = 0.25, stratify=None, random_state=None):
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
    rng = check_random_state(random_state)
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
        if not len(test):
            raise ValueError("stratify: no class has 2 objects, so none can be held out with one left in train")
    check_object_disjoint(groups[train], groups[test])
    return train, test


# -- splitters (issue 6) -------------------------------------------------------------------------------------------
#
# Every splitter follows scikit-learn's API: ``split(X, y=None, groups=None)`` yields ``(train, test)`` index arrays and
# ``get_n_splits`` says how many. ``groups`` is the object id of every trial (``TrialSet.groups``); when ``X`` is a
# TrialSet and ``groups`` is omitted, its groups are used. The class attribute ``allows_object_overlap`` says whether a
# protocol deliberately lets an object straddle train and test (only the within-object protocol of paper 000 and a
# predefined split that ships straddling objects do); otherwise every fold passes :func:`check_object_disjoint`.

__all__ += [
    "AdjectiveStratifiedObjectSplit",
    "CategoryCoveringObjectSplit",
    "ObjectGroupKFold",
    "ObjectStratifiedGroupKFold",
    "LeaveOneObjectOut",
    "PredefinedObjectSplit",
    "RepeatedObjectShuffleSplit",
    "TrainValTestObjectSplit",
    "WithinObjectKFold",
    "WithinObjectTrialSplit",
    "check_split",
    "split_manifest",
]


def _groups_of(X, groups) -> np.ndarray:
    if groups is None:
        groups = getattr(X, "groups", None)
    if groups is None:
        raise ValueError("the 'groups' parameter (object id of every trial) should not be None")
    groups = np.asarray(groups)
    if groups.ndim != 1:
        raise ValueError(f"groups must be 1-D, got shape {groups.shape}")
    if X is not None and hasattr(X, "__len__") and len(X) != len(groups):
        raise ValueError(f"X has {len(X)} trials but groups has {len(groups)} entries")
    return groups


def _object_labels(groups: np.ndarray, y, what: str) -> dict:
    """One label per object; an error names the object whose trials disagree."""
    if y is None:
        raise ValueError(f"{what} needs y (one object-level label per trial)")
    y = np.asarray(y)
    if y.ndim != 1:
        raise ValueError(f"{what} needs a 1-D y; got shape {y.shape} (pick one label column)")
    if len(y) != len(groups):
        raise ValueError(f"y has {len(y)} entries but groups has {len(groups)}")
    out: dict = {}
    for g, label in zip(groups.tolist(), y.tolist()):
        if out.setdefault(g, label) != label:
            raise ValueError(f"object {g!r} has trials with different labels ({out[g]!r}, {label!r})")
    return out


def check_split(splitter, groups, train, test) -> list:
    """Guard one fold: objects may straddle only if ``splitter.allows_object_overlap``; returns those that do."""
    groups = np.asarray(groups)
    if getattr(splitter, "allows_object_overlap", False):
        return sorted(set(groups[train].tolist()) & set(groups[test].tolist()))
    check_object_disjoint(groups[train], groups[test])
    return []


class _ObjectSplitter:
    """Base: subclasses implement ``_iter(X, y, groups)``; ``split`` adds the guard."""

    allows_object_overlap = False
    protocol = ""

    def split(self, X=None, y=None, groups=None):
        groups = _groups_of(X, groups)
        for train, test in self._iter(X, y, groups):
            train, test = np.sort(np.asarray(train, dtype=int)), np.sort(np.asarray(test, dtype=int))
            if not len(train) or not len(test):
                raise ValueError(f"{type(self).__name__} produced an empty train or test side")
            check_split(self, groups, train, test)
            yield train, test

    def _iter(self, X, y, groups):  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if not k.endswith("_"))
        return f"{type(self).__name__}({params})"


class ObjectGroupKFold(_ObjectSplitter):
    """K folds of whole objects (scikit-learn's GroupKFold, shuffled by ``random_state``)."""

    protocol = "group k-fold by object"

    def __init__(self, n_splits: int = 5, *, random_state=None):
        self.n_splits = n_splits
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_splits

    def _iter(self, X, y, groups):
        objects = np.unique(groups)
        if self.n_splits < 2:
            raise ValueError(f"n_splits must be at least 2, got {self.n_splits}")
        if self.n_splits > len(objects):
            raise ValueError(f"cannot have n_splits={self.n_splits} greater than the number of objects: {len(objects)}")
        order = check_random_state(self.random_state).permutation(objects)
        for fold in np.array_split(order, self.n_splits):
            mask = np.isin(groups, fold)
            yield np.flatnonzero(~mask), np.flatnonzero(mask)


class ObjectStratifiedGroupKFold(_ObjectSplitter):
    """K folds of whole objects with each class's share kept (scikit-learn's StratifiedGroupKFold).

    Object-level ``y`` (one class per object). Classes with fewer objects than folds trigger
    scikit-learn's warning and appear in only some test folds.
    """

    protocol = "stratified group k-fold by object"

    def __init__(self, n_splits: int = 5, *, shuffle: bool = True, random_state=None):
        self.n_splits = n_splits
        self.shuffle = shuffle
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_splits

    def _iter(self, X, y, groups):
        from sklearn.model_selection import StratifiedGroupKFold

        _object_labels(groups, y, type(self).__name__)
        n_objects = len(np.unique(groups))
        if self.n_splits > n_objects:
            raise ValueError(f"cannot have n_splits={self.n_splits} greater than the number of objects: {n_objects}")
        rs = self.random_state if self.shuffle else None
        skf = StratifiedGroupKFold(self.n_splits, shuffle=self.shuffle, random_state=rs)
        yield from skf.split(np.zeros(len(groups)), np.asarray(y), groups)


class LeaveOneObjectOut(_ObjectSplitter):
    """Every object is the test set once."""

    protocol = "leave-one-object-out"

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return len(np.unique(_groups_of(X, groups)))

    def _iter(self, X, y, groups):
        objects = np.unique(groups)
        if len(objects) < 2:
            raise ValueError(f"leave-one-object-out needs at least 2 objects, got {len(objects)}")
        for obj in objects:
            mask = groups == obj
            yield np.flatnonzero(~mask), np.flatnonzero(mask)


class RepeatedObjectShuffleSplit(_ObjectSplitter):
    """Repeated random object splits: the "simulations" of paper 002."""

    protocol = "repeated random object split"

    def __init__(self, n_repeats: int = 10, *, test_size: float = 0.25, random_state=None):
        self.n_repeats = n_repeats
        self.test_size = test_size
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_repeats

    def _iter(self, X, y, groups):
        if not 0 < self.test_size < 1:
            raise ValueError(f"test_size must be in (0, 1), got {self.test_size}")
        splitter = GroupShuffleSplit(n_splits=self.n_repeats, test_size=self.test_size, random_state=self.random_state)
        yield from splitter.split(np.zeros(len(groups)), groups=groups)


class CategoryCoveringObjectSplit(_ObjectSplitter):
    """Random object split with every category in test and in train (paper 001's protocol).

    For each category with ``n >= 2`` objects, ``max(1, round(test_size * n))`` objects (at most
    ``n - 1``) go to test; a category with a single object stays in train and is reported.
    """

    protocol = "random object split, every category in test"

    def __init__(self, *, test_size: float = 0.25, n_repeats: int = 1, random_state=None):
        self.test_size = test_size
        self.n_repeats = n_repeats
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_repeats

    def _iter(self, X, y, groups):
        label_of = _object_labels(groups, y, type(self).__name__)
        if not 0 < self.test_size < 1:
            raise ValueError(f"test_size must be in (0, 1), got {self.test_size}")
        by_label: dict = {}
        for obj, label in label_of.items():
            by_label.setdefault(label, []).append(obj)
        self.uncovered_categories_ = sorted(str(k) for k, v in by_label.items() if len(v) < 2)
        rng = check_random_state(self.random_state)
        for _ in range(self.n_repeats):
            test_objects = []
            for label in sorted(by_label, key=str):
                members = rng.permutation(sorted(by_label[label], key=str))
                if len(members) < 2:
                    continue
                n_test = min(max(1, int(round(self.test_size * len(members)))), len(members) - 1)
                test_objects.extend(members[:n_test].tolist())
            mask = np.isin(groups, test_objects)
            yield np.flatnonzero(~mask), np.flatnonzero(mask)


class AdjectiveStratifiedObjectSplit(CategoryCoveringObjectSplit):
    """Per-adjective split of paper 004: 1/3 of the positive and 1/3 of the negative objects in test.

    ``y`` is one adjective's 0/1 label per trial; positives and negatives are split separately, so
    both appear on both sides whenever there are at least two objects of each.
    """

    protocol = "per-adjective stratified object split (2/3 train, 1/3 test)"
    #: Evaluate each label of a multilabel target on its own splits (``for_label``).
    per_label = True

    def for_label(self, j: int) -> AdjectiveStratifiedObjectSplit:
        """The splitter of label ``j``: this one, applied to that label's 0/1 column."""
        return self

    def __init__(self, *, test_size: float = 1 / 3, n_repeats: int = 1, random_state=None):
        super().__init__(test_size=test_size, n_repeats=n_repeats, random_state=random_state)

    def _iter(self, X, y, groups):
        if y is not None and not np.isin(np.unique(np.asarray(y)), (0, 1)).all():
            raise ValueError("AdjectiveStratifiedObjectSplit needs a 0/1 y (one adjective)")
        yield from super()._iter(X, y, groups)


class WithinObjectTrialSplit(_ObjectSplitter):
    """Per-object trial split at ``test:train`` ratio with repeats (paper 000's 1:9 and 1:7 partitions).

    **Objects straddle train and test by design**: every object contributes trials to both sides, so
    the model may recognise the object rather than its properties. Results from this protocol answer
    "new touches of known objects", not "unfelt objects"; the runner records ``object_overlap: true``.
    """

    allows_object_overlap = True
    protocol = "within-object trial split (objects straddle train and test by design)"

    def __init__(self, ratio: tuple[int, int] = (1, 9), *, n_repeats: int = 5, random_state=None):
        self.ratio = ratio
        self.n_repeats = n_repeats
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_repeats

    def _iter(self, X, y, groups):
        n_test_parts, n_train_parts = self.ratio
        if n_test_parts < 1 or n_train_parts < 1:
            raise ValueError(f"ratio must be two positive integers (test, train), got {self.ratio}")
        fraction = n_test_parts / (n_test_parts + n_train_parts)
        rng = check_random_state(self.random_state)
        members = {g: np.flatnonzero(groups == g) for g in np.unique(groups)}
        for g, idx in members.items():
            if len(idx) < 2:
                raise ValueError(f"object {g!r} has {len(idx)} trial; a within-object split needs at least 2")
        for _ in range(self.n_repeats):
            test = []
            for idx in members.values():
                n_test = min(max(1, int(round(fraction * len(idx)))), len(idx) - 1)
                test.extend(rng.permutation(idx)[:n_test].tolist())
            mask = np.zeros(len(groups), dtype=bool)
            mask[test] = True
            yield np.flatnonzero(~mask), np.flatnonzero(mask)


class WithinObjectKFold(_ObjectSplitter):
    """K folds of every object's trials: stratified k-fold with the object as the class (paper 003's 10-fold CV).

    Every trial is tested exactly once, and every object has about ``1 / n_splits`` of its trials in each test
    fold. **Objects straddle train and test by design**, as in :class:`WithinObjectTrialSplit` (which draws
    repeated random partitions instead): use it only where the object itself is the class.
    """

    allows_object_overlap = True
    protocol = "within-object k-fold over trials (objects straddle train and test by design)"

    def __init__(self, n_splits: int = 10, *, random_state=None):
        self.n_splits = n_splits
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_splits

    def _iter(self, X, y, groups):
        from sklearn.model_selection import StratifiedKFold

        if self.n_splits < 2:
            raise ValueError(f"n_splits must be at least 2, got {self.n_splits}")
        objects, counts = np.unique(groups, return_counts=True)
        if counts.min() < self.n_splits:
            fewest = objects[counts.argmin()].item()
            raise ValueError(f"object {fewest!r} has {counts.min()} trials, fewer than n_splits={self.n_splits}")
        skf = StratifiedKFold(self.n_splits, shuffle=True, random_state=self.random_state)
        yield from skf.split(np.zeros(len(groups)), groups)


class TrainValTestObjectSplit(_ObjectSplitter):
    """Object-disjoint train/validation/test (paper 003's 80/10/10 with early stopping on validation).

    ``split`` yields ``(train, test)`` like any splitter, ``train`` including the validation objects;
    :meth:`split3` yields ``(train, val, test)``: fit on ``train``, stop early on ``val``, report on ``test``.
    With ``n_splits > 1`` the test objects rotate as in k-fold (paper 003's 10-fold repetition) and the
    validation objects are drawn from the rest.
    """

    protocol = "object-disjoint train/validation/test"

    def __init__(
        self, *, val_size: float = 0.1, test_size: float = 0.1, n_splits: int = 1, random_state=None
    ):
        self.val_size = val_size
        self.test_size = test_size
        self.n_splits = n_splits
        self.random_state = random_state

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        return self.n_splits

    def split3(self, X=None, y=None, groups=None):
        groups = _groups_of(X, groups)
        objects = np.unique(groups)
        if not (0 < self.val_size < 1 and 0 < self.test_size < 1 and self.val_size + self.test_size < 1):
            raise ValueError(f"need 0 < val_size, test_size and their sum < 1; got {self.val_size}, {self.test_size}")
        if len(objects) < 3:
            raise ValueError(f"a train/validation/test split needs at least 3 objects, got {len(objects)}")
        if self.n_splits < 1 or self.n_splits > len(objects):
            raise ValueError(
                f"n_splits must be between 1 and the number of objects ({len(objects)}), got {self.n_splits}"
            )
        rng = check_random_state(self.random_state)
        order = rng.permutation(objects)
        n_test = max(1, int(round(self.test_size * len(objects))))
        n_val = max(1, int(round(self.val_size * len(objects))))
        if self.n_splits > 1:
            test_folds = np.array_split(order, self.n_splits)
        else:
            test_folds = [order[:n_test]]
        for test_objects in test_folds:
            rest = rng.permutation(np.setdiff1d(order, test_objects))
            val_objects = rest[: min(n_val, len(rest) - 1)]
            test = np.flatnonzero(np.isin(groups, test_objects))
            val = np.flatnonzero(np.isin(groups, val_objects))
            train = np.flatnonzero(~np.isin(groups, np.concatenate([test_objects, val_objects])))
            if not len(val) or not len(train):
                raise ValueError(
                    f"{len(test_objects)} test object(s) of {len(objects)} leave too few for both a training and a "
                    "validation object; lower n_splits or test_size"
                )
            check_object_disjoint(groups[train], groups[val])
            check_object_disjoint(np.concatenate([groups[train], groups[val]]), groups[test])
            yield train, val, test

    def _iter(self, X, y, groups):
        for train, val, test in self.split3(X, y, groups):
            yield np.concatenate([train, val]), test


class PredefinedObjectSplit(_ObjectSplitter):
    """Splits shipped with a dataset: ``test_folds[i]`` is the fold in which trial ``i`` is tested (-1: never).

    Pass ``allow_object_overlap=True`` only for a shipped split known to divide an object's trials
    (three Penn adjectives split one object's runs 5/5); the straddling objects are then listed in
    ``straddling_objects_`` and in the runner's results instead of raising. A 2-D ``test_folds``
    ``(n_trials, n_labels)`` holds one split per label (Penn's per-adjective splits): :class:`Evaluation`
    then evaluates every label on its own splits (``per_label``, ``for_label(j)``), and
    ``allow_object_overlap`` may be one bool per label.
    """

    protocol = "predefined split shipped with the dataset"

    def __init__(self, test_folds, *, allow_object_overlap=False):
        self.test_folds = test_folds
        self.allow_object_overlap = allow_object_overlap

    @property
    def per_label(self) -> bool:
        return np.ndim(self.test_folds) == 2

    @property
    def allows_object_overlap(self) -> bool:  # type: ignore[override]
        return bool(np.any(self.allow_object_overlap))

    def for_label(self, j: int) -> PredefinedObjectSplit:
        """The 1-D split of label ``j`` of a per-label split."""
        if not self.per_label:
            raise ValueError("for_label needs a 2-D test_folds (one split per label)")
        overlap = self.allow_object_overlap
        overlap = bool(overlap[j]) if np.ndim(overlap) else bool(overlap)
        return PredefinedObjectSplit(np.asarray(self.test_folds)[:, j], allow_object_overlap=overlap)

    def get_n_splits(self, X=None, y=None, groups=None) -> int:
        folds = np.asarray(self.test_folds)
        return len(np.unique(folds[folds >= 0]))

    def _iter(self, X, y, groups):
        folds = np.asarray(self.test_folds)
        if folds.ndim != 1:
            raise ValueError("a per-label split (2-D test_folds) is split one label at a time: use for_label(j)")
        if folds.shape != groups.shape:
            raise ValueError(f"test_folds has {folds.shape[0]} entries but there are {len(groups)} trials")
        self.straddling_objects_ = []
        for fold in np.unique(folds[folds >= 0]):
            test = np.flatnonzero(folds == fold)
            train = np.flatnonzero(folds != fold)
            self.straddling_objects_.append(sorted(set(groups[train].tolist()) & set(groups[test].tolist())))
            yield train, test


def split_manifest(splitter, X=None, y=None, groups=None, *, folds=None, trial_ids=None) -> list[dict]:
    """JSON-ready list of folds: sizes, train/test object ids **and trial ids**, and any straddling objects.

    Pass ``folds`` (the ``(train, test)`` pairs already drawn) to describe exactly those instead of splitting again.
    ``trial_ids`` defaults to ``X.trial_ids`` when ``X`` is a TrialSet, else to the trial positions.
    """
    groups = _groups_of(X, groups)
    if trial_ids is None:
        trial_ids = getattr(X, "trial_ids", None)
    trial_ids = np.arange(len(groups)) if trial_ids is None else np.asarray(trial_ids)
    if len(trial_ids) != len(groups):
        raise ValueError(f"trial_ids has {len(trial_ids)} entries but groups has {len(groups)}")
    if folds is None:
        folds = splitter.split(X, y, groups)
    out = []
    for i, (train, test) in enumerate(folds):
        train_objects, test_objects = set(groups[train].tolist()), set(groups[test].tolist())
        out.append(
            {
                "fold": i,
                "train_objects": sorted(train_objects, key=str),
                "test_objects": sorted(test_objects, key=str),
                "train_trials": trial_ids[train].tolist(),
                "test_trials": trial_ids[test].tolist(),
                "n_train": len(train),
                "n_test": len(test),
                "straddling_objects": sorted(train_objects & test_objects, key=str),
            }
        )
    return out
