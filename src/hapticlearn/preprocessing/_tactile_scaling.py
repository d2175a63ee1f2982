"""Baseline zeroing and train-only scaling of tactile signals (z-score per signal type and EP, min–max)."""

from __future__ import annotations

from numbers import Integral

import numpy as np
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
    signal_type,
)
from ._tags import haptic_tags

__all__ = ["BaselineZeroing", "SignalStandardScaler", "SignalMinMaxScaler"]


class BaselineZeroing(BlockNamesMixin, TransformerMixin, BaseEstimator):
    """Subtract from every channel the mean of its first ``n_samples`` samples (per trial and EP).

    The tare of papers 001/004: a BioTac reads thousands of counts at rest, so each recording is
    referred to its own start. Nothing is learned, so fitting can never leak test data.

    Parameters
    ----------
    n_samples : int, default=10
        Samples averaged at the start of each (EP, modality) signal.
    eps, modalities : list of str, optional
        Blocks to zero (default: all).

    Examples
    --------
    >>> import numpy as np
    >>> BaselineZeroing(n_samples=2).fit_transform(np.array([[[3.0, 5.0, 9.0]]]))
    array([[[-1.,  1.,  5.]]])
    """

    _parameter_constraints: dict = {
        "n_samples": [Interval(Integral, 1, None, closed="left")],
        "eps": [list, tuple, None],
        "modalities": [list, tuple, None],
    }

    def __init__(self, *, n_samples=10, eps=None, modalities=None):
        self.n_samples = n_samples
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
        k = self.n_samples
        if isinstance(X, TrialSet):

            def zero(trial, ep, mod, sig):
                data = sig.data
                return Signal(
                    data - data[:, :k].mean(axis=1, keepdims=True), sig.sfreq, sig.ch_names, sig.units, sig.sensor
                )

            return map_signals(X, zero, self.eps, self.modalities)
        X = check_array3d(X)
        if self.blocks_ is None:
            check_n_channels(self, X)
        return X - X[:, :, :k].mean(axis=2, keepdims=True)


class _TrainStatsScaler(TransformerMixin, BaseEstimator):
    """Common machinery: statistics per key, pooled over all training trials and samples."""

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def _keys(self, ep: str, mod: str, channels) -> list[str]:
        if self.per == "channel":
            return [f"{ep}/{mod}/{c}" for c in channels]
        if self.per == "signal_type":
            return [f"{ep}/{signal_type(mod, c)}" for c in channels]
        return [f"{ep}/{mod}" for _ in channels]  # "modality"

    def fit(self, X, y=None):
        self._validate_params()
        acc: dict[str, list[np.ndarray]] = {}
        if isinstance(X, TrialSet):
            if not len(X):
                raise ValueError("cannot fit on an empty TrialSet")
            self.blocks_ = blocks_of(X, self.eps, self.modalities)
            for trial in X:
                for ep, mod, chs in self.blocks_:
                    data = trial.signal(ep, mod).data
                    for key, row in zip(self._keys(ep, mod, chs), data):
                        acc.setdefault(key, []).append(row)
            self.n_features_in_ = n_channels_of(self.blocks_)
        else:
            X = check_array3d(X)
            self.blocks_ = None
            self.n_features_in_ = X.shape[1]
            for c in range(X.shape[1]):
                key = f"ch{c}" if self.per == "channel" else "all"
                acc.setdefault(key, []).append(X[:, c].ravel())
        self.stats_ = {k: self._stats(np.concatenate(v)) for k, v in acc.items()}
        return self

    def _apply(self, data: np.ndarray, keys: list[str]) -> np.ndarray:
        out = np.empty_like(data, dtype=float)
        for i, key in enumerate(keys):
            if key not in self.stats_:
                raise ValueError(f"no training statistics for {key!r}; fitted keys: {sorted(self.stats_)[:8]}…")
            out[i] = self._scale(data[i], *self.stats_[key])
        return out

    def transform(self, X):
        check_is_fitted(self, "stats_")
        if isinstance(X, TrialSet):
            if self.blocks_ is None:
                raise TypeError(f"{type(self).__name__} was fitted on an array; transform an array too")

            def scale(trial, ep, mod, sig):
                data = self._apply(sig.data, self._keys(ep, mod, sig.ch_names))
                return Signal(data, sig.sfreq, sig.ch_names, sig.units, sig.sensor)

            eps = sorted({b[0] for b in self.blocks_})
            mods = sorted({b[1] for b in self.blocks_})
            return map_signals(X, scale, eps, mods)
        X = check_n_channels(self, check_array3d(X))
        keys = [f"ch{c}" if self.per == "channel" else "all" for c in range(X.shape[1])]
        return np.stack([self._apply(case, keys) for case in X])

    def get_feature_names_out(self, input_features=None):
        check_is_fitted(self, "stats_")
        if self.blocks_ is None:
            return np.asarray([f"ch{c}" for c in range(self.n_features_in_)], dtype=object)
        return block_names(self.blocks_)


class SignalStandardScaler(_TrainStatsScaler):
    """z-normalise each signal type per EP with the mean and std of the *training* trials (paper 001, eq. 1).

    ``s' = (s − mean) / std``, where mean and std pool every sample of every training trial of that
    signal type (``PAC``, ``PDC``, ``TAC``, ``TDC``, electrodes) in that EP. Test trials are scaled with the
    training statistics, so nothing of them enters ``fit``.

    Parameters
    ----------
    per : {"signal_type", "channel", "modality"}, default="signal_type"
        Pooling of the statistics: per signal type and EP (the paper), per channel and EP, or per
        modality and EP. For arrays: ``"channel"`` per channel, otherwise over all channels.
    eps, modalities : list of str, optional
        Blocks to scale (default: every block all training trials share).

    Attributes
    ----------
    stats_ : dict of str to (mean, std)
        Keys ``"ep/signal_type"`` (or ``"ep/modality/channel"``).
    """

    _parameter_constraints: dict = {
        "per": [StrOptions({"signal_type", "channel", "modality"})],
        "eps": [list, tuple, None],
        "modalities": [list, tuple, None],
    }

    def __init__(self, *, per="signal_type", eps=None, modalities=None):
        self.per = per
        self.eps = eps
        self.modalities = modalities

    @staticmethod
    def _stats(values):
        std = values.std()
        return float(values.mean()), float(std if std > 0 else 1.0)

    @staticmethod
    def _scale(x, mean, std):
        return (x - mean) / std


class SignalMinMaxScaler(_TrainStatsScaler):
    """Scale each channel (or signal type) to ``feature_range`` with the training minimum and maximum.

    The [-1, 1] scaling of every channel of a grasp sequence in Kerzel et al. (paper 003), and a
    min–max alternative to :class:`SignalStandardScaler`. Test values outside the training range map
    outside ``feature_range`` (no clipping unless ``clip=True``).

    Parameters
    ----------
    feature_range : (float, float), default=(-1.0, 1.0)
    per : {"channel", "signal_type", "modality"}, default="channel"
    clip : bool, default=False
    eps, modalities : list of str, optional
    """

    _parameter_constraints: dict = {
        "feature_range": [tuple, list],
        "per": [StrOptions({"signal_type", "channel", "modality"})],
        "clip": ["boolean"],
        "eps": [list, tuple, None],
        "modalities": [list, tuple, None],
    }

    def __init__(self, *, feature_range=(-1.0, 1.0), per="channel", clip=False, eps=None, modalities=None):
        self.feature_range = feature_range
        self.per = per
        self.clip = clip
        self.eps = eps
        self.modalities = modalities

    def fit(self, X, y=None):
        lo, hi = self.feature_range
        if not lo < hi:
            raise ValueError(f"feature_range must be (low, high) with low < high, got {self.feature_range}")
        return super().fit(X, y)

    @staticmethod
    def _stats(values):
        return float(values.min()), float(values.max())

    def _scale(self, x, vmin, vmax):
        lo, hi = self.feature_range
        span = vmax - vmin if vmax > vmin else 1.0
        out = lo + (x - vmin) * (hi - lo) / span
        return np.clip(out, lo, hi) if self.clip else out
