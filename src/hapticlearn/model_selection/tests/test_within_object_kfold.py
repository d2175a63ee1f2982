"""WithinObjectKFold: paper 003's 10-fold CV over trials, where the class is the object."""

import numpy as np
import pytest
from sklearn.model_selection import StratifiedKFold

from hapticlearn.model_selection import WithinObjectKFold, split_manifest


def _groups(n_objects=4, n_trials=10):
    return np.repeat([f"obj{i}" for i in range(n_objects)], n_trials)


def test_every_trial_is_tested_once_and_every_object_sits_in_every_test_fold():
    groups = _groups()
    folds = list(WithinObjectKFold(5, random_state=0).split(None, None, groups))
    assert len(folds) == 5 == WithinObjectKFold(5).get_n_splits()
    tested = np.concatenate([test for _, test in folds])
    np.testing.assert_array_equal(np.sort(tested), np.arange(len(groups)))
    for train, test in folds:
        assert set(np.unique(groups[test], return_counts=True)[1]) == {2}  # 10 trials / 5 folds per object
        assert len(train) == 32
    manifest = split_manifest(WithinObjectKFold(5, random_state=0), groups=groups)
    assert all(m["straddling_objects"] == ["obj0", "obj1", "obj2", "obj3"] for m in manifest)
    assert WithinObjectKFold.allows_object_overlap


def test_folds_are_those_of_stratified_k_fold_with_the_object_as_class():
    groups = _groups(3, 7)
    ours = list(WithinObjectKFold(3, random_state=4).split(None, None, groups))
    theirs = list(StratifiedKFold(3, shuffle=True, random_state=4).split(np.zeros(len(groups)), groups))
    for (a_train, a_test), (b_train, b_test) in zip(ours, theirs):
        np.testing.assert_array_equal(a_test, b_test)
        np.testing.assert_array_equal(a_train, b_train)


def test_refuses_objects_with_fewer_trials_than_folds():
    groups = np.array(["a"] * 5 + ["b"] * 2)
    with pytest.raises(ValueError, match="object 'b' has 2 trials, fewer than n_splits=3"):
        list(WithinObjectKFold(3).split(None, None, groups))
    with pytest.raises(ValueError, match="n_splits must be at least 2"):
        list(WithinObjectKFold(1).split(None, None, groups))
