"""The touch model and the vision model of Corradi, Hall & Iravani (2017) as scikit-learn classifiers.

* :class:`CorradiTouchClassifier`: Zernike–PCA descriptors of tactile images → one Gaussian kernel
  density per class, centred on that class's training vectors with one covariance ``W`` estimated
  from the whole training set → ``P(t | C)`` → sequential Bayesian accumulation over the ``m``
  touches of one case (log-space) → ``P(C | t_1..m)`` (paper eq. 1).
* :class:`CorradiVisionClassifier`: one-vs-all RBF support vector machines on normalised
  bag-of-visual-words histograms, each score mapped to a probability by Platt scaling (paper eq. 3).

References
----------
Corradi, T., Hall, P., Iravani, P. "Object recognition combining vision and touch."
*Robotics and Biomimetics* 4, 2 (2017). doi:10.1186/s40638-017-0058-2.
Platt, J. "Probabilistic outputs for support vector machines" (1999); Lin, Lin & Weng,
"A note on Platt's probabilistic outputs for support vector machines", *Machine Learning* 68 (2007).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from numbers import Integral, Real

import numpy as np
from scipy.special import logsumexp
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.decomposition import PCA
from sklearn.model_selection import StratifiedKFold
from sklearn.svm import SVC
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, check_random_state, validate_data

__all__ = ["CorradiTouchClassifier", "CorradiVisionClassifier", "platt_scaling", "touch_sequences"]


# --------------------------------------------------------------------------------------------------
# Touch sequences: one touch, a fixed number of touches, or a varying number per case
# --------------------------------------------------------------------------------------------------


def touch_sequences(X, n_features: int | None = None, *, modality: str = "touch") -> list[np.ndarray]:
    """Normalise the ways of passing touches into one list of ``(m_i, n_features)`` arrays.

    ``X`` may be a 2-D array ``(n_cases, n_features)`` (one touch per case), a 3-D array
    ``(n_cases, m, n_features)`` (``m`` touches per case; rows that are all NaN are padding and
    skipped), a sequence of 1-D/2-D arrays (one sequence per case, lengths may differ), or a
    :class:`~hapticlearn.MultimodalArrays` (or dict) whose ``modality`` is one of those. A case
    with no touch (``None``, an empty array or only NaN rows) gives a ``(0, n_features)`` array.
    """
    if isinstance(X, Mapping):
        if modality not in X:
            raise KeyError(f"touch_sequences: no modality {modality!r} in X; it has {list(X)}")
        X = X[modality]
    if isinstance(X, np.ndarray) and X.dtype != object:
        if X.ndim == 2:
            seqs = [row[None, :] for row in X]
        elif X.ndim == 3:
            seqs = list(X)
        else:
            raise ValueError(f"touches must be a 2-D or 3-D array, got shape {X.shape}")
    else:
        seqs = []
        for i, case in enumerate(X):
            if case is None:
                seqs.append(np.empty((0, n_features or 0)))
                continue
            case = np.asarray(case, dtype=float)
            if case.ndim == 1:
                case = case[None, :] if case.size else case.reshape(0, n_features or 0)
            if case.ndim != 2:
                raise ValueError(f"case {i}: a touch sequence must be 1-D or 2-D, got shape {case.shape}")
            seqs.append(case)
    out = []
    for i, case in enumerate(seqs):
        case = np.asarray(case, dtype=float)
        if case.shape[0]:
            case = case[~np.all(np.isnan(case), axis=1)]
        if n_features is not None and case.shape[0] and case.shape[1] != n_features:
            raise ValueError(f"case {i}: touches have {case.shape[1]} features, the model was fitted with {n_features}")
        if n_features is not None and not case.shape[0]:
            case = np.empty((0, n_features))
        if np.isnan(case).any():
            raise ValueError(f"case {i}: a touch has NaN features (only whole-NaN padding rows are allowed)")
        out.append(case)
    return out


class CorradiTouchClassifier(ClassifierMixin, BaseEstimator):
    """Kernel-density touch model with sequential Bayesian accumulation (Corradi et al. 2017, eq. 1).

    Each class ``C`` is modelled by ``P(t | C) = 1/n_C Σ_i N(t | X_{C,i}, W)``: a Gaussian centred on
    each of its training vectors, all sharing the covariance ``W`` of the whole training set (after
    the optional PCA). The touches ``t_1..t_m`` of one case are assumed independent given the class,
    so ``log P(C | t_1..m) = Σ_j log P(t_j | C) + log P(C) + const``, summed in log space (stable
    for any number of touches) and normalised with ``logsumexp``.

    Parameters
    ----------
    n_components : int or None, default=20
        Principal components kept (the paper's 20), fitted on the training touches; clipped to
        ``min(n_samples - 1, n_features)``. ``None`` uses the features as given.
    covariance : {"full", "diag"}, default="full"
        ``W`` as the full covariance of the training vectors or only its diagonal (the paper notes
        the two are nearly equal after PCA).
    bandwidth : float or "loo", default=1.0
        Scale of the kernels: ``W`` is multiplied by ``bandwidth ** 2``. The paper uses 1, which on
        VT60 gives badly over-confident posteriors (they then swamp the other modality in a product).
        ``"loo"`` picks the value of ``bandwidth_grid`` with the smallest leave-one-out log-loss of
        ``P(C | t)`` on the training touches (each touch scored without its own kernel), a
        calibration that uses training data only.
    bandwidth_grid : sequence of float, default=(0.5, 0.75, 1, 1.5, 2, 3, 4, 6, 8)
        Candidates for ``bandwidth="loo"``.
    prior : {"uniform", "empirical"}, default="uniform"
        ``P(C)``: uniform, or the class frequencies of the training touches.
    reg : float, default=1e-6
        Ridge added to ``W`` as a fraction of its mean variance, so that ``W`` is invertible.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    pca_ : PCA or None
    train_vectors_ : ndarray of shape (n_train, d)
        Training vectors after PCA (the kernel centres).
    covariance_ : ndarray of shape (d, d)
        ``W`` (with ridge and bandwidth).
    bandwidth_ : float
        The bandwidth used (``bandwidth``, or the one chosen by leave-one-out).
    class_log_prior_ : ndarray of shape (n_classes,)
    n_train_samples_ : int
        Number of training touches (the weight of this modality in eq. 7).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = np.r_[rng.normal(0, 1, (20, 5)), rng.normal(2, 1, (20, 5))]
    >>> y = np.repeat([0, 1], 20)
    >>> clf = CorradiTouchClassifier(n_components=None).fit(X, y)
    >>> clf.predict_proba(rng.normal(2, 1, (1, 3, 5))).round(2)  # one case, three touches
    array([[0.01, 0.99]])
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left"), None],
        "covariance": [StrOptions({"full", "diag"})],
        "bandwidth": [Interval(Real, 0, None, closed="neither"), StrOptions({"loo"})],
        "bandwidth_grid": ["array-like"],
        "prior": [StrOptions({"uniform", "empirical"})],
        "reg": [Interval(Real, 0, None, closed="left")],
    }

    def __init__(
        self,
        *,
        n_components=20,
        covariance="full",
        bandwidth=1.0,
        bandwidth_grid=(0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 8.0),
        prior="uniform",
        reg=1e-6,
    ):
        self.n_components = n_components
        self.covariance = covariance
        self.bandwidth = bandwidth
        self.bandwidth_grid = bandwidth_grid
        self.prior = prior
        self.reg = reg

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Store the training touches (one touch per row) and estimate ``W``."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        self.classes_, y_idx = np.unique(y, return_inverse=True)
        n, d = X.shape
        if self.n_components is not None and n >= 2:
            k = max(1, min(self.n_components, n - 1, d))
            self.pca_ = PCA(n_components=k).fit(X)
            Z = self.pca_.transform(X)
        else:
            self.pca_ = None
            Z = X
        d_z = Z.shape[1]
        if n >= 2:
            W = np.atleast_2d(np.cov(Z, rowvar=False))
        else:
            W = np.eye(d_z)
        if self.covariance == "diag":
            W = np.diag(np.diag(W))
        mean_var = float(np.trace(W)) / d_z
        W = W + (self.reg * mean_var if mean_var > 0 else 1.0) * np.eye(d_z)
        self.train_vectors_ = Z
        self._train_class = y_idx
        self._class_counts = np.bincount(y_idx, minlength=len(self.classes_))
        if self.prior == "uniform":
            self.class_log_prior_ = np.full(len(self.classes_), -np.log(len(self.classes_)))
        else:
            self.class_log_prior_ = np.log(self._class_counts / n)
        if isinstance(self.bandwidth, str):
            self.bandwidth_ = self._loo_bandwidth(Z, y_idx, W)
        else:
            self.bandwidth_ = float(self.bandwidth)
        W = W * self.bandwidth_**2
        self.covariance_ = W
        self._chol = np.linalg.cholesky(W)
        self._log_norm = -np.log(np.diag(self._chol)).sum() - 0.5 * d_z * np.log(2 * np.pi)
        from scipy.linalg import solve_triangular

        self._train_white = solve_triangular(self._chol, Z.T, lower=True).T
        self.n_train_samples_ = n
        return self

    def _loo_bandwidth(self, Z: np.ndarray, y_idx: np.ndarray, W: np.ndarray) -> float:
        """Bandwidth of ``bandwidth_grid`` with the smallest leave-one-out log-loss of the class posterior."""
        grid = np.asarray(self.bandwidth_grid, dtype=float).ravel()
        if not len(grid) or np.any(grid <= 0):
            raise ValueError(f"bandwidth_grid must hold positive values, got {self.bandwidth_grid!r}")
        K, n, d = len(self.classes_), len(Z), Z.shape[1]
        counts = self._class_counts - np.eye(K, dtype=int)[y_idx]  # (n, K): each class's size without i
        scorable = counts[np.arange(n), y_idx] > 0  # a touch alone in its class cannot be left out
        if K < 2 or not scorable.any():
            return 1.0
        L = np.linalg.cholesky(W)
        from scipy.linalg import solve_triangular

        U = solve_triangular(L, Z.T, lower=True).T
        sq = (U**2).sum(axis=1)
        maha = np.maximum(sq[:, None] + sq[None, :] - 2 * U @ U.T, 0.0)
        np.fill_diagonal(maha, np.inf)  # leave each touch out of its own kernel sum
        onehot = np.eye(K)[y_idx]  # (n, K)
        losses = []
        for h in grid:
            log_k = -0.5 * maha / h**2 - d * np.log(h)
            m = log_k.max(axis=1, keepdims=True)
            m = np.where(np.isfinite(m), m, 0.0)
            sums = np.exp(log_k - m) @ onehot  # (n, K)
            with np.errstate(divide="ignore"):
                ll = np.log(sums) + m - np.log(np.maximum(counts, 1))
            ll = np.where(counts > 0, ll, -np.inf) + self.class_log_prior_
            post = ll - logsumexp(ll, axis=1, keepdims=True)
            losses.append(-np.mean(post[np.arange(n), y_idx][scorable]))
        return float(grid[int(np.nanargmin(losses))])

    def _transform(self, T: np.ndarray) -> np.ndarray:
        return self.pca_.transform(T) if self.pca_ is not None else T

    def touch_log_likelihood(self, T) -> np.ndarray:
        """``log P(t | C)`` of single touches: array ``(n_touches, n_classes)``."""
        check_is_fitted(self)
        T = np.asarray(T, dtype=float)
        if T.ndim != 2 or T.shape[1] != self.n_features_in_:
            raise ValueError(f"touches must have shape (n_touches, {self.n_features_in_}), got {T.shape}")
        if not T.shape[0]:
            return np.empty((0, len(self.classes_)))
        from scipy.linalg import solve_triangular

        # Mahalanobis distances to every training vector: whiten with the Cholesky factor of W, then
        # |u - v|^2 = |u|^2 + |v|^2 - 2 u.v as one matrix product.
        U = solve_triangular(self._chol, self._transform(T).T, lower=True).T
        V = self._train_white
        maha = np.maximum((U**2).sum(axis=1)[:, None] + (V**2).sum(axis=1)[None, :] - 2 * U @ V.T, 0.0)
        log_kernel = self._log_norm - 0.5 * maha
        out = np.empty((U.shape[0], len(self.classes_)))
        for c in range(len(self.classes_)):
            out[:, c] = logsumexp(log_kernel[:, self._train_class == c], axis=1) - np.log(self._class_counts[c])
        return out

    def _case_log_likelihoods(self, X) -> list[np.ndarray]:
        check_is_fitted(self)
        seqs = touch_sequences(X, self.n_features_in_)
        lengths = [len(s) for s in seqs]
        flat = np.concatenate(seqs, axis=0) if seqs else np.empty((0, self.n_features_in_))
        ll = self.touch_log_likelihood(flat)
        return np.split(ll, np.cumsum(lengths)[:-1]) if seqs else []

    def _normalise(self, log_joint: np.ndarray) -> np.ndarray:
        return log_joint - logsumexp(log_joint, axis=-1, keepdims=True)

    def predict_log_proba(self, X) -> np.ndarray:
        """``log P(C | t_1..m)`` per case; a case without touches gets the prior."""
        per_case = self._case_log_likelihoods(X)
        log_joint = np.array([ll.sum(axis=0) + self.class_log_prior_ for ll in per_case]).reshape(
            -1, len(self.classes_)
        )
        return self._normalise(log_joint)

    def predict_proba(self, X) -> np.ndarray:
        """``P(C | t_1..m)`` per case. ``X``: ``(n, d)``, ``(n, m, d)`` (NaN rows = padding) or a list of sequences."""
        return np.exp(self.predict_log_proba(X))

    def predict(self, X) -> np.ndarray:
        """Most probable class per case."""
        return self.classes_[np.argmax(self.predict_log_proba(X), axis=1)]

    def staged_predict_proba(self, X, max_touches: int | None = None) -> Iterator[np.ndarray]:
        """Posteriors after the first 1, 2, … touches of every case (cases with fewer keep their last)."""
        per_case = self._case_log_likelihoods(X)
        m_max = max((len(ll) for ll in per_case), default=0)
        if max_touches is not None:
            m_max = min(m_max, max_touches)
        cums = [np.cumsum(ll, axis=0) for ll in per_case]
        for m in range(1, m_max + 1):
            log_joint = np.array(
                [
                    (c[min(m, len(c)) - 1] if len(c) else np.zeros(len(self.classes_))) + self.class_log_prior_
                    for c in cums
                ]
            ).reshape(-1, len(self.classes_))
            yield np.exp(self._normalise(log_joint))


# --------------------------------------------------------------------------------------------------
# Vision: one-vs-all RBF SVMs with Platt scaling
# --------------------------------------------------------------------------------------------------


def platt_scaling(scores, y, *, max_iter: int = 100, tol: float = 1e-10) -> tuple[float, float]:
    """Fit ``P(y=1 | s) = 1 / (1 + exp(A s + B))`` by maximum likelihood (Platt 1999).

    Uses Platt's smoothed targets ``(N+ + 1)/(N+ + 2)`` and ``1/(N- + 2)`` and the Newton method with
    backtracking of Lin, Lin & Weng (2007), which is numerically safe for separable scores.

    Why a second Platt scaling beside scikit-learn's (``CalibratedClassifierCV(method="sigmoid")``, whose
    fit is ``sklearn.calibration._sigmoid_calibration``): the same rule and the same answer (over 200 random
    problems of 20-400 scores the probabilities differ by at most 3e-7; tested), but scikit-learn's L-BFGS fit
    took 127 ms per call against 1.8 ms here for 60 scores (2-core dev machine, loaded), and the
    corradi2017 reproduction calibrates one sigmoid per class for every vision model of every pipeline and
    fold (thousands of calls), where it would dominate the run time.

    Parameters
    ----------
    scores : array-like of shape (n_samples,)
        Decision values.
    y : array-like of shape (n_samples,)
        Binary targets (truthy = positive).

    Returns
    -------
    A, B : float
    """
    s = np.asarray(scores, dtype=float).ravel()
    pos = np.asarray(y).astype(bool).ravel()
    n_pos, n_neg = int(pos.sum()), int((~pos).sum())
    hi, lo = (n_pos + 1.0) / (n_pos + 2.0), 1.0 / (n_neg + 2.0)
    t = np.where(pos, hi, lo)
    A, B = 0.0, np.log((n_neg + 1.0) / (n_pos + 1.0))
    sigma = 1e-12

    def objective(a, b):
        f = s * a + b
        return float(np.sum(np.where(f >= 0, t * f + np.log1p(np.exp(-f)), (t - 1) * f + np.log1p(np.exp(f)))))

    fval = objective(A, B)
    for _ in range(max_iter):
        f = s * A + B
        p = np.where(f >= 0, np.exp(-f) / (1 + np.exp(-f)), 1 / (1 + np.exp(f)))
        q = 1 - p
        d2 = p * q
        h11 = sigma + np.sum(s * s * d2)
        h22 = sigma + np.sum(d2)
        h21 = np.sum(s * d2)
        d1 = t - p
        g1, g2 = np.sum(s * d1), np.sum(d1)
        if abs(g1) < 1e-5 and abs(g2) < 1e-5:
            break
        det = h11 * h22 - h21 * h21
        dA = -(h22 * g1 - h21 * g2) / det
        dB = -(-h21 * g1 + h11 * g2) / det
        gd = g1 * dA + g2 * dB
        step = 1.0
        while step >= 1e-10:
            new_f = objective(A + step * dA, B + step * dB)
            if new_f < fval + 1e-4 * step * gd:
                A, B, fval = A + step * dA, B + step * dB, new_f
                break
            step /= 2
        else:
            break
        if abs(gd) < tol:
            break
    return float(A), float(B)


def _sigmoid(f: np.ndarray) -> np.ndarray:
    return np.where(f >= 0, np.exp(-f) / (1 + np.exp(-f)), 1 / (1 + np.exp(f)))


class CorradiVisionClassifier(ClassifierMixin, BaseEstimator):
    """One-vs-all RBF SVMs with Platt scaling on bag-of-visual-words histograms (Corradi et al. 2017, eq. 3).

    For each class ``C`` a binary RBF SVM (``C`` versus the rest) gives a score ``s_C(v)``;
    Platt scaling maps it to ``P(C | v) = 1 / (1 + exp(A_C s_C(v) + B_C))``. The per-class
    probabilities are normalised to sum to one so they can be fused with other posteriors.

    Parameters
    ----------
    C : float, default=10.0
        SVM regularisation.
    gamma : float or {"scale", "auto"}, default="scale"
        RBF kernel width (as in :class:`sklearn.svm.SVC`).
    platt_cv : int or None, default=3
        Platt's ``A, B`` are fitted on out-of-fold scores from this many stratified folds (Platt's
        advice, less over-confident); ``None`` fits them on the training scores, as the paper
        states. A class with fewer positives than folds falls back to the training scores.
    normalize : bool, default=True
        Divide the one-vs-all probabilities by their sum.
    random_state : int, RandomState or None, default=None
        Seeds the folds.

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    estimators_ : list of SVC or None
        One binary SVM per class (``None`` when the training set has a single class).
    platt_ : ndarray of shape (n_classes, 2)
        ``(A, B)`` per class.
    n_train_samples_ : int
    """

    _parameter_constraints: dict = {
        "C": [Interval(Real, 0, None, closed="neither")],
        "gamma": [StrOptions({"scale", "auto"}), Interval(Real, 0, None, closed="neither")],
        "platt_cv": [Interval(Integral, 2, None, closed="left"), None],
        "normalize": ["boolean"],
        "random_state": ["random_state"],
    }

    def __init__(self, *, C=10.0, gamma="scale", platt_cv=3, normalize=True, random_state=None):
        self.C = C
        self.gamma = gamma
        self.platt_cv = platt_cv
        self.normalize = normalize
        self.random_state = random_state

    def _svc(self) -> SVC:
        return SVC(C=self.C, gamma=self.gamma, kernel="rbf")

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        """Fit one binary SVM and one Platt sigmoid per class."""
        X, y = validate_data(self, X, y, dtype=np.float64)
        check_classification_targets(y)
        self.classes_, y_idx = np.unique(y, return_inverse=True)
        self.n_train_samples_ = X.shape[0]
        n_classes = len(self.classes_)
        self.estimators_: list[SVC | None] = []
        self.platt_ = np.zeros((n_classes, 2))
        if n_classes == 1:
            self.estimators_ = [None]
            return self
        rng = check_random_state(self.random_state)
        for c in range(n_classes):
            target = (y_idx == c).astype(int)
            svc = self._svc().fit(X, target)
            n_pos = int(target.sum())
            n_neg = len(target) - n_pos
            if self.platt_cv is not None and min(n_pos, n_neg) >= self.platt_cv:
                scores = np.empty(len(target))
                folds = StratifiedKFold(self.platt_cv, shuffle=True, random_state=rng.randint(2**31 - 1))
                for train, test in folds.split(X, target):
                    scores[test] = self._svc().fit(X[train], target[train]).decision_function(X[test])
            else:
                scores = svc.decision_function(X)
            # SVC's decision_function is positive for class 1; Platt's sigmoid has A < 0 for that sign.
            self.platt_[c] = platt_scaling(scores, target)
            self.estimators_.append(svc)
        return self

    def decision_function(self, X) -> np.ndarray:
        """SVM scores ``s_C(v)``: array ``(n_samples, n_classes)``."""
        check_is_fitted(self)
        X = validate_data(self, X, dtype=np.float64, reset=False)
        if self.estimators_[0] is None:
            return np.zeros((X.shape[0], 1))
        return np.column_stack([est.decision_function(X) for est in self.estimators_])

    def predict_proba(self, X) -> np.ndarray:
        """``P(C | v)``: Platt probabilities per class (normalised to sum 1 when ``normalize``)."""
        scores = self.decision_function(X)
        if self.estimators_[0] is None:
            return np.ones_like(scores)
        proba = _sigmoid(scores * self.platt_[:, 0] + self.platt_[:, 1])
        if self.normalize:
            proba = proba / np.maximum(proba.sum(axis=1, keepdims=True), np.finfo(float).tiny)
        return proba

    def predict(self, X) -> np.ndarray:
        """Most probable class per image."""
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
