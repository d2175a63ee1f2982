"""A binary classifier whose decision threshold is tuned for F1 on inner folds of whole training objects."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

from ..model_selection import object_inner_cv
from ..models import positive_scores

__all__ = ["ObjectThresholdClassifier"]


def _best_threshold(y: np.ndarray, scores: np.ndarray) -> float:
    """The score threshold with the best F1 of the positive class (ties: the middle of the best run)."""
    candidates = np.unique(scores)
    if len(candidates) > 200:
        candidates = np.quantile(scores, np.linspace(0, 1, 201))
    f1 = []
    for t in candidates:
        pred = scores >= t
        tp = int((pred & (y == 1)).sum())
        denom = int(pred.sum() + (y == 1).sum())
        f1.append(2 * tp / denom if denom else 0.0)
    f1 = np.asarray(f1)
    best = np.flatnonzero(f1 == f1.max())
    return float(candidates[best[len(best) // 2]])


class ObjectThresholdClassifier(ClassifierMixin, BaseEstimator):
    """Wrap a probabilistic binary classifier; predict positive where its score reaches ``threshold_``.

    ``threshold_`` maximises F1 over out-of-fold scores of inner folds that hold whole training objects out
    (:func:`~hapticlearn.model_selection.object_inner_cv`; trial folds where too few objects of a class train),
    so the rare adjectives are not predicted absent by a 0.5 cut. Test data never reach the choice.
    """

    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator, *, cv: int = 3, random_state=None):
        self.estimator = estimator
        self.cv = cv
        self.random_state = random_state

    def fit(self, X, y, groups=None):
        y = np.asarray(y)
        self.classes_ = np.unique(y)
        if len(self.classes_) != 2 or set(self.classes_.tolist()) - {0, 1}:
            raise ValueError(f"ObjectThresholdClassifier needs 0/1 labels with both present, got {self.classes_}")
        cv, cv_groups = object_inner_cv(y, groups, self.cv, random_state=self.random_state)
        oof = np.full(len(y), np.nan)
        for train, test in cv.split(X, y, cv_groups):
            est = clone(self.estimator).fit(X[train], y[train])
            oof[test] = positive_scores(est, X[test])
        self.threshold_ = _best_threshold(y, oof)
        self.estimator_ = clone(self.estimator).fit(X, y)
        return self

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self, "estimator_")
        p = positive_scores(self.estimator_, X)
        return np.column_stack([1 - p, p])

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self, "estimator_")
        return (positive_scores(self.estimator_, X) >= self.threshold_).astype(int)
