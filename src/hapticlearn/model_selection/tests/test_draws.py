"""Case splitters of paper 002: cases tested, unpaired samples drawn per object, recordings never straddling."""

from __future__ import annotations

import numpy as np
import pytest

from hapticlearn import MultimodalArrays
from hapticlearn.model_selection import (
    LeaveOneSetOutCases,
    ObjectOverlapError,
    WithinSetCases,
    balanced_counts,
    split_manifest,
)

N_CLASSES, N_SETS, N_PHOTOS, N_TOUCHES, N_RESERVED = 3, 3, 4, 5, 2


def _rows():
    """Per object: photo rows, touch rows, one case per photo pairing it with the object's reserved touches."""
    vision, touch, groups, sets, units = [], [], [], [], []
    nan_v, nan_t = np.full(2, np.nan), np.full((N_RESERVED, 3), np.nan)
    for c in range(N_CLASSES):
        for s in range(N_SETS):
            obj = f"c{c}_{s}"
            photos = [f"{obj}/p{i}" for i in range(N_PHOTOS)]
            touches = [f"{obj}/t{i}" for i in range(N_TOUCHES)]
            reserved = touches[:N_RESERVED]
            for p in photos:
                vision.append(np.ones(2)), touch.append(nan_t), units.append((p,))
            for t in touches:
                one = nan_t.copy()
                one[0] = 1.0
                vision.append(nan_v), touch.append(one), units.append((t,))
            for p in photos:
                vision.append(np.ones(2)), touch.append(np.ones((N_RESERVED, 3))), units.append((p, *reserved))
            groups += [obj] * (2 * N_PHOTOS + N_TOUCHES)
            sets += [s] * (2 * N_PHOTOS + N_TOUCHES)
    X = MultimodalArrays({"vision": np.array(vision), "touch": np.array(touch)})
    return X, np.asarray(groups), np.asarray(sets), units


def _kinds(X):
    v, t = X.available("vision"), X.available("touch")
    return np.where(v & t, "case", np.where(v, "vision", "touch"))


def test_leave_one_set_out_is_object_disjoint_with_exact_counts():
    X, groups, sets, units = _rows()
    cv = LeaveOneSetOutCases(sets, n_train={"vision": 2, "touch": 3}, units=units, n_repeats=2, random_state=0)
    folds = list(cv.split(X, None, groups))
    assert len(folds) == cv.get_n_splits() == 2 * N_SETS
    kind = _kinds(X)
    for k, (train, test) in enumerate(folds):
        assert not set(groups[train]) & set(groups[test])
        assert set(sets[test]) == {k % N_SETS} and set(kind[test]) == {"case"}
        assert len(test) == N_CLASSES * N_PHOTOS  # every case of the held-out objects
        train_objects = np.unique(groups[train])
        assert len(train_objects) == N_CLASSES * (N_SETS - 1)
        for obj in train_objects:
            mine = train[groups[train] == obj]
            assert (kind[mine] == "vision").sum() == 2 and (kind[mine] == "touch").sum() == 3
    manifest = split_manifest(cv, groups=groups, folds=folds, trial_ids=np.arange(len(groups)))
    assert all(not m["straddling_objects"] for m in manifest)


def test_within_set_keeps_recordings_apart_and_objects_straddle():
    X, groups, sets, units = _rows()
    cv = WithinSetCases(sets, n_train={"vision": 1, "touch": N_TOUCHES - N_RESERVED}, units=units, random_state=0)
    kind = _kinds(X)
    for k, (train, test) in enumerate(cv.split(X, None, groups)):
        assert set(sets[train]) == set(sets[test]) == {k}
        assert set(groups[train]) == set(groups[test])  # objects straddle by design
        assert not {u for r in train for u in units[r]} & {u for r in test for u in units[r]}
        assert len(test) == N_CLASSES * (N_PHOTOS - 1)  # the photos not drawn, each with the reserved touches
        assert (kind[train] == "touch").sum() == N_CLASSES * (N_TOUCHES - N_RESERVED)  # only unreserved ones
    # asking for more touches than the reserved ones leave is refused
    too_many = WithinSetCases(sets, n_train={"vision": 1, "touch": N_TOUCHES}, units=units)
    with pytest.raises(ValueError, match="cannot draw 5 touch samples"):
        list(too_many.split(X, None, groups))


def test_budget_is_spread_evenly_and_draws_are_seeded():
    X, groups, sets, units = _rows()

    def folds(seed):
        cv = LeaveOneSetOutCases(sets, budget={"vision": 7, "touch": 0}, units=units, random_state=seed)
        return [(tr.tolist(), te.tolist()) for tr, te in cv.split(X, None, groups)]

    first = folds(1)
    assert first == folds(1) and first != folds(2)
    for train, _ in first:
        per_object = np.unique(groups[train], return_counts=True)[1]
        assert sorted(per_object.tolist()) == [1, 1, 1, 1, 1, 2]  # 7 photos over 6 training objects


def test_balanced_counts():
    counts = balanced_counts(10, 4, 0)
    assert counts.sum() == 10 and sorted(counts.tolist()) == [2, 2, 3, 3]
    np.testing.assert_array_equal(balanced_counts(8, 4, 0), [2, 2, 2, 2])
    with pytest.raises(ValueError, match="n_objects"):
        balanced_counts(3, 0, 0)


def test_guard_and_bad_input():
    X, groups, sets, units = _rows()
    shared = [("same",)] * len(groups)  # every row made of one recording: nothing is left to train on
    with pytest.raises(ValueError, match="empty train"):
        list(LeaveOneSetOutCases(sets, units=shared).split(X, None, groups))
    with pytest.raises(ValueError, match="sets has"):
        list(LeaveOneSetOutCases(sets[:-1]).split(X, None, groups))
    with pytest.raises(ValueError, match="not both"):
        list(LeaveOneSetOutCases(sets, n_train={"vision": 1}, budget={"vision": 1}).split(X, None, groups))
    with pytest.raises(ValueError, match="needs units"):
        list(WithinSetCases(sets, n_train={"vision": 1}).split(X, None, groups))
    with pytest.raises(TypeError, match="MultimodalArrays"):
        list(LeaveOneSetOutCases(sets).split(np.zeros((len(groups), 2)), None, groups))
    mixed = sets.copy()
    mixed[0] = 99
    with pytest.raises(ValueError, match="more than one set"):
        list(LeaveOneSetOutCases(mixed).split(X, None, groups))
    # the base class's straddling guard applies to the object-disjoint protocol
    assert not LeaveOneSetOutCases.allows_object_overlap and issubclass(ObjectOverlapError, ValueError)
    assert WithinSetCases.allows_object_overlap and "straddle" in WithinSetCases.protocol
    assert "<" in repr(LeaveOneSetOutCases(sets, units=units)) and "rows>" in repr(LeaveOneSetOutCases(sets))
