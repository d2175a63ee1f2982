"""Fixed-length signals: resampling (linear, cubic, spline, nearest), trim-to-shortest and sub-sampling."""

from __future__ import annotations

from numbers import Integral

import numpy as np
import scipy.interpolate
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal
from .._trialset import TrialSet
from ._tactile_base import (
    BlockNamesMixin,
    block_names,
    blocks_of,
    check_array3d,
    check_n_channels,
    map_signals,
    n_channels_of,
)
from ._tags import haptic_tags

__all__ = ["resample_signal", "FixedLengthResampler", "TrimCompress", "subsample_to"]


def resample_signal(data: np.ndarray, n_timepoints: int, kind: str = "linear") -> np.ndarray:
    """Interpolate each row of ``data`` (…, n_samples) onto ``n_timepoints`` points over the same span."""
    data = np.asarray(data, dtype=float)
    n = data.shape[-1]
    if n == n_timepoints:
        return data.copy()
    if n == 1:
        return np.repeat(data, n_timepoints, axis=-1)
    old = np.linspace(0.0, 1.0, n)
    new = np.linspace(0.0, 1.0, n_timepoints)
    if kind == "linear":
        return np.apply_along_axis(lambda r: np.interp(new, old, r), -1, data)
    if kind == "nearest":
        return data[..., np.clip(np.rint(new * (n - 1)).astype(int), 0, n - 1)]
    if kind == "cubic":  # shape-preserving piecewise cubic (no overshoot)
        return scipy.interpolate.PchipInterpolator(old, data, axis=-1)(new)
    if kind == "spline":  # C² cubic spline, not-a-knot ends
        if n < 4:
            return np.apply_along_axis(lambda r: np.interp(new, old, r), -1, data)
        return scipy.interpolate.CubicSpline(old, data, axis=-1)(new)
    raise ValueError(f"kind must be 'linear', 'cubic', 'spline' or 'nearest', got {kind!r}")


def subsample_to(data: np.ndarray, n_timepoints: int, offset: int = 0) -> np.ndarray:
    """Keep ``n_timepoints`` evenly spaced samples (no interpolation): the paper-001 'compression'.

    The step is ``n // n_timepoints`` samples from ``offset``; a signal shorter than ``n_timepoints``
    is an error.
    """
    n = data.shape[-1]
    if n < n_timepoints:
        raise ValueError(f"cannot sub-sample {n} samples to {n_timepoints}")
    step = n // n_timepoints
    if offset < 0 or offset + step * (n_timepoints - 1) >= n:
        raise ValueError(f"offset {offset} too large for {n} samples at step {step}")
    return data[..., offset + step * np.arange(n_timepoints)]


class FixedLengthResampler(BlockNamesMixin, TransformerMixin, BaseEstimator):
    """Resample every (EP, modality) signal to ``n_timepoints`` samples over its own duration.

    Parameters
    ----------
    n_timepoints : int
    kind : {"linear", "cubic", "spline", "nearest"}, default="linear"
        ``cubic`` is shape-preserving (PCHIP, no overshoot), ``spline`` a C² cubic spline.
    eps, modalities : list of str, optional
        Blocks to resample (default: all). The sampling rate of a resampled signal becomes
        ``n_timepoints / duration``.

    Returns TrialSets for TrialSets and arrays ``(n_cases, n_channels, n_timepoints)`` for arrays.
    """

    _parameter_constraints: dict = {
        "n_timepoints": [Interval(Integral, 1, None, closed="left")],
        "kind": [StrOptions({"linear", "cubic", "spline", "nearest"})],
        "eps": [list, tuple, None],
        "modalities": [list, tuple, None],
    }

    def __init__(self, n_timepoints=100, *, kind="linear", eps=None, modalities=None):
        self.n_timepoints = n_timepoints
        self.kind = kind
        self.eps = eps
        self.modalities = modalities

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def fit(self, X, y=None):
        self._validate_params()
        if isinstance(X, TrialSet):
            self.blocks_ = blocks_of(X, self.eps, self.modalities)
            self.n_features_in_ = n_channels_of(self.blocks_)
        else:
            self.blocks_ = None
            self.n_features_in_ = check_array3d(X).shape[1]
        return self

    def transform(self, X):
        check_is_fitted(self, "n_features_in_")
        n = self.n_timepoints
        if isinstance(X, TrialSet):

            def res(trial, ep, mod, sig):
                return Signal(
                    resample_signal(sig.data, n, self.kind), n / sig.duration, sig.ch_names, sig.units, sig.sensor
                )

            return map_signals(X, res, self.eps, self.modalities)
        X = check_array3d(X)
        if self.blocks_ is None:
            check_n_channels(self, X)
        return resample_signal(X, n, self.kind)


class TrimCompress(TransformerMixin, BaseEstimator):
    """Paper 001 §3.5: cut each EP to the shortest training length, then compress by sub-sampling.

    In ``fit`` the minimum length ``l_min`` of every EP is found over the *training* trials (per
    modality family: the 100 Hz signals and, separately, PAC). In ``transform`` non-PAC signals keep
    their first ``l_min`` samples (sub-sampling would change their gradients) and PAC keeps its
    middle part sub-sampled to ``l_min`` (see :class:`PACStableCrop` for the crop; give it PAC at
    its full rate, and a PAC too short for sub-sampling is interpolated); then every signal
    is sub-sampled to ``n_timepoints``. Test trials shorter than the training ``l_min`` are padded
    by repeating their last sample (reported in ``n_padded_``).

    Parameters
    ----------
    n_timepoints : int or None, default=32
        Final length (``None``: stop at ``l_min``).
    pac_crop : (float, float), default=(0.2, 0.2)
        Fractions of PAC dropped at the start and end before sub-sampling.
    eps : list of str, optional

    Attributes
    ----------
    lengths_ : dict of str to int
        ``l_min`` per EP (non-PAC signals).
    """

    _parameter_constraints: dict = {
        "n_timepoints": [Interval(Integral, 1, None, closed="left"), None],
        "pac_crop": [tuple, list],
        "eps": [list, tuple, None],
    }

    def __init__(self, *, n_timepoints=32, pac_crop=(0.2, 0.2), eps=None):
        self.n_timepoints = n_timepoints
        self.pac_crop = pac_crop
        self.eps = eps

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "trialset")

    def fit(self, X, y=None):
        self._validate_params()
        if not isinstance(X, TrialSet):
            raise TypeError("TrimCompress needs a TrialSet (EPs of different lengths)")
        self.blocks_ = blocks_of(X, self.eps, None)
        self.lengths_ = {}
        for ep, mod, _ in self.blocks_:
            if mod.endswith("_pac"):
                continue
            n = min(t.signal(ep, mod).n_samples for t in X)
            self.lengths_[ep] = min(self.lengths_.get(ep, n), n)
        if self.n_timepoints is not None and any(v < self.n_timepoints for v in self.lengths_.values()):
            raise ValueError(f"shortest EP lengths {self.lengths_} are below n_timepoints={self.n_timepoints}")
        self.n_features_in_ = n_channels_of(self.blocks_)
        return self

    def transform(self, X):
        check_is_fitted(self, "lengths_")
        self.n_padded_ = 0
        a, b = self.pac_crop

        def trim(trial, ep, mod, sig):
            l_min = self.lengths_[ep]
            data = sig.data
            if mod.endswith("_pac"):
                n = data.shape[1]
                data = data[:, int(a * n) : n - int(b * n)]
                duration = data.shape[1] / sig.sfreq
                # at 2200 Hz the stable part is far longer than l_min; a PAC already at the frame rate
                # may not be, and is then interpolated instead
                data = subsample_to(data, l_min) if data.shape[1] >= l_min else resample_signal(data, l_min)
            elif data.shape[1] < l_min:
                self.n_padded_ += 1
                data = np.pad(data, ((0, 0), (0, l_min - data.shape[1])), mode="edge")
                duration = l_min / sig.sfreq
            else:
                data = data[:, :l_min]
                duration = l_min / sig.sfreq
            if self.n_timepoints is not None:
                data = subsample_to(data, self.n_timepoints)
            return Signal(data, data.shape[1] / duration, sig.ch_names, sig.units, sig.sensor)

        return map_signals(X, trim, sorted(self.lengths_), sorted({m for _, m, _ in self.blocks_}))

    def get_feature_names_out(self, input_features=None):
        check_is_fitted(self, "lengths_")
        return block_names(self.blocks_)
