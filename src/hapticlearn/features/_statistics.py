"""Per-channel summary statistics of every EP and modality: the simplest useful haptic features."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from .._trialset import TrialSet
from ..preprocessing._tactile_base import check_array3d, check_n_channels, n_channels_of
from ..preprocessing._tags import haptic_tags

__all__ = ["ChannelStatistics"]

_STATS = {
    "mean": lambda x: x.mean(axis=-1),
    "std": lambda x: x.std(axis=-1),
    "min": lambda x: x.min(axis=-1),
    "max": lambda x: x.max(axis=-1),
    "range": lambda x: np.ptp(x, axis=-1),
    "slope": lambda x: (x[..., -1] - x[..., 0]) / max(x.shape[-1] - 1, 1),
    "rms_diff": lambda x: np.sqrt(np.mean(np.diff(x, axis=-1) ** 2, axis=-1)) if x.shape[-1] > 1 else x[..., 0] * 0,
}


class ChannelStatistics(TransformerMixin, BaseEstimator):
    """Mean, spread, extremes, slope and roughness of every channel of every EP and modality.

    Parameters
    ----------
    stats : tuple of str, default=("mean", "std", "min", "max", "slope", "rms_diff")
        Statistics to compute, from ``mean``, ``std``, ``min``, ``max``, ``range``, ``slope``
        (end minus start per sample) and ``rms_diff`` (RMS of the first difference: vibration energy).
    eps, modalities : list of str, optional
        Which EPs and modalities of a TrialSet to use (default: those every trial has).

    Attributes
    ----------
    blocks_ : list of (ep, modality, channel names)
        The layout seen in ``fit``; ``transform`` requires the same.
    n_features_in_ : int
        Number of input channels.

    Examples
    --------
    >>> from hapticlearn.sim import make_demo_trials
    >>> trials = make_demo_trials(n_objects=2, n_trials=2)
    >>> ChannelStatistics(stats=("mean",)).fit_transform(trials).shape
    (4, 45)
    """

    def __init__(self, *, stats=("mean", "std", "min", "max", "slope", "rms_diff"), eps=None, modalities=None):
        self.stats = stats
        self.eps = eps
        self.modalities = modalities

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def _blocks(self, X: TrialSet) -> list[tuple[str, str, tuple[str, ...]]]:
        eps = self.eps or X._common([t.eps for t in X], "EP")
        blocks = []
        first = X[0]
        for ep in eps:
            mods = self.modalities or [m for m in first.modalities(ep) if all(m in t.signals.get(ep, {}) for t in X)]
            blocks.extend((ep, m, first.signal(ep, m).ch_names) for m in mods)
        return blocks

    def fit(self, X, y=None):
        unknown = set(self.stats) - set(_STATS)
        if unknown or not self.stats:
            raise ValueError(f"unknown statistics {sorted(unknown)}; choose from {sorted(_STATS)}")
        if isinstance(X, TrialSet):
            if not len(X):
                raise ValueError("cannot fit on an empty TrialSet")
            self.blocks_ = self._blocks(X)
        else:
            X = check_array3d(X)
            self.blocks_ = [("", "", tuple(f"ch{i}" for i in range(X.shape[1])))]
        self.n_features_in_ = n_channels_of(self.blocks_)
        return self

    def transform(self, X) -> np.ndarray:
        check_is_fitted(self, "blocks_")
        if isinstance(X, TrialSet):
            out = np.empty((len(X), self.n_features_in_ * len(self.stats)))
            for i, trial in enumerate(X):  # trials may differ in length, so one at a time
                row = [trial.signal(ep, mod).pick(list(chs)).data for ep, mod, chs in self.blocks_]
                out[i] = np.concatenate([np.stack([_STATS[s](d) for s in self.stats], -1).ravel() for d in row])
            return out
        X = check_n_channels(self, check_array3d(X))
        return np.stack([_STATS[s](X) for s in self.stats], axis=-1).reshape(len(X), -1)

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        check_is_fitted(self, "blocks_")
        names = []
        for ep, mod, chs in self.blocks_:
            prefix = f"{ep}__{mod}__" if ep else ""
            names.extend(f"{prefix}{c}__{s}" for c in chs for s in self.stats)
        return np.asarray(names, dtype=object)
