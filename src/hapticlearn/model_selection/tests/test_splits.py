"""Splitters: every fold object-disjoint unless the protocol says otherwise, exact sizes, clear errors."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hapticlearn.model_selection import (
    AdjectiveStratifiedObjectSplit,
    CategoryCoveringObjectSplit,
    LeaveOneObjectOut,
    ObjectGroupKFold,
    ObjectOverlapError,
    ObjectStratifiedGroupKFold,
    PredefinedObjectSplit,
    RepeatedObjectShuffleSplit,
    TrainValTestObjectSplit,
    WithinObjectTrialSplit,
    check_split,
    split_manifest,
)

# 12 objects x 4 trials; categories a (4 objects), b (4), c (3), d (1)
GROUPS = np.repeat([f"o{i:02d}" for i in range(12)], 4)
CAT_OF = dict(zip([f"o{i:02d}" for i in range(12)], list("aaaabbbbcccd")))
Y = np.array([CAT_OF[g] for g in GROUPS])
X = np.zeros((len(GROUPS), 3))

DISJOINT = [
    ObjectGroupKFold(4, random_state=0),
    ObjectStratifiedGroupKFold(3, random_state=0),
    LeaveOneObjectOut(),
    RepeatedObjectShuffleSplit(5, test_size=0.25, random_state=0),
    CategoryCoveringObjectSplit(test_size=0.25, n_repeats=3, random_state=0),
    TrainValTestObjectSplit(n_splits=4, random_state=0),
]


@pytest.mark.parametrize("splitter", DISJOINT, ids=lambda s: type(s).__name__)
def test_folds_are_object_disjoint_and_counted(splitter):
    folds = list(splitter.split(X, Y, GROUPS))
    assert len(folds) == splitter.get_n_splits(X, Y, GROUPS)
    for train, test in folds:
        assert not set(GROUPS[train]) & set(GROUPS[test])
        assert len(np.intersect1d(train, test)) == 0
        assert len(train) + len(test) == len(GROUPS)


def test_group_kfold_tests_every_object_once():
    tested = np.concatenate([test for _, test in ObjectGroupKFold(4, random_state=1).split(X, Y, GROUPS)])
    assert sorted(tested.tolist()) == list(range(len(GROUPS)))


def test_leave_one_object_out_has_one_fold_per_object():
    folds = list(LeaveOneObjectOut().split(X, groups=GROUPS))
    assert len(folds) == 12
    assert all(len(set(GROUPS[test])) == 1 and len(test) == 4 for _, test in folds)


def test_category_covering_puts_every_multi_object_category_in_test():
    s = CategoryCoveringObjectSplit(test_size=0.25, n_repeats=4, random_state=3)
    for train, test in s.split(X, Y, GROUPS):
        # a: round(0.25*4)=1, b: 1, c: max(1, round(0.75))=1 test objects; d (one object) stays in train
        assert sorted(set(Y[test])) == ["a", "b", "c"]
        assert len(set(GROUPS[test])) == 3
        assert set(Y[train]) == {"a", "b", "c", "d"}
    assert s.uncovered_categories_ == ["d"]


def test_adjective_split_is_one_third_of_positives_and_negatives():
    y = np.isin(GROUPS, ["o00", "o01", "o02"]).astype(int)  # 3 positive objects, 9 negative
    train, test = next(AdjectiveStratifiedObjectSplit(random_state=0).split(X, y, GROUPS))
    test_objects = set(GROUPS[test])
    assert len(test_objects & {"o00", "o01", "o02"}) == 1  # round(3/3)
    assert len(test_objects - {"o00", "o01", "o02"}) == 3  # round(9/3)
    with pytest.raises(ValueError, match="0/1"):
        next(AdjectiveStratifiedObjectSplit().split(X, Y, GROUPS))


def test_within_object_split_straddles_by_design_with_exact_ratio():
    groups = np.repeat(["a", "b", "c"], 20)
    s = WithinObjectTrialSplit((1, 9), n_repeats=3, random_state=0)
    assert s.allows_object_overlap
    folds = list(s.split(np.zeros(60), groups=groups))
    assert len(folds) == 3
    for train, test in folds:
        assert len(test) == 6  # 2 of 20 per object
        assert set(groups[test]) == set(groups[train]) == {"a", "b", "c"}
    assert not np.array_equal(folds[0][1], folds[1][1])  # repeats differ
    groups8 = np.repeat(["a", "b"], 8)
    train, test = next(WithinObjectTrialSplit((1, 7), n_repeats=1, random_state=0).split(groups=groups8))
    assert len(test) == 2 and len(train) == 14


def test_train_val_test_is_three_way_disjoint():
    groups = np.repeat(np.arange(20), 3)
    for train, val, test in TrainValTestObjectSplit(random_state=0).split3(groups=groups):
        tr, va, te = set(groups[train]), set(groups[val]), set(groups[test])
        assert len(tr) == 16 and len(va) == 2 and len(te) == 2
        assert not (tr & va or tr & te or va & te)


def test_predefined_split_guard():
    groups = np.repeat(["a", "b", "c"], 2)
    folds = np.array([-1, -1, -1, -1, 0, 0])
    train, test = next(PredefinedObjectSplit(folds).split(groups=groups))
    assert test.tolist() == [4, 5]
    straddle = np.array([-1, -1, -1, 0, 0, 0])  # object b split 1/1
    with pytest.raises(ObjectOverlapError, match="straddle"):
        next(PredefinedObjectSplit(straddle).split(groups=groups))
    s = PredefinedObjectSplit(straddle, allow_object_overlap=True)
    list(s.split(groups=groups))
    assert s.straddling_objects_ == [["b"]]


def test_check_split_guard_and_manifest():
    groups = np.array(["a", "a", "b", "b"])
    with pytest.raises(ObjectOverlapError):
        check_split(ObjectGroupKFold(2), groups, [0, 2], [1, 3])
    assert check_split(WithinObjectTrialSplit(), groups, [0, 2], [1, 3]) == ["a", "b"]
    m = split_manifest(LeaveOneObjectOut(), groups=groups)
    assert [f["test_objects"] for f in m] == [["a"], ["b"]]
    assert m[0]["train_objects"] == ["b"] and m[0]["straddling_objects"] == []


def test_clear_errors():
    with pytest.raises(ValueError, match="groups"):
        next(ObjectGroupKFold(2).split(X))
    with pytest.raises(ValueError, match="greater than the number of objects"):
        next(ObjectGroupKFold(13).split(X, groups=GROUPS))
    with pytest.raises(ValueError, match="different labels"):
        next(CategoryCoveringObjectSplit().split(X, np.arange(len(GROUPS)), GROUPS))
    with pytest.raises(ValueError, match="at least 2"):
        next(WithinObjectTrialSplit().split(groups=np.array(["a", "b", "b"])))


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(1, 5), min_size=3, max_size=10), st.integers(0, 1000))
def test_property_group_kfold_never_straddles(sizes, seed):
    groups = np.repeat(np.arange(len(sizes)), sizes)
    for train, test in ObjectGroupKFold(3, random_state=seed).split(groups=groups):
        assert not set(groups[train]) & set(groups[test])


def test_train_val_test_refuses_empty_sides():
    groups = np.repeat(["a", "b", "c"], 2)
    with pytest.raises(ValueError, match="n_splits"):  # more folds than objects: some test folds would be empty
        list(TrainValTestObjectSplit(n_splits=4).split3(groups=groups))
    with pytest.raises(ValueError, match="validation"):  # 2 test objects of 3 leave no validation object
        list(TrainValTestObjectSplit(n_splits=2, random_state=0).split3(groups=groups))
    train, val, test = next(TrainValTestObjectSplit(n_splits=3, random_state=0).split3(groups=groups))
    assert len(train) == len(val) == len(test) == 2


def test_object_train_test_split_stratified_refuses_an_empty_test_side():
    from hapticlearn.evaluation import object_train_test_split

    groups = np.array(["a", "a", "b", "b"])
    with pytest.raises(ValueError, match="no class has 2 objects"):
        object_train_test_split(groups, stratify=np.array(["x", "x", "y", "y"]), random_state=0)
    train, test = object_train_test_split(groups, stratify=np.array(["x", "x", "x", "x"]), random_state=0)
    assert set(groups[train]).isdisjoint(groups[test]) and len(test) == 2
