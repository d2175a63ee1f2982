"""Decision-level fusion of probabilistic classifiers over modalities, with missing modalities (Corradi et al. 2017).

Every estimator here takes named per-modality classifiers, ``[("vision", clf_v), ("touch", clf_t), ...]``,
and data as a :class:`~hapticlearn.MultimodalArrays` (or a plain dict ``{modality: X_m}``, read the same way),
so :class:`~hapticlearn.evaluation.Evaluation` and ``cross_validate`` can slice cases. What one case holds:

* a **sequence modality** is a 3-D array ``(n_cases, m, d)`` (touches): rows that are all NaN are padding;
  at fit every element is one training row with its case's label, at predict the sequence is accumulated;
* any other array has one item per case: a 2-D array ``(n_cases, d)`` of vectors, or an object array of
  per-case items (images, keypoint descriptor sets) handed to the modality's estimator as a list.

Training data of different modalities need not be paired: unpaired samples are cases that lack the other
modalities, or (plain dicts) ``y`` is a dict of label arrays, one per modality.

Missing modalities
------------------
* **At fit**: a modality with no data (key absent, ``None``, or every case missing) is left out;
  ``modalities_`` lists the modalities that were fitted and predictions use only those.
* **At predict**: a case lacks a modality when its entry is ``None`` or all NaN (a NaN row of a 2-D
  array, an all-NaN ``(m, d)`` block of a 3-D touch array, ``None`` in an object array). Each case is fused
  over the modalities it has; a case with exactly one modality gets that modality's posterior
  unchanged; a case with none gets the uniform distribution. :meth:`modalities_used` returns the
  ``(n_cases, n_modalities)`` mask behind every prediction, and ``predict_proba(X, return_modalities=True)``
  returns it with the probabilities.
* **Classes a modality never saw** (e.g. a training budget too small to give every object a photo)
  get probability 0 from that modality; the product rule floors it at ``min_proba``, the average
  simply adds nothing, the nearest-neighbour rule charges that class the largest distance of the
  classes that modality knows.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from numbers import Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin, clone
from sklearn.utils.validation import check_is_fitted

from .._multimodal import MultimodalArrays

__all__ = [
    "ConcatenationNNFusion",
    "PosteriorProductFusion",
    "SequencePrefix",
    "WeightedAverageFusion",
    "fractional_distance",
    "posterior_product",
    "weighted_average",
]


# --------------------------------------------------------------------------------------------------
# Functional rules
# --------------------------------------------------------------------------------------------------


def posterior_product(probas: Sequence[np.ndarray], *, min_proba: float = 1e-12) -> np.ndarray:
    """Normalised product of posteriors, ``P(C | x_1..x_M) ∝ Π_m P(C | x_m)`` (paper eq. 5).

    Valid when the modalities are conditionally independent given the class and the class prior is
    uniform. Computed in log space; each probability is first floored at ``min_proba`` so that one
    modality's hard zero does not veto a class outright (it only votes strongly against it).
    """
    probas = [np.asarray(p, dtype=float) for p in probas]
    if not probas:
        raise ValueError("need at least one posterior")
    log = sum(np.log(np.maximum(p, min_proba)) for p in probas)
    log = log - log.max(axis=-1, keepdims=True)
    out = np.exp(log)
    return out / out.sum(axis=-1, keepdims=True)


def weighted_average(probas: Sequence[np.ndarray], weights: Sequence[float]) -> np.ndarray:
    """Weighted average of posteriors, ``Σ_m w_m P(C | x_m) / Σ_m w_m`` (paper eq. 7)."""
    probas = [np.asarray(p, dtype=float) for p in probas]
    w = np.asarray(weights, dtype=float)
    if len(w) != len(probas):
        raise ValueError(f"got {len(w)} weights for {len(probas)} posteriors")
    if np.any(w < 0) or w.sum() <= 0:
        raise ValueError(f"weights must be non-negative with a positive sum, got {w.tolist()}")
    return sum(wi * p for wi, p in zip(w, probas)) / w.sum()


def fractional_distance(A, B, *, p: float = 0.1, root: bool = True, chunk: int = 2_000_000) -> np.ndarray:
    """Pairwise fractional ``L_p`` distance, ``(Σ_k |a_k - b_k|^p)^(1/p)`` (Aggarwal et al. 2001).

    For ``p < 1`` this is not a metric (no triangle inequality) but it keeps nearest neighbours
    meaningful in high dimension, which is why Corradi et al. use ``p = 0.1`` (eq. 6).

    Parameters
    ----------
    A : array-like of shape (n_a, d)
    B : array-like of shape (n_b, d)
    p : float, default=0.1
    root : bool, default=True
        Take the ``1/p`` root. Without it the ranking of neighbours is the same but sums of
        distances over modalities differ.
    chunk : int
        Rows of ``A`` are processed so that at most about this many differences are held at once.

    Returns
    -------
    ndarray of shape (n_a, n_b)
    """
    A = np.atleast_2d(np.asarray(A, dtype=float))
    B = np.atleast_2d(np.asarray(B, dtype=float))
    if A.shape[1] != B.shape[1]:
        raise ValueError(f"A has {A.shape[1]} features and B has {B.shape[1]}")
    out = np.empty((A.shape[0], B.shape[0]))
    step = max(1, chunk // max(1, B.size))
    for start in range(0, A.shape[0], step):
        diff = np.abs(A[start : start + step, None, :] - B[None, :, :])
        out[start : start + step] = (diff**p).sum(axis=-1)
    return out ** (1.0 / p) if root else out


# --------------------------------------------------------------------------------------------------
# Multimodal input helpers
# --------------------------------------------------------------------------------------------------


def _is_sequence_input(X) -> bool:
    """A sequence modality is a 3-D numeric array ``(n_cases, m, d)``; anything else has one item per case."""
    return isinstance(X, np.ndarray) and X.dtype != object and X.ndim == 3


def _available(X, n: int | None = None) -> np.ndarray:
    """Boolean mask: which cases have this modality."""
    if X is None:
        if n is None:
            raise ValueError("cannot tell the number of cases when every modality is missing")
        return np.zeros(n, dtype=bool)
    if isinstance(X, np.ndarray) and X.dtype != object:
        if X.ndim == 1:
            raise ValueError("a modality's data must have one row (or one sequence) per case, got a 1-D array")
        flat = X.reshape(X.shape[0], -1)
        return ~np.all(np.isnan(flat), axis=1) if flat.shape[1] else np.zeros(X.shape[0], dtype=bool)
    mask = []
    for case in X:
        if case is None:
            mask.append(False)
            continue
        arr = np.asarray(case, dtype=float)
        mask.append(bool(arr.size) and not np.all(np.isnan(arr)))
    return np.asarray(mask, dtype=bool)


def _take(X, idx: np.ndarray):
    """Cases ``idx`` of one modality; per-case items (object arrays, lists) as a list, for image estimators."""
    if isinstance(X, np.ndarray) and X.dtype != object:
        return X[idx]
    idx = np.flatnonzero(idx) if np.asarray(idx).dtype == bool else idx
    return [X[i] for i in idx]


def _n_cases(X: Mapping, names: Sequence[str]) -> int:
    lengths = {name: len(X[name]) for name in names if X.get(name) is not None}
    if not lengths:
        raise ValueError(f"no modality given; expected some of {list(names)}")
    if len(set(lengths.values())) > 1:
        raise ValueError(f"modalities have different numbers of cases: {lengths}")
    return next(iter(lengths.values()))


def _rows_for_fit(Xm, ym: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Training rows of one modality: sequences of touches are flattened, each touch keeps its case's label."""
    mask = _available(Xm, len(ym))
    if not _is_sequence_input(Xm):
        return _take(Xm, mask), ym[mask]
    flat = Xm[mask].reshape(-1, Xm.shape[2])
    keep = ~np.all(np.isnan(flat), axis=1)
    return flat[keep], np.repeat(ym[mask], Xm.shape[1])[keep]


def _check_dict(X, what: str) -> Mapping:
    if not isinstance(X, Mapping):
        raise TypeError(f"{what} must be MultimodalArrays or a dict {{modality: data}}, got {type(X).__name__}")
    return X


def _labels_for(y, name: str, Xm) -> np.ndarray:
    if isinstance(y, Mapping):
        if name not in y:
            raise ValueError(f"y has no labels for modality {name!r}")
        ym = np.asarray(y[name])
    else:
        ym = np.asarray(y)
    if len(ym) != len(Xm):
        raise ValueError(f"modality {name!r} has {len(Xm)} cases but {len(ym)} labels")
    return ym


class SequencePrefix(TransformerMixin, BaseEstimator):
    """Keep the first ``n`` elements of a sequence modality: the first ``n`` touches of every case.

    A step in front of a fusion, ``make_pipeline(SequencePrefix(5), fusion)``, scores it with five touches at
    test (a learning curve over touches is one pipeline per ``n``). Cases with fewer elements keep theirs.

    Parameters
    ----------
    n : int, default=1
    modality : str, default="touch"
        The sequence modality, a 3-D array ``(n_cases, m, d)`` of :class:`~hapticlearn.MultimodalArrays`.

    Examples
    --------
    >>> X = MultimodalArrays({"touch": np.ones((2, 4, 3)), "vision": np.zeros((2, 5))})
    >>> SequencePrefix(2).fit_transform(X)["touch"].shape
    (2, 2, 3)
    """

    def __init__(self, n=1, *, modality="touch"):
        self.n = n
        self.modality = modality

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.requires_fit = False
        tags.input_tags.two_d_array = False
        return tags

    def fit(self, X, y=None):
        """Check ``n``; learns nothing."""
        if not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ValueError(f"SequencePrefix: n must be a positive integer, got {self.n!r}")
        return self

    def transform(self, X) -> MultimodalArrays:
        """``X`` with its sequence modality cut to the first ``n`` elements."""
        self.fit(X)
        X = _check_dict(X, "X")
        if not _is_sequence_input(X.get(self.modality)):
            raise ValueError(f"SequencePrefix: modality {self.modality!r} is not a 3-D sequence array in X")
        return MultimodalArrays({k: v[:, : self.n] if k == self.modality else v for k, v in X.items()})


class _ModalityFusionBase(ClassifierMixin, BaseEstimator):
    """Shared machinery: per-modality fitting, class alignment, missing-modality masks."""

    def _modality_names(self) -> list[str]:
        names = [name for name, _ in self._items()]
        if len(set(names)) != len(names):
            raise ValueError(f"modality names must be unique, got {names}")
        return names

    def _items(self) -> list[tuple[str, object]]:
        raise NotImplementedError

    def _fit_one(self, est, X, y):
        return clone(est).fit(X, y)

    def _fit_modalities(self, X, y, prefit: bool = False) -> None:
        names = self._modality_names()
        self.estimators_: dict[str, object] = {}
        self.n_train_samples_: dict[str, int] = {}
        if prefit:
            for name, est in self._items():
                if est is None or (isinstance(est, str) and est == "drop"):
                    continue
                check_is_fitted(est)
                self.estimators_[name] = est
                n_train = getattr(est, "n_train_samples_", None)
                if n_train is None and X is not None and X.get(name) is not None:
                    n_train = len(_rows_for_fit(X[name], _labels_for(y, name, X[name]))[1])
                self.n_train_samples_[name] = n_train
        else:
            X = _check_dict(X, "X")
            unknown = sorted(set(X) - set(names))
            if unknown:
                raise ValueError(f"X has modalities {unknown} that no estimator is named after; estimators: {names}")
            for name, est in self._items():
                Xm = X.get(name)
                if Xm is None or est is None or (isinstance(est, str) and est == "drop"):
                    continue
                rows, labels = _rows_for_fit(Xm, _labels_for(y, name, Xm))
                if not len(labels):
                    continue
                self.estimators_[name] = self._fit_one(est, rows, labels)
                self.n_train_samples_[name] = len(labels)
            if not self.estimators_:
                raise ValueError(f"no modality has training data; expected some of {names}")
        self.modalities_ = [name for name in names if name in self.estimators_]
        self.classes_ = np.unique(np.concatenate([np.asarray(self._classes_of(n)) for n in self.modalities_]))

    def _classes_of(self, name: str) -> np.ndarray:
        return self.estimators_[name].classes_

    def modalities_used(self, X) -> np.ndarray:
        """Boolean mask ``(n_cases, n_modalities)``: which of ``modalities_`` each prediction uses."""
        check_is_fitted(self)
        X = _check_dict(X, "X")
        n = _n_cases(X, list(X))
        return np.column_stack([_available(X.get(name), n) for name in self.modalities_])

    def _aligned(self, name: str, P_sub: np.ndarray, rows: np.ndarray) -> np.ndarray:
        P = np.zeros((len(rows), len(self.classes_)))
        cols = np.searchsorted(self.classes_, self._classes_of(name))
        P[np.ix_(rows, cols)] = P_sub
        return P

    def _modality_probas(self, X) -> tuple[list[np.ndarray], np.ndarray]:
        """Aligned posteriors per modality (zeros where missing) and the availability mask."""
        used = self.modalities_used(X)
        probas = []
        for j, name in enumerate(self.modalities_):
            P_sub = self.estimators_[name].predict_proba(_take(X[name], used[:, j])) if used[:, j].any() else 0.0
            probas.append(self._aligned(name, P_sub, used[:, j]))
        return probas, used

    def predict(self, X) -> np.ndarray:
        """Most probable class per case."""
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]

    def predict_proba(self, X, return_modalities: bool = False):
        """Fused ``P(C | available modalities)`` per case; optionally the mask of modalities used."""
        check_is_fitted(self)
        probas, used = self._modality_probas(X)
        out = self._fuse(probas, used)
        return (out, used) if return_modalities else out

    def staged_predict_proba(self, X, max_stages: int | None = None):
        """Fused posteriors after 1, 2, … elements of every sequence modality (e.g. touches at test).

        Modalities whose estimator has ``staged_predict_proba`` (the touch model) advance one
        element per stage; the others stay fixed. Equal to ``predict_proba`` on the prefixes, at the
        cost of one pass.
        """
        check_is_fitted(self)
        used = self.modalities_used(X)
        fixed, staged = {}, {}
        for j, name in enumerate(self.modalities_):
            est = self.estimators_[name]
            if not used[:, j].any():
                fixed[j] = self._aligned(name, 0.0, used[:, j])
            elif hasattr(est, "staged_predict_proba") and _is_sequence_input(X[name]):
                staged[j] = est.staged_predict_proba(_take(X[name], used[:, j]), max_stages)
            else:
                fixed[j] = self._aligned(name, est.predict_proba(_take(X[name], used[:, j])), used[:, j])
        if not staged:
            yield self._fuse([fixed[j] for j in range(len(self.modalities_))], used)
            return
        current: dict[int, np.ndarray] = {}
        while True:
            advanced = False
            for j, gen in staged.items():
                nxt = next(gen, None)
                if nxt is not None:
                    current[j] = self._aligned(self.modalities_[j], nxt, used[:, j])
                    advanced = True
            if not advanced:
                return
            yield self._fuse([fixed[j] if j in fixed else current[j] for j in range(len(self.modalities_))], used)

    def _fuse(self, probas: list[np.ndarray], used: np.ndarray) -> np.ndarray:
        n, K = used.shape[0], len(self.classes_)
        out = np.full((n, K), 1.0 / K)
        n_used = used.sum(axis=1)
        single = n_used == 1
        for j in range(len(self.modalities_)):
            rows = single & used[:, j]
            out[rows] = probas[j][rows]
        multi = n_used > 1
        if multi.any():
            # group the multimodal cases by which modalities they have
            for pattern in np.unique(used[multi], axis=0):
                rows = multi & np.all(used == pattern, axis=1)
                js = np.flatnonzero(pattern)
                out[rows] = self._combine([probas[j][rows] for j in js], [self.modalities_[j] for j in js])
        return out

    def _combine(self, probas: list[np.ndarray], names: list[str]) -> np.ndarray:
        raise NotImplementedError


class PosteriorProductFusion(_ModalityFusionBase):
    """Fuse classifiers by the normalised product of their posteriors (Corradi et al. 2017, eq. 5).

    ``P(C | x_1..x_M) ∝ Π_m P(C | x_m)``. Exact when the modalities are conditionally independent
    given the class and the prior is uniform; otherwise a strong, simple baseline.

    Parameters
    ----------
    estimators : list of (str, classifier)
        Named per-modality classifiers with ``predict_proba``; names are the keys of ``X``. An
        entry ``None`` or ``"drop"`` is a modality without a model (left out, as if it had no data).
    min_proba : float, default=1e-12
        Floor applied to every posterior before multiplying, so a zero from one modality (a class
        it never saw or rules out) strongly penalises a class instead of vetoing it; with all
        modalities at zero the floor keeps the result defined.
    prefit : bool, default=False
        The estimators are already fitted: ``fit()`` (no data needed) only records their classes.

    Attributes
    ----------
    estimators_ : dict of str to classifier
    modalities_ : list of str
        Modalities that were fitted, in order; the columns of :meth:`modalities_used`.
    classes_ : ndarray
        Union of the modalities' classes.
    n_train_samples_ : dict of str to int

    Examples
    --------
    >>> from sklearn.naive_bayes import GaussianNB
    >>> rng = np.random.default_rng(0)
    >>> y = np.repeat([0, 1, 2], 10)
    >>> X = {"a": rng.normal(y[:, None], 1, (30, 2)), "b": rng.normal(y[:, None], 1, (30, 3))}
    >>> fusion = PosteriorProductFusion([("a", GaussianNB()), ("b", GaussianNB())]).fit(X, y)
    >>> X_test = {"a": np.array([[0.0, 0.0], [np.nan, np.nan]]), "b": np.array([[0.0, 0.0, 0.0], [2.0, 2.0, 2.0]])}
    >>> fusion.predict(X_test), fusion.modalities_used(X_test).tolist()
    (array([0, 2]), [[True, True], [False, True]])
    """

    def __init__(self, estimators, *, min_proba=1e-12, prefit=False):
        self.estimators = estimators
        self.min_proba = min_proba
        self.prefit = prefit

    def _items(self):
        return list(self.estimators)

    def fit(self, X=None, y=None):
        """Fit each modality's classifier on that modality's cases (or only check them when ``prefit``)."""
        if not isinstance(self.min_proba, Real) or not 0 <= self.min_proba < 1:
            raise ValueError(f"min_proba must be in [0, 1), got {self.min_proba!r}")
        self._fit_modalities(X, y, prefit=self.prefit)
        return self

    def _combine(self, probas, names):
        return posterior_product(probas, min_proba=self.min_proba)


class WeightedAverageFusion(_ModalityFusionBase):
    """Fuse classifiers by a weighted average of posteriors (Corradi et al. 2017, eq. 7).

    ``P(C | x) = Σ_m w_m P(C | x_m) / Σ_m w_m``, by default with ``w_m`` the number of training
    samples of modality ``m`` ("the more experience in a modality, the more it counts": vote
    counting). Over a case's available modalities only, so the weights renormalise when one is missing.

    Parameters
    ----------
    estimators : list of (str, classifier)
    weights : "n_train", "equal" or dict of str to float, default="n_train"
        ``"n_train"`` uses each fitted estimator's training-sample count (``n_train_samples_``).
    prefit : bool, default=False

    Attributes
    ----------
    weights_ : dict of str to float
    estimators_, modalities_, classes_, n_train_samples_ : as in :class:`PosteriorProductFusion`
    """

    def __init__(self, estimators, *, weights="n_train", prefit=False):
        self.estimators = estimators
        self.weights = weights
        self.prefit = prefit

    def _items(self):
        return list(self.estimators)

    def fit(self, X=None, y=None):
        """Fit each modality's classifier and resolve the weights."""
        self._fit_modalities(X, y, prefit=self.prefit)
        if isinstance(self.weights, Mapping):
            missing = [m for m in self.modalities_ if m not in self.weights]
            if missing:
                raise ValueError(f"weights has no entry for modalities {missing}")
            self.weights_ = {m: float(self.weights[m]) for m in self.modalities_}
        elif self.weights == "equal":
            self.weights_ = {m: 1.0 for m in self.modalities_}
        elif self.weights == "n_train":
            unknown = [m for m in self.modalities_ if self.n_train_samples_.get(m) is None]
            if unknown:
                raise ValueError(
                    f"cannot tell how many training samples {unknown} had (prefit estimators without "
                    "n_train_samples_); pass weights={modality: weight} or fit with data"
                )
            self.weights_ = {m: float(self.n_train_samples_[m]) for m in self.modalities_}
        else:
            raise ValueError(f"weights must be 'n_train', 'equal' or a dict, got {self.weights!r}")
        if any(w < 0 for w in self.weights_.values()):
            raise ValueError(f"weights must be non-negative, got {self.weights_}")
        return self

    def _combine(self, probas, names):
        w = [self.weights_[n] for n in names]
        if sum(w) <= 0:
            w = [1.0] * len(w)
        return weighted_average(probas, w)


class ConcatenationNNFusion(ClassifierMixin, BaseEstimator):
    """Nearest neighbour over concatenated modalities under the fractional ``L_p`` distance (eq. 6).

    The score of class ``C`` for a case is the sum over its modalities of the distance to the
    nearest training vector of class ``C`` in that modality; a modality given as a sequence (touches)
    contributes the mean over the sequence of each element's nearest-neighbour distance. The class
    with the smallest score wins. Training data of different modalities need not be paired.

    Parameters
    ----------
    modalities : list of (str, transformer or "passthrough")
        Named modalities and the transformer (cloned, fitted on that modality's training rows) that
        maps them to the vectors being compared, e.g. a PCA for Zernike moments.
    p : float, default=0.1
        Exponent of the fractional distance.
    root : bool, default=True
        Use ``(Σ|d|^p)^(1/p)``; ``False`` sums ``Σ|d|^p``, which weighs modalities very differently.

    Attributes
    ----------
    transformers_ : dict of str to transformer or None
    train_ : dict of str to (ndarray, ndarray)
        Training vectors and their class indices per modality.
    modalities_, classes_, n_train_samples_ : as in :class:`PosteriorProductFusion`
    """

    def __init__(self, modalities, *, p=0.1, root=True):
        self.modalities = modalities
        self.p = p
        self.root = root

    def fit(self, X, y):
        """Store each modality's (transformed) training vectors."""
        if not isinstance(self.p, Real) or self.p <= 0:
            raise ValueError(f"p must be positive, got {self.p!r}")
        X = _check_dict(X, "X")
        names = [name for name, _ in self.modalities]
        unknown = sorted(set(X) - set(names))
        if unknown:
            raise ValueError(f"X has modalities {unknown} that are not among {names}")
        rows_by, labels_by = {}, {}
        for name in names:
            Xm = X.get(name)
            if Xm is None:
                continue
            rows, labels = _rows_for_fit(Xm, _labels_for(y, name, Xm))
            if len(labels):
                rows_by[name], labels_by[name] = rows, labels
        if not rows_by:
            raise ValueError(f"no modality has training data; expected some of {names}")
        self.modalities_ = [n for n in names if n in rows_by]
        self.classes_ = np.unique(np.concatenate([labels_by[n] for n in self.modalities_]))
        self.transformers_, self.train_, self.n_train_samples_ = {}, {}, {}
        for name, trans in self.modalities:
            if name not in rows_by:
                continue
            rows = rows_by[name]
            if trans is None or (isinstance(trans, str) and trans == "passthrough"):
                self.transformers_[name] = None
            else:
                self.transformers_[name] = clone(trans).fit(rows, labels_by[name])
                rows = self.transformers_[name].transform(rows)
            self.train_[name] = (np.asarray(rows, dtype=float), np.searchsorted(self.classes_, labels_by[name]))
            self.n_train_samples_[name] = len(rows)
        return self

    def modalities_used(self, X) -> np.ndarray:
        """Boolean mask ``(n_cases, n_modalities)``: which of ``modalities_`` each prediction uses."""
        check_is_fitted(self)
        X = _check_dict(X, "X")
        n = _n_cases(X, list(X))
        return np.column_stack([_available(X.get(name), n) for name in self.modalities_])

    def _class_distance(self, name: str, V: np.ndarray) -> np.ndarray:
        """Distance from each row of ``V`` to the nearest training vector of each class: ``(n, K)``."""
        trans = self.transformers_[name]
        if trans is not None:
            V = trans.transform(V)
        train, cls = self.train_[name]
        D = fractional_distance(np.asarray(V, dtype=float), train, p=self.p, root=self.root)
        K = len(self.classes_)
        out = np.full((len(V), K), np.nan)
        for c in np.unique(cls):
            out[:, c] = D[:, cls == c].min(axis=1)
        # classes this modality never saw: charged the largest distance among the classes it knows
        worst = np.nanmax(out, axis=1, keepdims=True)
        return np.where(np.isnan(out), worst, out)

    def _distance_parts(self, X):
        """Per modality: the per-case class distances (fixed) or the per-element distances of sequences."""
        used = self.modalities_used(X)
        n, K = used.shape[0], len(self.classes_)
        fixed, sequences = np.zeros((n, K)), []
        for j, name in enumerate(self.modalities_):
            rows = used[:, j]
            if not rows.any():
                continue
            Xm = _take(X[name], rows)
            if _is_sequence_input(X[name]):
                seqs = [np.atleast_2d(np.asarray(s, dtype=float)) for s in Xm]
                seqs = [s[~np.all(np.isnan(s), axis=1)] for s in seqs]
                lengths = [len(s) for s in seqs]
                d = self._class_distance(name, np.concatenate(seqs, axis=0))
                sequences.append((rows, np.split(d, np.cumsum(lengths)[:-1])))
            else:
                fixed[rows] += self._class_distance(name, Xm)
        return used, fixed, sequences

    def decision_function(self, X, return_modalities: bool = False):
        """Minus the summed distance of eq. 6 per class: ``(n_cases, n_classes)``, higher is better."""
        check_is_fitted(self)
        used, total, sequences = self._distance_parts(X)
        for rows, parts in sequences:
            total[rows] += np.array([part.mean(axis=0) for part in parts])
        score = -total
        return (score, used) if return_modalities else score

    def staged_decision_function(self, X, max_stages: int | None = None):
        """Scores after the first 1, 2, … elements of every sequence modality (the mean over a prefix)."""
        check_is_fitted(self)
        used, fixed, sequences = self._distance_parts(X)
        longest = max((len(p) for _, parts in sequences for p in parts), default=1)
        if max_stages is not None:
            longest = min(longest, max_stages)
        cums = [(rows, [np.cumsum(p, axis=0) for p in parts]) for rows, parts in sequences]
        for m in range(1, longest + 1):
            total = fixed.copy()
            for rows, cum in cums:
                total[rows] += np.array([c[min(m, len(c)) - 1] / min(m, len(c)) for c in cum])
            yield -total

    def predict(self, X) -> np.ndarray:
        """Class with the smallest summed nearest-neighbour distance; a case with no modality gets the first class."""
        return self.classes_[np.argmax(self.decision_function(X), axis=1)]
