"""The dynamic learner of paper 004 (Chu et al.): discrete HMMs per channel group, their likelihoods into an SVM.

Per (EP, sensor) channel group: PCA of the frames (keeping a share of the variance) → linear resampling of every
trial to ``n_timepoints`` rows → k-means vector quantisation into ``n_symbols`` symbols → one
``hmmlearn.hmm.CategoricalHMM`` trained on the positive training trials. The log-likelihood of a trial's symbol
sequence under each group's HMM is a feature; a linear SVM with C chosen by object-aware CV classifies them.
Every stage is fitted on the training trials only (the Penn team also fitted theirs on the test positives:
``docs/evaluation.md``).
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping, Sequence

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, TransformerMixin
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA
from sklearn.exceptions import ConvergenceWarning, UndefinedMetricWarning
from sklearn.model_selection import GridSearchCV
from sklearn.pipeline import make_pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.svm import LinearSVC
from sklearn.utils.validation import check_is_fitted

from ..model_selection import fit_search, object_inner_cv
from ..preprocessing._tactile_base import check_array3d, check_n_channels
from ..preprocessing._tags import haptic_tags
from ._multilabel import binary_classifier_tags, binary_target

__all__ = ["DynamicHMMClassifier", "HMMLikelihoods", "channel_groups_from_names"]

#: Added to every HMM emission probability before renormalising (see :class:`HMMLikelihoods`).
EMISSION_FLOOR = 1e-6


def channel_groups_from_names(names: Sequence[str], *, depth: int = 2) -> dict[str, list[int]]:
    """Group ``"ep/modality/channel"`` names by their first ``depth`` parts: ``{"squeeze/biotac0": [...]}``."""
    out: dict[str, list[int]] = {}
    for i, name in enumerate(names):
        parts = str(name).split("/")
        if len(parts) <= depth:
            raise ValueError(f"channel name {name!r} has fewer than {depth + 1} '/'-separated parts")
        out.setdefault("/".join(parts[:depth]), []).append(i)
    return out


def _resample_rows(x: np.ndarray, n: int) -> np.ndarray:
    """Linearly resample ``x`` of shape (T, p) to (n, p)."""
    if x.shape[0] == n:
        return x
    old = np.linspace(0.0, 1.0, x.shape[0])
    new = np.linspace(0.0, 1.0, n)
    return np.column_stack([np.interp(new, old, col) for col in x.T])


class HMMLikelihoods(TransformerMixin, BaseEstimator):
    """Log-likelihood of each channel group's symbol sequence under an HMM trained on positive training trials.

    Parameters
    ----------
    channel_groups : mapping of str to list of int
        Channel indices (axis 1 of the 3-D input) of every group, e.g. one per EP × sensor.
    n_components : float or int, default=0.97
        PCA components, or share of variance kept.
    n_timepoints : int, default=20
        Rows per trial after resampling (Penn: 20, 25 or 30).
    n_symbols : int, default=10
        k-means symbols (Penn: 5, 10 or 12).
    n_states : int, default=12
        Hidden states (Penn: 12, 15 or 18).
    n_iter : int, default=100
        EM iterations (tolerance 0.01, as Penn).
    train_on : {"positive", "all"}, default="positive"
        Trials an HMM learns from: Penn's positives of the adjective, or every training trial.
    n_init : int, default=4
        k-means restarts (Penn: 100).
    random_state : int, optional

    Every emission probability is floored at :data:`EMISSION_FLOOR` (then renormalised): a symbol that a state never
    emitted in training gets a low likelihood instead of making a test sequence impossible.
    """

    def __init__(
        self,
        channel_groups: Mapping[str, Sequence[int]],
        *,
        n_components: float | int = 0.97,
        n_timepoints: int = 20,
        n_symbols: int = 10,
        n_states: int = 12,
        n_iter: int = 100,
        train_on: str = "positive",
        n_init: int = 4,
        random_state: int | None = None,
    ):
        self.channel_groups = channel_groups
        self.n_components = n_components
        self.n_timepoints = n_timepoints
        self.n_symbols = n_symbols
        self.n_states = n_states
        self.n_iter = n_iter
        self.train_on = train_on
        self.n_init = n_init
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = haptic_tags(super().__sklearn_tags__(), "series_array")
        tags.non_deterministic = self.random_state is None
        tags.target_tags.required = self.train_on == "positive"
        return tags

    def _sequences(self, X: np.ndarray, g: int) -> np.ndarray:
        cols = self.groups_[g][1]
        pca, km = self.pcas_[g], self.kmeans_[g]
        rows = np.stack([_resample_rows(pca.transform(x[cols].T), self.n_timepoints) for x in X])
        return km.predict(rows.reshape(-1, rows.shape[-1])).reshape(len(X), self.n_timepoints)

    def fit(self, X, y=None):
        from hmmlearn.hmm import CategoricalHMM

        X = check_array3d(X, trialset=False)
        if self.train_on not in ("positive", "all"):
            raise ValueError(f"train_on must be 'positive' or 'all', got {self.train_on!r}")
        if self.train_on == "positive":
            if y is None:
                raise ValueError("train_on='positive' needs y (0/1 per trial)")
            _, codes = binary_target(y, allow_single=True)
            if len(codes) != len(X):
                raise ValueError(f"y has {len(codes)} labels for {len(X)} trials")
            train = X[codes == 1]
            if len(train) < 2:
                raise ValueError(f"need at least 2 positive training trials to fit the HMMs, got {len(train)}")
        else:
            train = X
        if not self.channel_groups:
            raise ValueError("channel_groups is empty")
        self.groups_ = [(str(k), list(v)) for k, v in self.channel_groups.items()]
        for name, cols in self.groups_:
            if not cols or max(cols) >= X.shape[1]:
                raise ValueError(f"channel_groups[{name!r}] is out of range for {X.shape[1]} channels")
        self.pcas_, self.kmeans_, self.hmms_ = [], [], []
        for g, (_, cols) in enumerate(self.groups_):
            frames = train[:, cols, :].transpose(0, 2, 1).reshape(-1, len(cols))
            n_comp = self.n_components if len(cols) > 1 else 1
            self.pcas_.append(PCA(n_components=n_comp, random_state=self.random_state).fit(frames))
            rows = np.stack([_resample_rows(self.pcas_[g].transform(x[cols].T), self.n_timepoints) for x in train])
            flat = rows.reshape(-1, rows.shape[-1])
            k = min(self.n_symbols, len(np.unique(flat.round(12), axis=0)))
            self.kmeans_.append(KMeans(k, n_init=self.n_init, random_state=self.random_state).fit(flat))
            seqs = self.kmeans_[g].predict(flat).reshape(len(train), self.n_timepoints)  # = _sequences(train, g)
            hmm = CategoricalHMM(
                n_components=self.n_states,
                n_iter=self.n_iter,
                tol=0.01,
                n_features=self.n_symbols,
                random_state=self.random_state,
                implementation="scaling",
            )
            hmm.fit(seqs.reshape(-1, 1), lengths=[self.n_timepoints] * len(seqs))
            # additive smoothing: a symbol a state never emitted in training must not make a test sequence
            # impossible (the forward pass then underflows instead of giving a low likelihood)
            emission = hmm.emissionprob_ + EMISSION_FLOOR
            hmm.emissionprob_ = emission / emission.sum(axis=1, keepdims=True)
            self.hmms_.append(hmm)
        self.n_features_in_ = X.shape[1]
        self.n_features_out_ = len(self.groups_)
        return self

    def transform(self, X) -> np.ndarray:
        check_is_fitted(self)
        X = check_n_channels(self, check_array3d(X, trialset=False))
        out = np.empty((len(X), len(self.groups_)))
        for g in range(len(self.groups_)):
            for i, seq in enumerate(self._sequences(X, g)):
                out[i, g] = self.hmms_[g].score(seq.reshape(-1, 1))
        return out

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        check_is_fitted(self)
        return np.asarray([f"hmm_loglik/{name}" for name, _ in self.groups_], dtype=object)


class DynamicHMMClassifier(ClassifierMixin, BaseEstimator):
    """Paper 004's dynamic learner for one adjective: :class:`HMMLikelihoods` → standardise → linear SVM (C by CV).

    ``fit(X, y, groups)`` with X 3-D. The SVM's C is chosen by F1 on object-aware folds of the training trials.
    The HMMs are fitted once on all training trials, so those inner folds score trials the HMMs have seen: the
    choice of C is somewhat optimistic (test data is never seen; out-of-fold HMM scores would remove this).
    """

    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    def __init__(
        self,
        channel_groups: Mapping[str, Sequence[int]],
        *,
        n_timepoints: int = 20,
        n_symbols: int = 10,
        n_states: int = 12,
        n_iter: int = 100,
        C_grid: Sequence[float] = (0.01, 0.1, 1.0, 10.0),
        cv: int = 3,
        random_state: int | None = None,
    ):
        self.channel_groups = channel_groups
        self.n_timepoints = n_timepoints
        self.n_symbols = n_symbols
        self.n_states = n_states
        self.n_iter = n_iter
        self.C_grid = C_grid
        self.cv = cv
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = binary_classifier_tags(super().__sklearn_tags__(), "series_array")
        tags.non_deterministic = self.random_state is None
        return tags

    def fit(self, X, y, groups=None):
        X = check_array3d(X, trialset=False)
        self.classes_, y = binary_target(y)
        self.hmm_ = HMMLikelihoods(
            self.channel_groups,
            n_timepoints=self.n_timepoints,
            n_symbols=self.n_symbols,
            n_states=self.n_states,
            n_iter=self.n_iter,
            random_state=self.random_state,
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            F = self.hmm_.fit(X, y).transform(X)
        F = np.nan_to_num(F, nan=-1e6, neginf=-1e6)
        cv, cv_groups = object_inner_cv(y, groups, self.cv, self.random_state)
        svm = make_pipeline(StandardScaler(), LinearSVC(class_weight="balanced", random_state=self.random_state))
        search = GridSearchCV(svm, {"linearsvc__C": list(self.C_grid)}, scoring="f1", cv=cv)
        with warnings.catch_warnings():
            for w in (ConvergenceWarning, UndefinedMetricWarning, UserWarning):
                warnings.simplefilter("ignore", w)
            fit_search(search, F, y, cv_groups)
        self.best_C_ = float(search.best_params_["linearsvc__C"])
        self.svm_ = search.best_estimator_
        self.n_features_in_ = X.shape[1]
        return self

    def _features(self, X):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nan_to_num(self.hmm_.transform(X), nan=-1e6, neginf=-1e6)

    def decision_function(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self.svm_.decision_function(self._features(X))

    def predict(self, X) -> np.ndarray:
        positive = self.decision_function(X) > 0
        return self.classes_[positive.astype(int)]
