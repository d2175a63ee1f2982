"""The static-feature learner of paper 004 (Chu et al.): gradient tree boosting per adjective and EP.

For one adjective, a gradient-boosted tree ensemble is tuned per EP by cross-validation over the *training
objects* (learning rate, number of stages, depth). The EP whose tuned model scores the best validation F1 is kept
and refitted on all training trials. The paper picked the EP on the test set and called that choice biased; here
the choice never sees test data. :class:`StaticAllEPsClassifier` is the variant that feeds all EPs to one model.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, clone
from sklearn.ensemble import GradientBoostingClassifier
from sklearn.exceptions import UndefinedMetricWarning
from sklearn.model_selection import GridSearchCV
from sklearn.utils.validation import check_is_fitted, validate_data

from ..model_selection import fit_search, object_inner_cv
from ._multilabel import binary_classifier_tags, binary_target

__all__ = ["DEFAULT_BOOSTING_GRID", "StaticAllEPsClassifier", "StaticBestEPClassifier", "ep_columns_from_names"]

#: Grid of paper 004's cross-validated boosting parameters (kept small: 2-core CI machines).
DEFAULT_BOOSTING_GRID: dict[str, list] = {
    "learning_rate": [0.1, 0.3],
    "n_estimators": [40, 120],
    "max_depth": [1, 2],
}


def ep_columns_from_names(names: Sequence[str]) -> dict[str, list[int]]:
    """``{"squeeze": [0, 1, ...], ...}`` from feature names of the form ``"ep/..."``."""
    out: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        if "/" not in str(name):
            raise ValueError(f"feature name {name!r} has no 'ep/' prefix; pass ep_columns explicitly")
        out.setdefault(str(name).split("/", 1)[0], []).append(i)
    return out


def _balanced_weights(y: np.ndarray) -> np.ndarray:
    """Sample weights that give both classes the same total weight (rare adjectives would otherwise be ignored)."""
    counts = np.bincount(y, minlength=2).astype(float)
    return (len(y) / (2 * counts))[y]


class _BoostingBase(ClassifierMixin, BaseEstimator):
    def __sklearn_tags__(self):
        tags = binary_classifier_tags(super().__sklearn_tags__())
        tags.non_deterministic = self.random_state is None
        return tags

    def _tune(self, X, y, groups):
        base = (
            self.estimator if self.estimator is not None else GradientBoostingClassifier(random_state=self.random_state)
        )
        grid = self.param_grid if self.param_grid is not None else DEFAULT_BOOSTING_GRID
        cv, cv_groups = object_inner_cv(y, groups, self.cv, self.random_state)
        search = GridSearchCV(clone(base), grid, scoring="f1", cv=cv, refit=False, n_jobs=self.n_jobs, error_score=0.0)
        fit_params = {"sample_weight": _balanced_weights(y)} if self.balanced else {}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UndefinedMetricWarning)
            warnings.simplefilter("ignore", UserWarning)  # StratifiedGroupKFold imbalance notes
            fit_search(search, X, y, cv_groups, **fit_params)
        return base, search.best_params_, float(search.best_score_)

    def _check_xy(self, X, y):
        """Validated ``X``, the classes (``classes_``) and ``y`` as 0/1 codes."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        self.classes_, codes = binary_target(y)
        return X, codes

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return self.classes_[self.model_.predict(self._select(X))]

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        return self.model_.predict_proba(self._select(X))

    def _select(self, X):
        return X

    def _weights(self, y):
        return {"sample_weight": _balanced_weights(y)} if self.balanced else {}


class StaticBestEPClassifier(_BoostingBase):
    """Tune boosting on each EP's columns by object-aware CV on training data; keep the best EP.

    Parameters
    ----------
    ep_columns : mapping of str to list of int
        Column indices of each EP in ``X`` (see :func:`ep_columns_from_names`).
    param_grid : dict, optional
        Grid over the boosting parameters; default :data:`DEFAULT_BOOSTING_GRID`.
    cv : int, default=3
        Inner folds over training objects (fewer if an adjective has fewer positive objects).
    balanced : bool, default=True
        Weight trials so both classes count equally (most adjectives have few positive objects).
    estimator : classifier, optional
        Default ``GradientBoostingClassifier(random_state=random_state)``.
    random_state : int, optional
    n_jobs : int, optional

    Attributes
    ----------
    best_ep_ : str
        EP chosen on validation folds of training objects.
    validation_f1_ : dict of str to float
        Best inner-CV F1 of every EP.
    best_params_ : dict
        Tuned parameters of the chosen EP.
    model_ : classifier
        Refitted on every training trial of the chosen EP.
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(
        self,
        ep_columns: Mapping[str, Sequence[int]],
        *,
        param_grid=None,
        cv: int = 3,
        balanced: bool = True,
        estimator=None,
        random_state: int | None = None,
        n_jobs: int | None = None,
    ):
        self.ep_columns = ep_columns
        self.param_grid = param_grid
        self.cv = cv
        self.balanced = balanced
        self.estimator = estimator
        self.random_state = random_state
        self.n_jobs = n_jobs

    def fit(self, X, y, groups=None):
        if not self.ep_columns:
            raise ValueError("ep_columns is empty")
        X, y = self._check_xy(X, y)
        self.validation_f1_, params = {}, {}
        base = None
        for ep, cols in self.ep_columns.items():
            cols = list(cols)
            if not cols or max(cols) >= X.shape[1]:
                raise ValueError(
                    f"ep_columns[{ep!r}] = {cols[:5]}... is out of range for X with {X.shape[1]} feature(s)"
                )
            base, params[ep], self.validation_f1_[ep] = self._tune(X[:, cols], y, groups)
        self.best_ep_ = max(
            self.validation_f1_, key=lambda e: (self.validation_f1_[e], -list(self.ep_columns).index(e))
        )
        self.best_params_ = params[self.best_ep_]
        self.columns_ = np.asarray(list(self.ep_columns[self.best_ep_]))
        self.model_ = clone(base).set_params(**self.best_params_).fit(X[:, self.columns_], y, **self._weights(y))
        return self

    def _select(self, X):
        return X[:, self.columns_]


class StaticAllEPsClassifier(_BoostingBase):
    """Paper 004's static learner on all EPs' features together (one tuned boosting model per adjective)."""

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(
        self,
        *,
        param_grid=None,
        cv: int = 3,
        balanced: bool = True,
        estimator=None,
        random_state: int | None = None,
        n_jobs: int | None = None,
    ):
        self.param_grid = param_grid
        self.cv = cv
        self.balanced = balanced
        self.estimator = estimator
        self.random_state = random_state
        self.n_jobs = n_jobs

    def fit(self, X, y, groups=None):
        X, y = self._check_xy(X, y)
        base, self.best_params_, self.validation_f1_ = self._tune(X, y, groups)
        self.model_ = clone(base).set_params(**self.best_params_).fit(X, y, **self._weights(y))
        return self
