"""MiniRocket / MultiRocket random-convolution features (aeon, optional extra ``ts``) on TrialSets."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from scipy.sparse import issparse
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils import check_array
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trialset import TrialSet
from ..preprocessing._tactile_base import check_array3d, check_n_channels
from ..preprocessing._tags import haptic_tags

__all__ = ["RocketFeatures", "MIN_ROCKET_LENGTH"]

#: aeon's MiniRocket/MultiRocket need series of at least 9 time points (the kernel length).
MIN_ROCKET_LENGTH = 9


def _import_rocket(variant: str):
    try:
        from aeon.transformations.collection.convolution_based import MiniRocket, MultiRocket
    except ImportError as err:  # pragma: no cover - depends on the environment
        raise ImportError("RocketFeatures needs aeon: pip install 'hapticlearn[ts]' (or pip install aeon)") from err
    return MiniRocket if variant == "minirocket" else MultiRocket


def _lengthen(X: np.ndarray, n: int, how: str) -> np.ndarray:
    if X.shape[2] >= n:
        return X
    if how == "pad":
        return np.pad(X, ((0, 0), (0, 0), (0, n - X.shape[2])), mode="edge")
    return _interpolate(X, n)


def _interpolate(X: np.ndarray, n: int) -> np.ndarray:
    """Linearly resample every series of ``X`` (cases, channels, time) to ``n`` points over the same span."""
    old = np.linspace(0.0, 1.0, X.shape[2])
    new = np.linspace(0.0, 1.0, n)
    if X.shape[2] == 1:
        return np.repeat(X, n, axis=2)
    return np.apply_along_axis(lambda r: np.interp(new, old, r), 2, X)


class RocketFeatures(TransformerMixin, BaseEstimator):
    """MiniRocket or MultiRocket features of every trial's multichannel series.

    A TrialSet is stacked into ``(n_trials, n_channels, n_timepoints)`` with
    :meth:`~hapticlearn.TrialSet.to_array` (every (EP, modality) block linearly resampled to one
    length, so 100 Hz DC channels and 2200 Hz PAC share an axis); arrays are used as they are. The
    kernels' biases are fitted on the training cases only (aeon's ``fit``).

    Short channels: the 9-point kernels need ``n_timepoints >= 9``. A shorter series (a NICO
    squeeze of few steps, a heavily compressed haptic image) is brought to ``min_length`` by
    repeating its last value (``short="pad"``) or by linear interpolation (``short="resample"``), in
    ``fit`` and ``transform`` alike.

    Parameters
    ----------
    variant : {"minirocket", "multirocket"}, default="minirocket"
    n_kernels : int, default=10000
        Passed to aeon (MultiRocket outputs 8 features per kernel, MiniRocket one).
    n_timepoints : int, optional
        Common length of the stacked blocks (default: the shortest block seen in ``fit``).
    eps, modalities : list of str, optional
    short : {"pad", "resample"}, default="pad"
    min_length : int, default=9
    n_jobs : int, default=1
        aeon's threads (numba) over the kernels; the features do not depend on it. ``fit_transform``
        stacks a TrialSet once.
    random_state : int, optional

    Attributes
    ----------
    rocket_ : aeon transformer
    n_timepoints_ : int
        Length the series are brought to before the kernels.
    """

    _parameter_constraints: dict = {
        "variant": [StrOptions({"minirocket", "multirocket"})],
        "n_kernels": [Interval(Integral, 84, None, closed="left")],
        "n_timepoints": [Interval(Integral, 1, None, closed="left"), None],
        "eps": [list, tuple, None],
        "modalities": [list, tuple, None],
        "short": [StrOptions({"pad", "resample"})],
        "min_length": [Interval(Integral, MIN_ROCKET_LENGTH, None, closed="left")],
        "n_jobs": [Integral],
        "random_state": ["random_state"],
    }

    def __init__(
        self,
        *,
        variant="minirocket",
        n_kernels=10000,
        n_timepoints=None,
        eps=None,
        modalities=None,
        short="pad",
        min_length=MIN_ROCKET_LENGTH,
        n_jobs=1,
        random_state=None,
    ):
        self.variant = variant
        self.n_kernels = n_kernels
        self.n_timepoints = n_timepoints
        self.eps = eps
        self.modalities = modalities
        self.short = short
        self.min_length = min_length
        self.n_jobs = n_jobs
        self.random_state = random_state

    def __sklearn_tags__(self):
        tags = haptic_tags(super().__sklearn_tags__(), "series", two_d_array=True)  # 2-D: one channel
        tags.non_deterministic = self.random_state is None
        return tags

    def _to_array(self, X, n_timepoints=None) -> np.ndarray:
        if isinstance(X, TrialSet):
            return X.to_array(self.eps_, self.modalities_, n_timepoints=n_timepoints, align="resample", antialias=True)
        X = X if issparse(X) else np.asarray(X)
        if X.ndim < 3:  # a univariate collection (n_cases, n_timepoints), as in aeon
            X = check_array(X, dtype=np.float64)[:, np.newaxis, :]
        return check_array3d(X)

    def fit(self, X, y=None):
        self._fit(X)
        return self

    def fit_transform(self, X, y=None, **fit_params) -> np.ndarray:
        """``fit(X).transform(X)`` with ``X`` stacked once (a TrialSet's ``to_array`` is most of the cost)."""
        data = self._fit(X)
        return np.asarray(self.rocket_.transform(data), dtype=float)

    def _fit(self, X) -> np.ndarray:
        """Fit the kernels; returns the stacked, lengthened training data."""
        self._validate_params()
        if isinstance(X, TrialSet):
            self.eps_ = list(self.eps) if self.eps is not None else X._common([t.eps for t in X], "EP")
            data, names = X.to_array(
                self.eps_, self.modalities, n_timepoints=self.n_timepoints, align="resample", antialias=True,
                return_names=True,
            )
            self.modalities_ = list(dict.fromkeys(n.split("/")[1] for n in names))
            self.channel_names_ = names
        else:
            self.eps_ = self.modalities_ = None
            data = self._to_array(X, self.n_timepoints)
        self.n_timepoints_ = data.shape[2]
        self.n_features_in_ = data.shape[1]
        data = _lengthen(data, self.min_length, self.short)
        cls = _import_rocket(self.variant)
        # aeon parallelises over kernels with numba threads (n_jobs), not joblib: a Dask backend does not reach it
        self.rocket_ = cls(n_kernels=self.n_kernels, n_jobs=self.n_jobs, random_state=self.random_state)
        self.rocket_.fit(data)
        self.n_features_out_ = int(self.rocket_.transform(data[:1]).shape[1])
        return data

    def transform(self, X) -> np.ndarray:
        check_is_fitted(self, "rocket_")
        data = check_n_channels(self, self._to_array(X, self.n_timepoints_))
        if data.shape[2] != self.n_timepoints_:  # arrays of another length: resample (never cut the tail)
            data = _interpolate(data, self.n_timepoints_)
        data = _lengthen(data, self.min_length, self.short)
        return np.asarray(self.rocket_.transform(data), dtype=float)

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        check_is_fitted(self, "rocket_")
        return np.asarray([f"{self.variant}__k{i}" for i in range(self.n_features_out_)], dtype=object)
