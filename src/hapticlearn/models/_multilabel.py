"""Multilabel wrappers: one classifier per adjective, and a classifier chain that uses label correlations.

PHAC-2 has adjectives with a single positive object; a training fold may then hold only one class for a label.
:class:`SafeBinaryClassifier` predicts the constant class in that case instead of raising, so the wrappers work
on every object-held-out fold.
"""

from __future__ import annotations

import inspect

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.utils import get_tags
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, column_or_1d, validate_data

from ..preprocessing._tags import haptic_tags

__all__ = [
    "AdjectiveChainClassifier",
    "PerLabelClassifier",
    "SafeBinaryClassifier",
    "binary_classifier_tags",
    "binary_target",
    "positive_scores",
]


def binary_target(y, *, allow_single: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """``(classes, y01)``: a 1-D binary ``y`` and its codes 0/1 (``classes[1]`` is the positive class).

    Labels already in {0, 1} give ``classes = [0, 1]`` even if one is absent (with ``allow_single``).
    """
    y = column_or_1d(y, warn=True)
    check_classification_targets(y)
    classes, codes = np.unique(y, return_inverse=True)
    if len(classes) > 2:
        raise ValueError(f"Only binary classification is supported (one adjective, 0/1): y has {len(classes)} classes")
    if len(classes) < 2 and not allow_single:
        raise ValueError("y has one class; wrap in SafeBinaryClassifier for such labels")
    if set(classes.tolist()) <= {0, 1}:
        return np.array([0, 1]), y.astype(int)
    return classes, codes


def binary_classifier_tags(tags, kind: str = "table", **flags):
    """Tags of a binary classifier that takes ``groups`` (and is seeded by ``random_state`` if it has one)."""
    tags = haptic_tags(tags, kind, groups=True, **flags)
    tags.classifier_tags.multi_class = False
    return tags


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


def _check_input(estimator, X, reset: bool):
    """Validate a 2-D table here (``n_features_in_``, clear errors) and hand it on as given (DataFrames keep their
    columns); other input (3-D, TrialSets) is left to the wrapped estimator."""
    tags = get_tags(estimator).input_tags
    if tags.two_d_array and not (tags.three_d_array or tags.trialset):
        dtype = None if tags.string or tags.categorical else "numeric"
        validate_data(
            estimator, X, reset=reset, dtype=dtype, accept_sparse=tags.sparse, ensure_all_finite=not tags.allow_nan
        )
    return X


class SafeBinaryClassifier(ClassifierMixin, BaseEstimator):
    """Wrap a binary classifier; with one class in training, predict that class (``constant_`` is set).

    ``groups`` is forwarded to the wrapped estimator's ``fit`` when it takes them (object-aware inner CV).
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator):
        self.estimator = estimator

    def __sklearn_tags__(self):
        tags = binary_classifier_tags(super().__sklearn_tags__())
        inner = get_tags(self.estimator)
        tags.input_tags = haptic_tags(inner, groups=True).input_tags  # takes what the wrapped estimator takes
        tags.non_deterministic = inner.non_deterministic
        return tags

    def fit(self, X, y, groups=None):
        X = _check_input(self, X, reset=True)
        self.classes_, codes = binary_target(y, allow_single=True)
        values = np.unique(codes)
        if len(values) < 2:
            self.constant_ = int(values[0])
            self.estimator_ = None
            return self
        self.constant_ = None
        est = clone(self.estimator)
        kwargs = {"groups": groups} if groups is not None and _accepts_groups(est) else {}
        self.estimator_ = est.fit(X, codes, **kwargs)
        return self

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self, "classes_")
        X = _check_input(self, X, reset=False)
        if self.constant_ is not None:
            out = np.zeros((len(X), max(2, len(self.classes_))))
            out[:, self.constant_] = 1.0
            return out
        if hasattr(self.estimator_, "predict_proba"):
            p = positive_scores(self.estimator_, X)
        else:
            p = 1.0 / (1.0 + np.exp(-np.asarray(self.estimator_.decision_function(X), dtype=float)))
        return np.column_stack([1 - p, p])

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self, "classes_")
        X = _check_input(self, X, reset=False)
        if self.constant_ is not None:
            return self.classes_[np.full(len(X), self.constant_)]
        return self.classes_[np.asarray(self.estimator_.predict(X)).astype(int)]


def _label_matrix(y, what: str) -> np.ndarray:
    """A 2-D label matrix ``(n_trials, n_labels)`` of classification labels, or a clear error."""
    if y is None:
        raise ValueError(f"{what} requires y to be passed, but the target y is None")
    y = np.asarray(y)
    check_classification_targets(y)
    if y.ndim != 2:
        raise ValueError(
            f"{what} needs a 2-D 0/1 y (n_trials, n_labels), got shape {y.shape}. Only binary classification is "
            "supported per label: for a single label use SafeBinaryClassifier"
        )
    return y


def _multilabel_tags(tags, input_tags):
    """Tags of a multilabel classifier (one binary label per column) with the given input tags."""
    tags.input_tags = input_tags
    tags.classifier_tags.multi_class = False
    tags.classifier_tags.multi_label = True
    tags.target_tags.multi_output = True
    tags.target_tags.single_output = False
    return tags


class PerLabelClassifier(ClassifierMixin, BaseEstimator):
    """One independent binary classifier per label column (the papers' "one classifier per adjective").

    Parameters
    ----------
    estimator : estimator
        Cloned for every label; wrapped in :class:`SafeBinaryClassifier`.

    Attributes
    ----------
    estimators_ : list of SafeBinaryClassifier
    classes_ : list of ndarray
        The classes of every label column.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator):
        self.estimator = estimator

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        return _multilabel_tags(tags, get_tags(SafeBinaryClassifier(self.estimator)).input_tags)

    def fit(self, X, y, groups=None):
        X = _check_input(self, X, reset=True)
        y = _label_matrix(y, "PerLabelClassifier")
        self.estimators_ = [
            SafeBinaryClassifier(self.estimator).fit(X, y[:, j], groups=groups) for j in range(y.shape[1])
        ]
        self.classes_ = [e.classes_ for e in self.estimators_]
        self.n_labels_ = y.shape[1]
        return self

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = _check_input(self, X, reset=False)
        return np.column_stack([e.predict(X) for e in self.estimators_])

    def predict_proba(self, X) -> np.ndarray:
        """Positive-class probability per label, shape ``(n_trials, n_labels)``."""
        check_is_fitted(self)
        X = _check_input(self, X, reset=False)
        return np.column_stack([e.predict_proba(X)[:, 1] for e in self.estimators_])


class AdjectiveChainClassifier(ClassifierMixin, BaseEstimator):
    """Classifier chain: label ``k`` sees the features plus the predictions for labels before it.

    Training uses the true earlier labels (as scikit-learn's ``ClassifierChain``); prediction feeds the chain its
    own predictions, as 0/1 codes of each label's two classes. ``order=None`` keeps the column order; ``"random"``
    draws one with ``random_state``. ``X`` is a 2-D feature table.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, estimator, *, order=None, random_state: int | None = None):
        self.estimator = estimator
        self.order = order
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        return _multilabel_tags(tags, haptic_tags(tags, groups=True).input_tags)

    def fit(self, X, y, groups=None):
        X = validate_data(self, X, dtype=np.float64)
        y = _label_matrix(y, "AdjectiveChainClassifier")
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
        encoded = [binary_target(y[:, j], allow_single=True) for j in range(n_labels)]
        self.classes_ = [classes for classes, _ in encoded]
        codes = np.column_stack([c for _, c in encoded])
        self.estimators_ = []
        for k, j in enumerate(order):
            Xk = np.hstack([X, codes[:, order[:k]]])
            self.estimators_.append(SafeBinaryClassifier(self.estimator).fit(Xk, codes[:, j], groups=groups))
        self.n_labels_ = n_labels
        return self

    def _run(self, X):
        X = validate_data(self, X, dtype=np.float64, reset=False)
        pred = np.zeros((len(X), self.n_labels_), dtype=int)
        proba = np.zeros((len(X), self.n_labels_))
        for k, (j, est) in enumerate(zip(self.order_, self.estimators_)):
            Xk = np.hstack([X, pred[:, self.order_[:k]]])
            pred[:, j] = est.predict(Xk)
            proba[:, j] = est.predict_proba(Xk)[:, 1]
        return pred, proba

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        pred = self._run(X)[0]
        return np.column_stack([self.classes_[j][pred[:, j]] for j in range(self.n_labels_)])

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self._run(X)[1]
