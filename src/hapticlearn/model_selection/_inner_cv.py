"""Object-aware inner cross-validation for tuning on training data only (hyperparameters, early stopping)."""

from __future__ import annotations

import numpy as np
import sklearn
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold

__all__ = ["fit_search", "object_inner_cv"]


def object_inner_cv(y, groups, n_splits: int = 3, random_state=None):
    """``(cv, cv_groups)`` for tuning a binary ``y`` on training trials, folds of whole objects where possible.

    With fewer than two positive (or negative) training objects no object-aware fold can hold both classes;
    the folds then fall back to stratified trial folds *within the training data* (test data is never touched)
    and ``cv_groups`` is ``None``. Pass both to ``GridSearchCV(cv=cv).fit(X, y, groups=cv_groups)``.
    """
    y = np.asarray(y).astype(int)
    n_min_trials = int(min(np.bincount(y, minlength=2)))
    trial_folds = StratifiedKFold(max(2, min(n_splits, n_min_trials)), shuffle=True, random_state=random_state)
    if groups is None:
        return trial_folds, None
    groups = np.asarray(groups)
    pos_objects = len(np.unique(groups[y == 1]))
    neg_objects = len(np.unique(groups[y == 0]))
    if min(pos_objects, neg_objects) < 2:
        return trial_folds, None
    k = max(2, min(n_splits, pos_objects, neg_objects))
    return StratifiedGroupKFold(k, shuffle=True, random_state=random_state), groups


def fit_search(search, X, y, groups=None, **fit_params):
    """Fit an inner search (``GridSearchCV``) passing ``groups`` and fit parameters the classic way.

    The estimators that tune themselves on their training objects call this, so their inner search behaves the
    same whether or not the caller enabled scikit-learn's metadata routing to hand them ``groups``.
    """
    with sklearn.config_context(enable_metadata_routing=False):
        return search.fit(X, y, groups=groups, **fit_params)
