import numpy as np
import pytest
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.model_selection import GroupKFold, cross_val_predict

from hapticlearn import MultimodalArrays


def test_indexing_selects_every_modality_by_case():
    X = MultimodalArrays({"touch": np.arange(12.0).reshape(6, 2), "vision": np.arange(6)})
    sub = X[np.array([4, 1])]
    assert len(sub) == 2
    np.testing.assert_array_equal(sub["touch"], [[8.0, 9.0], [2.0, 3.0]])
    np.testing.assert_array_equal(sub["vision"], [4, 1])
    assert X[np.array([True, False] * 3)] == X[[0, 2, 4]]
    assert X[1:3, ...] == X[[1, 2]]
    assert len(X[3]) == 1


def test_unequal_lengths_and_unknown_modality_are_refused():
    with pytest.raises(ValueError, match="'vision' has 3 cases, the others 2"):
        MultimodalArrays({"touch": np.zeros((2, 1)), "vision": np.zeros(3)})
    with pytest.raises(KeyError, match="no modality 'audio'"):
        MultimodalArrays({"touch": np.zeros((2, 1))})["audio"]


def test_missing_rows_are_nan_or_none():
    touch = np.ones((3, 2))
    touch[1] = np.nan
    X = MultimodalArrays({"touch": touch, "photo": [np.zeros((2, 2)), None, np.zeros((3, 3))]})
    np.testing.assert_array_equal(X.available("touch"), [True, False, True])
    np.testing.assert_array_equal(X.available("photo"), [True, False, True])
    assert X["photo"].dtype == object


class _MeanOfTouch(ClassifierMixin, BaseEstimator):
    def fit(self, X, y):
        self.classes_ = np.unique(y)
        self.n_seen_ = len(X)
        return self

    def predict(self, X):
        return (X["touch"].mean(axis=1) > 5).astype(int)


def test_sklearn_cross_validation_slices_it():
    X = MultimodalArrays({"touch": np.arange(20.0).reshape(10, 2), "vision": np.zeros((10, 3))})
    y = (np.arange(10) >= 3).astype(int)
    pred = cross_val_predict(_MeanOfTouch(), X, y, groups=np.arange(10) // 2, cv=GroupKFold(5))
    np.testing.assert_array_equal(pred, (np.arange(20.0).reshape(10, 2).mean(axis=1) > 5).astype(int))
