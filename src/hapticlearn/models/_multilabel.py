"""Multilabel wrappers: one classifier per adjective, and a classifier chain that uses label correlations.

PHAC-2 has adjectives with a single positive object; a training fold may then hold only one class for a label.
:class:`SafeBinaryClassifier` predicts the constant class in that case instead of raising, so the wrappers work
on every object-held-out fold.
"""

from __future__ import annotations

import inspect

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils.validation import check_is_fitted

__all__ = ["AdjectiveChainClassifier", "PerLabelClassifier", "SafeBinaryClassifier", "positive_scores"]


def _accepts_groups(estimator) -> bool:
    try:
        return "groups" in inspect.signature(estimator.fit).parameters
    except (TypeError, ValueError):
        return False


def positive_scores(estimator, X) -> np.ndarray:
    """Score of the positive class for a binary classifier: ``predict_proba[:, 1]``, else ``decision_function``."""
    if hasattr(estimator, "predict_proba"):
        try:
            proba = estimator.predict_proba(X)
            classes = list(getattr(estimator, "classes_", [0, 1]))
            return proba[:, classes.index(1)] if 1 in classes else np.zeros(len(proba))
        except AttributeError:
            pass
    return np.asarray(estimator.decision_function(X), dtype=float)


class SafeBinaryClassifier(ClassifierMixin, BaseEstimator):
    """Wrap a binary classifier; with one class in training, predict that class (``constant_`` is set).

    ``groups`` is forwarded to the wrapped estimator's ``fit`` when it takes them (object-aware inner CV).
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator):
        self.estimator = estimator

    def fit(self, X, y, groups=None):
        y = np.asarray(y).astype(int)
        self.classes_ = np.array([0, 1])
        values = np.unique(y)
        if len(values) < 2:
            self.constant_ = int(values[0]) if len(values) else 0
            self.estimator_ = None
            return self
        self.constant_ = None
        est = clone(self.estimator)
        kwargs = {"groups": groups} if groups is not None and _accepts_groups(est) else {}
        self.estimator_ = est.fit(X, y, **kwargs)
        return self

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self, "classes_")
        n = len(X)
        if self.constant_ is not None:
            out = np.zeros((n, 2))
            out[:, self.constant_] = 1.0
            return out
        if hasattr(self.estimator_, "predict_proba"):
            p = positive_scores(self.estimator_, X)
        else:
            p = 1.0 / (1.0 + np.exp(-np.asarray(self.estimator_.decision_function(X), dtype=float)))
        return np.column_stack([1 - p, p])

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self, "classes_")
        if self.constant_ is not None:
            return np.full(len(X), self.constant_)
        return np.asarray(self.estimator_.predict(X)).astype(int)


class PerLabelClassifier(ClassifierMixin, BaseEstimator):
    """One independent binary classifier per label column (the papers' "one classifier per adjective").

    Parameters
    ----------
    estimator : estimator
        Cloned for every label; wrapped in :class:`SafeBinaryClassifier`.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator):
        self.estimator = estimator

    def fit(self, X, y, groups=None):
        y = np.asarray(y)
        if y.ndim != 2:
            raise ValueError(f"PerLabelClassifier needs a 2-D 0/1 y (n_trials, n_labels), got shape {y.shape}")
        self.estimators_ = [
            SafeBinaryClassifier(self.estimator).fit(X, y[:, j], groups=groups) for j in range(y.shape[1])
        ]
        self.n_labels_ = y.shape[1]
        return self

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        return np.column_stack([e.predict(X) for e in self.estimators_])

    def predict_proba(self, X) -> np.ndarray:
        """Positive-class probability per label, shape ``(n_trials, n_labels)``."""
        check_is_fitted(self)
        return np.column_stack([e.predict_proba(X)[:, 1] for e in self.estimators_])


class AdjectiveChainClassifier(ClassifierMixin, BaseEstimator):
    """Classifier chain: label ``k`` sees the features plus the predictions for labels before it.

    Training uses the true earlier labels (as scikit-learn's ``ClassifierChain``); prediction feeds the chain its
    own predictions. ``order=None`` keeps the column order; ``"random"`` draws one with ``random_state``.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator, *, order=None, random_state: int | None = None):
        self.estimator = estimator
        self.order = order
        self.random_state = random_state

    def fit(self, X, y, groups=None):
        X = np.asarray(X, dtype=float)
        y = np.asarray(y).astype(int)
        if y.ndim != 2:
            raise ValueError(f"AdjectiveChainClassifier needs a 2-D 0/1 y, got shape {y.shape}")
        n_labels = y.shape[1]
        if self.order is None:
            order = np.arange(n_labels)
        elif isinstance(self.order, str) and self.order == "random":
            order = np.random.default_rng(self.random_state).permutation(n_labels)
        else:
            order = np.asarray(self.order)
            if sorted(order.tolist()) != list(range(n_labels)):
                raise ValueError(f"order must be a permutation of 0..{n_labels - 1}, got {self.order}")
        self.order_ = order
        self.estimators_ = []
        for k, j in enumerate(order):
            Xk = np.hstack([X, y[:, order[:k]]])
            self.estimators_.append(SafeBinaryClassifier(self.estimator).fit(Xk, y[:, j], groups=groups))
        self.n_labels_ = n_labels
        return self

    def _run(self, X):
        X = np.asarray(X, dtype=float)
        pred = np.zeros((len(X), self.n_labels_), dtype=int)
        proba = np.zeros((len(X), self.n_labels_))
        for k, (j, est) in enumerate(zip(self.order_, self.estimators_)):
            Xk = np.hstack([X, pred[:, self.order_[:k]]])
            pred[:, j] = est.predict(Xk)
            proba[:, j] = est.predict_proba(Xk)[:, 1]
        return pred, proba

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self._run(X)[0]

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self._run(X)[1]
