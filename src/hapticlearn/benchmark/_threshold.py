"""A binary classifier whose decision threshold is tuned for F1 on inner folds of whole training objects."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

from ..model_selection import object_inner_cv
from ..models import positive_scores

__all__ = ["ObjectSelectThresholdClassifier", "ObjectThresholdClassifier"]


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


def _oof_scores(estimator, X, y, cv, cv_groups) -> np.ndarray:
    """Out-of-fold positive-class scores of ``estimator`` on the inner folds ``cv`` (training data only)."""
    oof = np.full(len(y), np.nan)
    for train, test in cv.split(X, y, cv_groups):
        est = clone(estimator).fit(X[train], y[train])
        oof[test] = positive_scores(est, X[test])
    return oof


def _f1_at(y: np.ndarray, scores: np.ndarray, threshold: float) -> float:
    pred = scores >= threshold
    denom = int(pred.sum() + (y == 1).sum())
    return 2 * int((pred & (y == 1)).sum()) / denom if denom else 0.0


def _check_binary(y, name: str) -> np.ndarray:
    classes = np.unique(y)
    if len(classes) != 2 or set(classes.tolist()) - {0, 1}:
        raise ValueError(f"{name} needs 0/1 labels with both present, got {classes}")
    return classes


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
        self.classes_ = _check_binary(y, "ObjectThresholdClassifier")
        cv, cv_groups = object_inner_cv(y, groups, self.cv, random_state=self.random_state)
        oof = _oof_scores(self.estimator, X, y, cv, cv_groups)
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


class ObjectSelectThresholdClassifier(ClassifierMixin, BaseEstimator):
    """Per-label model selection on inner object folds: the candidate (with its tuned threshold) of best F1.

    Every named candidate of ``estimators`` is scored out of fold on the same inner folds of whole training
    objects as :class:`ObjectThresholdClassifier`; each gets its F1-best threshold, and the candidate whose
    out-of-fold F1 at that threshold is highest (ties: the first listed) is refitted on all training data.
    Selection and threshold see the same inner scores (a small optimism inside the training data); the test
    objects never reach either.

    Attributes
    ----------
    selected_ : str
        Name of the chosen candidate.
    threshold_ : float
    inner_f1_ : dict of str to float
        Out-of-fold F1 of every candidate at its own best threshold.
    """

    __metadata_request__fit = {"groups": True}

    def __init__(self, estimators, *, cv: int = 3, random_state=None):
        self.estimators = estimators
        self.cv = cv
        self.random_state = random_state

    def fit(self, X, y, groups=None):
        y = np.asarray(y)
        self.classes_ = _check_binary(y, "ObjectSelectThresholdClassifier")
        if not self.estimators:
            raise ValueError("ObjectSelectThresholdClassifier needs at least one (name, estimator) candidate")
        cv, cv_groups = object_inner_cv(y, groups, self.cv, random_state=self.random_state)
        self.inner_f1_, thresholds = {}, {}
        for name, est in self.estimators:
            oof = _oof_scores(est, X, y, cv, cv_groups)
            thresholds[name] = _best_threshold(y, oof)
            self.inner_f1_[name] = _f1_at(y, oof, thresholds[name])
        self.selected_ = max(self.inner_f1_, key=self.inner_f1_.get)  # first of the best on ties
        self.threshold_ = thresholds[self.selected_]
        self.estimator_ = clone(dict(self.estimators)[self.selected_]).fit(X, y)
        return self

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self, "estimator_")
        p = positive_scores(self.estimator_, X)
        return np.column_stack([1 - p, p])

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self, "estimator_")
        return (positive_scores(self.estimator_, X) >= self.threshold_).astype(int)
