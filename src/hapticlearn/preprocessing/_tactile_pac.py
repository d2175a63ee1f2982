"""PAC handling: unroll the 22 sub-samples per frame, downsample to the frame rate, crop to the stable part."""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
import scipy.signal
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal
from .._trialset import TrialSet
from ._tactile_base import BlockNamesMixin, check_array3d, check_n_channels, map_signals, n_channels_of
from ._tags import haptic_tags

__all__ = ["unroll_pac", "PACDownsampler", "PACStableCrop"]


def unroll_pac(packed: np.ndarray, *, frames_axis: int = -1) -> np.ndarray:
    """Turn packed PAC ``(22, n_frames)`` (sub-samples × frames) into one chronological series ``(22·n_frames,)``.

    Frame ``t``'s 22 sub-samples come in acquisition order, then frame ``t+1``'s: the 2200 Hz series
    (``F0pac.flatten(order='F')`` for the PHAC-2 ``.mat`` files).

    >>> unroll_pac(np.array([[1, 4], [2, 5], [3, 6]]))
    array([1, 2, 3, 4, 5, 6])
    """
    packed = np.asarray(packed)
    if packed.ndim != 2:
        raise ValueError(f"packed PAC must be 2-D (sub-samples, frames), got shape {packed.shape}")
    if frames_axis in (0, -2):
        packed = packed.T
    return packed.T.reshape(-1)


def _is_pac(mod: str, sig: Signal) -> bool:
    return mod.endswith("_pac") or sig.ch_names == ("PAC",)


class _PACTransformer(BlockNamesMixin, TransformerMixin, BaseEstimator):
    """Shared plumbing: ``n_features_in_`` of arrays (PAC channels) or of a TrialSet's PAC blocks."""

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def _fit_input(self, X) -> None:
        if isinstance(X, TrialSet):
            first = X[0]
            self.blocks_ = [
                (ep, mod, sig.ch_names)
                for ep in first.eps
                for mod, sig in first.signals[ep].items()
                if (mod in self.modalities if self.modalities is not None else _is_pac(mod, sig))
            ]
            self.n_features_in_ = n_channels_of(self.blocks_)
        else:
            self.blocks_ = None
            self.n_features_in_ = check_array3d(X).shape[1]

    def _check_array(self, X) -> np.ndarray:
        X = check_array3d(X)
        return check_n_channels(self, X) if self.blocks_ is None else X


class PACDownsampler(_PACTransformer):
    """Bring PAC from 2200 Hz to the 100 Hz frame rate (papers 000 and 001 do so before stacking channels).

    Parameters
    ----------
    sfreq : float, default=100.0
        Target rate; the source rate must be an integer multiple of it.
    method : {"polyphase", "mean", "rms", "first"}, default="polyphase"
        ``polyphase``: anti-aliased decimation (:func:`scipy.signal.resample_poly`); ``mean``: the
        mean of each frame's sub-samples; ``rms``: their root-mean-square about the frame mean
        (vibration amplitude); ``first``: the first sub-sample of each frame (plain sub-sampling).
    modalities : list of str, optional
        PAC modalities (default: those ending in ``_pac``). Arrays are taken as PAC at ``source_sfreq``.
    source_sfreq : float, default=2200.0
        Rate of array input.
    """

    _parameter_constraints: dict = {
        "sfreq": [Interval(Real, 0, None, closed="neither")],
        "method": [StrOptions({"polyphase", "mean", "rms", "first"})],
        "modalities": [list, tuple, None],
        "source_sfreq": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(self, *, sfreq=100.0, method="polyphase", modalities=None, source_sfreq=2200.0):
        self.sfreq = sfreq
        self.method = method
        self.modalities = modalities
        self.source_sfreq = source_sfreq

    def fit(self, X, y=None):
        self._validate_params()
        self._fit_input(X)
        return self

    def _factor(self, sfreq: float) -> int:
        q = sfreq / self.sfreq
        if abs(q - round(q)) > 1e-9 or round(q) < 1:
            raise ValueError(f"PAC rate {sfreq:g} Hz is not an integer multiple of sfreq={self.sfreq:g} Hz")
        return int(round(q))

    def _down(self, data: np.ndarray, q: int) -> np.ndarray:
        n = data.shape[-1] // q
        if self.method == "polyphase":
            return scipy.signal.resample_poly(data, 1, q, axis=-1)[..., :n]
        frames = data[..., : n * q].reshape(*data.shape[:-1], n, q)
        if self.method == "mean":
            return frames.mean(axis=-1)
        if self.method == "rms":
            return frames.std(axis=-1)
        return frames[..., 0]

    def transform(self, X):
        check_is_fitted(self, "n_features_in_")
        if isinstance(X, TrialSet):

            def down(trial, ep, mod, sig):
                if self.modalities is None and not _is_pac(mod, sig):
                    return sig
                return Signal(
                    self._down(sig.data, self._factor(sig.sfreq)), self.sfreq, sig.ch_names, sig.units, sig.sensor
                )

            return map_signals(X, down, None, self.modalities)
        return self._down(self._check_array(X), self._factor(self.source_sfreq))


class PACStableCrop(_PACTransformer):
    """Keep the stable-vibration middle of PAC, dropping the noisy start and end (paper 001, Figure 5).

    Parameters
    ----------
    start, end : float, default=0.2
        Fractions of each PAC signal dropped at its start and at its end (the paper does not give
        numbers; 0.2 each keeps the middle 60 %).
    modalities : list of str, optional
        PAC modalities (default: those ending in ``_pac``); arrays are cropped whole.
    min_samples : int, default=1
        Refuse to crop a signal shorter than this after cropping.
    """

    _parameter_constraints: dict = {
        "start": [Interval(Real, 0, 1, closed="left")],
        "end": [Interval(Real, 0, 1, closed="left")],
        "modalities": [list, tuple, None],
        "min_samples": [Interval(Integral, 1, None, closed="left")],
    }

    def __init__(self, *, start=0.2, end=0.2, modalities=None, min_samples=1):
        self.start = start
        self.end = end
        self.modalities = modalities
        self.min_samples = min_samples

    def fit(self, X, y=None):
        self._validate_params()
        if self.start + self.end >= 1:
            raise ValueError(f"start + end must be < 1, got {self.start} + {self.end}")
        self._fit_input(X)
        return self

    def _slice(self, n: int, what: str) -> slice:
        a, b = int(np.floor(self.start * n)), n - int(np.floor(self.end * n))
        if b - a < self.min_samples:
            raise ValueError(f"{what}: {n} samples leave {b - a} after cropping, fewer than min_samples")
        return slice(a, b)

    def transform(self, X):
        check_is_fitted(self, "n_features_in_")
        if isinstance(X, TrialSet):

            def crop(trial, ep, mod, sig):
                if self.modalities is None and not _is_pac(mod, sig):
                    return sig
                s = self._slice(sig.n_samples, f"trial {trial.trial_id!r}, EP {ep!r}, {mod!r}")
                return Signal(sig.data[:, s], sig.sfreq, sig.ch_names, sig.units, sig.sensor)

            return map_signals(X, crop, None, self.modalities)
        X = self._check_array(X)
        return X[:, :, self._slice(X.shape[2], "X")]
