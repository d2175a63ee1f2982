"""Classical baselines as ready pipelines: SVM with Platt scaling, kNN, random forest, logistic regression, Rocket.

:func:`make_classifier` builds them by name, seeded. ``"minirocket"`` and ``"multirocket"`` take 3-D arrays
``(n_trials, n_channels, n_timepoints)``; the others take 2-D feature tables.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.calibration import CalibratedClassifierCV
from sklearn.ensemble import RandomForestClassifier
from sklearn.exceptions import ConvergenceWarning, UndefinedMetricWarning
from sklearn.linear_model import LogisticRegression, RidgeClassifierCV
from sklearn.model_selection import GridSearchCV
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline, make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import SVC, LinearSVC
from sklearn.utils.validation import check_is_fitted, validate_data

from ._multilabel import binary_classifier_tags, binary_target

__all__ = ["CLASSIFIERS", "LinearSVMCV", "make_classifier", "make_rocket"]

CLASSIFIERS = ("svm", "knn", "random_forest", "logistic_regression", "minirocket", "multirocket")


def make_rocket(kind: str = "minirocket", *, n_kernels: int = 10000, random_state: int | None = None) -> Pipeline:
    """Rocket transform (``features._rocket`` if present, else aeon) → standardise → ridge with alpha by CV."""
    try:  # the tactile-features wrapper (issue 5): pads series shorter than the kernels, accepts TrialSets
        from ..features import RocketFeatures

        transformer = RocketFeatures(variant=kind, n_kernels=n_kernels, random_state=random_state)
    except ImportError:
        from aeon.transformations.collection.convolution_based import MiniRocket, MultiRocket

        cls = {"minirocket": MiniRocket, "multirocket": MultiRocket}[kind]
        transformer = cls(n_kernels=n_kernels, random_state=random_state)
    ridge = RidgeClassifierCV(alphas=np.logspace(-3, 3, 10))
    return Pipeline([("rocket", transformer), ("scale", StandardScaler()), ("ridge", ridge)])


def make_classifier(name: str, *, random_state: int | None = None, **params):
    """A seeded baseline by name (see :data:`CLASSIFIERS`); ``params`` go to the final estimator."""
    if name == "svm":
        svc = SVC(**{"kernel": "rbf", "random_state": random_state, **params})
        platt = CalibratedClassifierCV(svc, method="sigmoid", ensemble=False, cv=3)  # Platt scaling
        return make_pipeline(StandardScaler(), platt)
    if name == "knn":
        return make_pipeline(StandardScaler(), KNeighborsClassifier(**{"n_neighbors": 5, **params}))
    if name == "random_forest":
        return RandomForestClassifier(**{"n_estimators": 300, "random_state": random_state, **params})
    if name == "logistic_regression":
        return make_pipeline(
            StandardScaler(), LogisticRegression(**{"max_iter": 2000, "random_state": random_state, **params})
        )
    if name in ("minirocket", "multirocket"):
        return make_rocket(name, random_state=random_state, **params)
    raise ValueError(f"unknown classifier {name!r}; choose from {CLASSIFIERS}")


class LinearSVMCV(ClassifierMixin, BaseEstimator):
    """Standardise → class-balanced linear SVM, C chosen by F1 on object-aware folds of the training data.

    ``fit(X, y, groups)``: with ``groups`` the inner folds never split an object.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(self, *, C_grid: Sequence[float] = (0.01, 0.1, 1.0, 10.0), cv: int = 3, random_state=None):
        self.C_grid = C_grid
        self.cv = cv
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = binary_classifier_tags(super().__sklearn_tags__())
        tags.non_deterministic = self.random_state is None  # the inner folds are shuffled
        return tags

    def fit(self, X, y, groups=None):
        from ..model_selection import fit_search, object_inner_cv

        X, y = validate_data(self, X, y, dtype=np.float64)
        self.classes_, y = binary_target(y)
        cv, cv_groups = object_inner_cv(y, groups, self.cv, self.random_state)
        svm = make_pipeline(StandardScaler(), LinearSVC(class_weight="balanced", random_state=self.random_state))
        search = GridSearchCV(svm, {"linearsvc__C": list(self.C_grid)}, scoring="f1", cv=cv)
        with warnings.catch_warnings():
            for w in (ConvergenceWarning, UndefinedMetricWarning, UserWarning):
                warnings.simplefilter("ignore", w)
            fit_search(search, X, y, cv_groups)
        self.best_C_ = float(search.best_params_["linearsvc__C"])
        self.model_ = search.best_estimator_
        return self

    def decision_function(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self.model_.decision_function(validate_data(self, X, dtype=np.float64, reset=False))

    def predict(self, X) -> np.ndarray:
        positive = self.decision_function(X) > 0
        return self.classes_[positive.astype(int)]
