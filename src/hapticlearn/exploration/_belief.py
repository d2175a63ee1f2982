"""`EPBeliefModel`: a Bayesian posterior over the target, built from calibrated per-EP classifiers.

Each source of observations (an EP, a touch, a photo) gets its own classifier, calibrated (Platt or isotonic) on
inner object folds of the training objects only. A recording's calibrated probabilities update the posterior as
independent evidence (naive Bayes over recordings: ``p(y | o_1..o_k) ∝ p(y) Π p(y | o_i) / p(y)``), and the
expected information gain of a source is the posterior's expected entropy drop, estimated from the source's
out-of-fold calibrated outputs on training objects (what that source "tends to say" about each class).

A target is ``L`` independent factors with ``K`` values each: a multilabel target is ``L`` adjectives with
``K = 2``; a single target is ``L = 1`` factor over its classes. Posteriors are arrays of shape ``(L, K)``.
"""

from __future__ import annotations

from collections.abc import Mapping
from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, clone
from sklearn.calibration import CalibratedClassifierCV
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import StratifiedGroupKFold, StratifiedKFold
from sklearn.preprocessing import StandardScaler
from sklearn.utils._param_validation import HasMethods, Interval, StrOptions
from sklearn.utils.validation import check_is_fitted
from threadpoolctl import threadpool_limits

from ..model_selection import object_inner_cv

__all__ = ["TEMPERATURES", "EPBeliefModel", "entropy_bits"]

_EPS = 1e-4
#: The temperatures ``temperature="auto"`` chooses from.
TEMPERATURES = (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)


def entropy_bits(p: np.ndarray) -> np.ndarray:
    """Shannon entropy in bits over the last axis."""
    p = np.clip(p, 1e-12, 1.0)
    return -(p * np.log2(p)).sum(axis=-1)


def source_rows(X: Mapping[str, np.ndarray], source: str) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``(n_rows, n_features)`` of every recorded (non-NaN) recording of ``source``, and their case index."""
    arr = np.asarray(X[source], dtype=float)
    if arr.ndim == 2:  # one recording per case
        arr = arr[:, None, :]
    if arr.ndim != 3:
        raise ValueError(f"source {source!r}: expected (n_cases, n_recordings, n_features), got shape {arr.shape}")
    present = ~np.isnan(arr).all(axis=2)
    case, _ = np.nonzero(present)
    return arr[present], case


class EPBeliefModel(BaseEstimator):
    """Calibrated per-source classifiers and the posterior arithmetic an exploration policy needs.

    Parameters
    ----------
    estimator : classifier, optional
        Cloned for every source (and every adjective of a multilabel target), on features standardised per
        source (scaler fitted on the training recordings); default an L2 logistic regression (``C=0.1``).
    method : {"sigmoid", "isotonic"}, default="sigmoid"
        Platt scaling or isotonic regression (:class:`~sklearn.calibration.CalibratedClassifierCV`).
    n_inner : int, default=3
        Inner folds of whole training objects for the calibration (:func:`object_inner_cv`).
    temperature : float or "auto", default=1.0
        Exponent on each recording's likelihood ratio: below 1 tempers evidence from recordings that are not
        truly independent (repeated touches of one object). ``"auto"`` picks it from :data:`TEMPERATURES` by the
        log-loss of the posterior after all of a training case's recordings, from their out-of-fold outputs
        (training objects only).
    decision : {"map", "f1"}, default="map"
        How a posterior becomes a prediction: the most probable value (``p > 0.5`` for a label), or, for a
        multilabel target, a threshold per label that maximises that label's F1 on the training cases (posteriors
        after all their recordings, from out-of-fold outputs; for rare adjectives ``p > 0.5`` almost never fires).
    random_state : int, default=0

    Attributes
    ----------
    sources_ : list of str
    kind_ : {"single", "multilabel"}
    classes_ : ndarray
        Class labels (single) or label indices ``0..L-1`` (multilabel).
    prior_ : ndarray of shape (L, K)
        Training label frequencies (add-one smoothed).
    models_ : dict of source -> list of fitted calibrated classifiers (one per factor, ``None`` where constant)
    scalers_ : dict of source -> StandardScaler
    thresholds_ : ndarray of shape (L,)
        Decision threshold of each label (0.5 unless ``decision="f1"``).
    temperature_ : float
        The temperature used (chosen on training cases where ``temperature="auto"``).
    samples_ : dict of source -> (Q, Y)
        Out-of-fold calibrated probabilities ``(n, L, K)`` of the training recordings and their labels ``(n, L)``.
    """

    _parameter_constraints: dict = {
        "estimator": [None, HasMethods(["fit", "predict_proba"])],
        "method": [StrOptions({"sigmoid", "isotonic"})],
        "n_inner": [Interval(Integral, 2, None, closed="left")],
        "temperature": [Interval(Real, 0, None, closed="right"), StrOptions({"auto"})],
        "decision": [StrOptions({"map", "f1"})],
        "random_state": ["random_state"],
    }

    def __init__(self, *, estimator=None, method="sigmoid", n_inner=3, temperature=1.0, decision="map",
                 random_state=0):
        self.estimator = estimator
        self.method = method
        self.n_inner = n_inner
        self.temperature = temperature
        self.decision = decision
        self.random_state = random_state

    # -- fitting ---------------------------------------------------------------------------------------------
    def fit(self, X: Mapping[str, np.ndarray], y, groups=None) -> EPBeliefModel:
        """Fit one calibrated classifier per source (and factor) on the training cases ``X`` (source -> array).

        Runs BLAS single-threaded: hundreds of small fits are many times slower oversubscribed.
        """
        with threadpool_limits(1):
            return self._fit(X, y, groups)

    def _fit(self, X, y, groups) -> EPBeliefModel:
        self._validate_params()
        self.__dict__.pop("_gain_cache", None)
        if not isinstance(X, Mapping) or not len(X):
            raise TypeError(f"X must map source names to (n_cases, n_recordings, n_features) arrays, got {type(X)}")
        y = np.asarray(y)
        n = len(y)
        groups = np.arange(n) if groups is None else np.asarray(groups)
        if len(groups) != n:
            raise ValueError(f"groups has {len(groups)} entries for {n} cases")
        self.sources_ = [str(s) for s in X]
        if y.ndim == 2:
            self.kind_ = "multilabel"
            Y = y.astype(int)
            if not np.isin(Y, (0, 1)).all():
                raise ValueError("a 2-D y must be a 0/1 indicator matrix (multilabel)")
            self.classes_ = np.arange(Y.shape[1])
            n_values = 2
        elif y.ndim == 1:
            self.kind_ = "single"
            self.classes_, codes = np.unique(y, return_inverse=True)
            Y = codes[:, None]
            n_values = len(self.classes_)
            if n_values < 2:
                raise ValueError(f"y has one class only ({self.classes_[0]!r}); nothing to explore for")
        else:
            raise ValueError(f"y must be 1-D (classes) or 2-D (0/1 labels), got {y.ndim} dimensions")
        n_factors = Y.shape[1]
        counts = np.stack([np.bincount(Y[:, j], minlength=n_values) for j in range(n_factors)])
        self.prior_ = (counts + 1.0) / (counts.sum(axis=1, keepdims=True) + n_values)
        self.models_, self.samples_, self.sample_counts_, self.scalers_ = {}, {}, {}, {}
        cases: dict[str, np.ndarray] = {}
        for source in self.sources_:
            rows, case = source_rows(X, source)
            if not len(rows):
                raise ValueError(f"source {source!r} has no recording in the training cases")
            self.scalers_[source] = StandardScaler().fit(rows)
            rows = self.scalers_[source].transform(rows)
            Yr, gr = Y[case], groups[case]
            models, oof = [], np.empty((len(rows), n_factors, n_values))
            for j in range(n_factors):
                model, q = self._fit_factor(rows, Yr[:, j], gr, n_values, j)
                models.append(model)
                oof[:, j] = q
            self.models_[source] = models
            self.samples_[source] = (oof, Yr)
            cases[source] = case
            self.sample_counts_[source] = np.stack(
                [np.bincount(Yr[:, j], minlength=n_values) for j in range(n_factors)]
            )
        self.n_factors_, self.n_values_ = n_factors, n_values
        self.temperature_ = self._choose_temperature(cases, Y) if self.temperature == "auto" else self.temperature
        self.thresholds_ = np.full(n_factors, 0.5)
        if self.decision == "f1" and self.kind_ == "multilabel":
            self.thresholds_ = self._f1_thresholds(cases, Y)
        return self

    def _training_posteriors(self, cases: dict[str, np.ndarray], n_cases: int, t: float) -> np.ndarray:
        """Log-posteriors ``(n_cases, L, K)`` of the training cases after all their recordings (out of fold)."""
        log_ratio = np.zeros((n_cases, self.n_factors_, self.n_values_))
        for source, case in cases.items():
            Q, _ = self.samples_[source]
            np.add.at(log_ratio, case, np.log(Q / self.prior_[None]))
        logp = np.log(self.prior_)[None] + t * log_ratio
        return logp - np.logaddexp.reduce(logp, axis=-1, keepdims=True)

    def _f1_thresholds(self, cases: dict[str, np.ndarray], Y: np.ndarray) -> np.ndarray:
        """Per label, the threshold on ``p(label)`` with the best training F1 (0.5 where no positive is seen)."""
        p = np.exp(self._training_posteriors(cases, len(Y), self.temperature_)[:, :, 1])
        grid = np.linspace(0.05, 0.95, 19)
        out = np.full(self.n_factors_, 0.5)
        for j in range(self.n_factors_):
            truth = Y[:, j] == 1
            if not truth.any():
                continue
            pred = p[:, j][:, None] > grid[None, :]
            tp = (pred & truth[:, None]).sum(axis=0)
            f1 = 2 * tp / np.maximum(pred.sum(axis=0) + truth.sum(), 1)
            out[j] = grid[int(np.argmax(f1))]
        return out

    def _choose_temperature(self, cases: dict[str, np.ndarray], Y: np.ndarray) -> float:
        """The temperature whose posteriors, after every recording of each training case (out-of-fold outputs),
        have the smallest log-loss of the case's true label."""
        factors = np.arange(self.n_factors_)[None, :]
        losses = []
        for t in TEMPERATURES:
            logp = self._training_posteriors(cases, len(Y), t)
            losses.append(-float(logp[np.arange(len(Y))[:, None], factors, Y].mean()))
        self.temperature_losses_ = dict(zip(TEMPERATURES, losses))
        return float(TEMPERATURES[int(np.argmin(losses))])

    def _fit_factor(self, rows, y, groups, n_values: int, j: int):
        """A calibrated classifier of one factor, and its out-of-fold calibrated probabilities on ``rows``."""
        present, n_per_class = np.unique(y, return_counts=True)
        constant = None, np.tile(self.prior_[j], (len(rows), 1))
        if len(present) < 2 or n_per_class.min() < 2:  # nothing to calibrate on: no evidence, the prior stays
            return constant
        base = self.estimator if self.estimator is not None else LogisticRegression(C=0.1, max_iter=2000)
        if n_values == 2:
            cv, cv_groups = object_inner_cv(y, groups, self.n_inner, random_state=self.random_state)
        else:
            per_class = min(len(np.unique(groups[y == c])) for c in present)
            if per_class >= 2:
                cv, cv_groups = StratifiedGroupKFold(min(self.n_inner, per_class), shuffle=True,
                                                     random_state=self.random_state), groups
            else:
                k = max(2, min(self.n_inner, int(np.bincount(y)[present].min())))
                cv, cv_groups = StratifiedKFold(k, shuffle=True, random_state=self.random_state), None
        folds = list(cv.split(rows, y, cv_groups))
        if any(len(np.unique(y[train])) < len(present) for train, _ in folds):
            return constant  # an inner fold lacks a class: too few training objects to calibrate this factor
        model = CalibratedClassifierCV(clone(base), method=self.method, cv=folds).fit(rows, y)
        oof = np.empty((len(rows), n_values))
        for (_, test), calibrated in zip(folds, model.calibrated_classifiers_):
            oof[test] = self._expand(calibrated.predict_proba(rows[test]), model.classes_, n_values)
        return model, oof

    @staticmethod
    def _expand(proba: np.ndarray, classes: np.ndarray, n_values: int) -> np.ndarray:
        out = np.full((len(proba), n_values), _EPS)
        out[:, np.asarray(classes, dtype=int)] = proba
        out = np.clip(out, _EPS, 1.0)
        return out / out.sum(axis=1, keepdims=True)

    # -- the posterior ---------------------------------------------------------------------------------------
    def prior(self) -> np.ndarray:
        """The posterior before any observation: training label frequencies, ``(L, K)``."""
        check_is_fitted(self)
        return self.prior_.copy()

    def observe(self, source: str, features) -> np.ndarray:
        """Calibrated probabilities ``(n, L, K)`` of recordings ``features`` ``(n, n_features)`` of ``source``."""
        check_is_fitted(self)
        if source not in self.models_:
            raise KeyError(f"unknown source {source!r}; the model knows {self.sources_}")
        rows = self.scalers_[source].transform(np.atleast_2d(np.asarray(features, dtype=float)))
        out = np.empty((len(rows), self.n_factors_, self.n_values_))
        for j, model in enumerate(self.models_[source]):
            if model is None:
                out[:, j] = self.prior_[j]
            else:
                proba = _linear_sigmoid_proba(model, rows) if self._fast_path() else model.predict_proba(rows)
                out[:, j] = self._expand(proba, model.classes_, self.n_values_)
        return out

    def _fast_path(self) -> bool:
        """The default logistic regression with Platt scaling: predicted with numpy alone (a live step stays fast)."""
        return self.estimator is None and self.method == "sigmoid"

    def update(self, posterior: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The posterior after one recording whose calibrated probabilities are ``q`` (``(L, K)``)."""
        ratio = (np.clip(q, _EPS, 1.0) / self.prior_) ** self.temperature_
        new = posterior * ratio
        return new / new.sum(axis=-1, keepdims=True)

    def expected_gain(self, posterior: np.ndarray, source: str) -> float:
        """Expected entropy drop (bits, summed over factors) of one more recording of ``source``."""
        check_is_fitted(self)
        ratio, Y, inv_count = self._gain_tables(source)
        new = posterior[None] * ratio
        new /= new.sum(axis=-1, keepdims=True)
        factors = np.arange(self.n_factors_)[None, :]
        weight = posterior[factors, Y] * inv_count  # predictive weight of each sample
        weight = weight / np.maximum(weight.sum(axis=0, keepdims=True), 1e-12)
        expected = (weight * entropy_bits(new)).sum(axis=0)
        return float((entropy_bits(posterior) - expected).sum())

    def _gain_tables(self, source: str):
        """Per-sample likelihood ratios, labels and ``1 / count`` of each sample's class (computed once)."""
        cache = self.__dict__.setdefault("_gain_cache", {})
        if source not in cache:
            Q, Y = self.samples_[source]
            counts = self.sample_counts_[source]
            factors = np.arange(self.n_factors_)[None, :]
            cache[source] = ((Q / self.prior_[None]) ** self.temperature_, Y,
                             1.0 / np.maximum(counts[factors, Y], 1))
        return cache[source]

    def predict(self, posterior: np.ndarray) -> np.ndarray:
        """The decision of a posterior: a class label (single) or a 0/1 row (multilabel, ``p > 0.5``)."""
        if self.kind_ == "single":
            return self.classes_[int(np.argmax(posterior[0]))]
        return (posterior[:, 1] > self.thresholds_).astype(int)

    def target_codes(self, y) -> np.ndarray:
        """``(L,)`` value index of each factor for one case's label (a class or a 0/1 row)."""
        if self.kind_ == "single":
            hit = np.flatnonzero(self.classes_ == y)
            return hit[:1] if hit.size else np.array([-1])
        return np.asarray(y, dtype=int)


def _linear_sigmoid_proba(model: CalibratedClassifierCV, rows: np.ndarray) -> np.ndarray:
    """``model.predict_proba(rows)`` for a linear model with sigmoid calibrators, without scikit-learn's per-call
    validation (the same arithmetic as ``_CalibratedClassifier.predict_proba``, averaged over the folds)."""
    n_classes = len(model.classes_)
    total = np.zeros((len(rows), n_classes))
    for calibrated in model.calibrated_classifiers_:
        est = calibrated.estimator
        decision = rows @ est.coef_.T + est.intercept_
        proba = np.zeros((len(rows), n_classes))
        columns = np.searchsorted(model.classes_, est.classes_)
        if n_classes == 2:
            cal = calibrated.calibrators[0]
            proba[:, 1] = 1.0 / (1.0 + np.exp(cal.a_ * decision[:, 0] + cal.b_))
            proba[:, 0] = 1.0 - proba[:, 1]
        else:
            for k, (col, cal) in enumerate(zip(columns, calibrated.calibrators)):
                proba[:, col] = 1.0 / (1.0 + np.exp(cal.a_ * decision[:, k] + cal.b_))
            denominator = proba.sum(axis=1, keepdims=True)
            proba = np.divide(proba, denominator, out=np.full_like(proba, 1 / n_classes), where=denominator != 0)
        total += proba
    return total / len(model.calibrated_classifiers_)
