"""Sub-sampling augmentation (paper 001 §3.4): each training signal sub-sampled at several start offsets."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ._tactile_base import check_array3d, check_n_channels, rebuild
from ._tags import haptic_tags

__all__ = ["SubsampleAugmenter", "subsample_augment"]


def _sub(sig: Signal, factor: int, offset: int, what: str) -> Signal:
    # every copy keeps ``n // factor`` samples, as the array path does, so copies (and test cases) align
    n = sig.n_samples // factor
    if n < 1:
        raise ValueError(f"{what}: {sig.n_samples} samples cannot be sub-sampled by factor {factor}")
    data = sig.data[:, offset::factor][:, :n]
    return Signal(data, sig.sfreq / factor, sig.ch_names, sig.units, sig.sensor)


def subsample_augment(X, y=None, *, factor=5, offsets=None, groups=None):
    """Sub-sample every case at ``offsets`` (default ``0..factor-1``): ``len(offsets)`` copies per case.

    Use on **training data only**. Returns ``(X_aug, y_aug, groups_aug, origin)``; ``origin[i]`` is the
    row of the original case that augmented case ``i`` came from, so a splitter can keep every copy
    of a trial on one side. TrialSet copies get trial ids ``"<id>#<offset>"`` and keep the object id.
    """
    offsets = list(range(factor)) if offsets is None else list(offsets)
    if not offsets or any(not 0 <= o < factor for o in offsets):
        raise ValueError(f"offsets must lie in [0, factor={factor}), got {offsets}")
    if isinstance(X, TrialSet):
        trials, origin = [], []
        for i, t in enumerate(X):
            for o in offsets:
                signals = {
                    ep: {m: _sub(s, factor, o, f"trial {t.trial_id!r}, EP {ep!r}, {m!r}") for m, s in mods.items()}
                    for ep, mods in t.signals.items()
                }
                trials.append(
                    Trial(signals, trial_id=f"{t.trial_id}#{o}", object_id=t.object_id, meta={**t.meta, "offset": o})
                )
                origin.append(i)
        X_aug = rebuild(X, trials)
    else:
        X = check_array3d(X)
        n = X.shape[2] // factor
        if n < 1:
            raise ValueError(f"{X.shape[2]} samples cannot be sub-sampled by factor {factor}")
        X_aug = np.stack([X[:, :, o::factor][:, :, :n] for o in offsets], axis=1).reshape(-1, X.shape[1], n)
        origin = np.repeat(np.arange(len(X)), len(offsets)).tolist()
    origin = np.asarray(origin)
    y_aug = None if y is None else np.asarray(y)[origin]
    groups_aug = None if groups is None else np.asarray(groups)[origin]
    return X_aug, y_aug, groups_aug, origin


class SubsampleAugmenter(TransformerMixin, BaseEstimator):
    """Sub-sampling by ``factor``: ``fit_resample`` augments the training set, ``transform`` never does.

    Paper 001 sub-samples each signal five times from different starting points (Figure 4), turning
    1,120 instances into 5,600 and shortening each signal five-fold. Here:

    - ``fit_resample(X, y)`` (training data only) returns the ``n_offsets`` copies of every case
      and the repeated labels, as imbalanced-learn samplers do;
    - ``transform(X)`` (test data, or inside a scikit-learn ``Pipeline``) returns **one** copy per
      case, sub-sampled at offset 0, so test data are never multiplied and predictions stay one per
      trial.

    A scikit-learn ``Pipeline`` only ever calls ``transform``; augment before the pipeline with
    ``fit_resample`` (or :func:`subsample_augment`), after splitting, on the training side.

    Parameters
    ----------
    factor : int, default=5
    n_offsets : int or None, default=None
        Offsets ``0..n_offsets-1`` (default: all ``factor``).
    """

    _parameter_constraints: dict = {
        "factor": [Interval(Integral, 1, None, closed="left")],
        "n_offsets": [Interval(Integral, 1, None, closed="left"), None],
    }

    def __init__(self, *, factor=5, n_offsets=None):
        self.factor = factor
        self.n_offsets = n_offsets

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def _offsets(self):
        n = self.factor if self.n_offsets is None else self.n_offsets
        if n > self.factor:
            raise ValueError(f"n_offsets={n} exceeds factor={self.factor}")
        return list(range(n))

    def fit(self, X, y=None):
        self._validate_params()
        self.offsets_ = self._offsets()
        self.on_array_ = not isinstance(X, TrialSet)
        if self.on_array_:
            self.n_features_in_ = check_array3d(X).shape[1]
        else:
            self.n_features_in_ = sum(sig.n_channels for mods in X[0].signals.values() for sig in mods.values())
        return self

    def fit_resample(self, X, y=None, groups=None):
        """Augmented training set ``(X_aug, y_aug)``, or ``(X_aug, y_aug, groups_aug)`` with groups."""
        self.fit(X, y)
        X_aug, y_aug, g_aug, self.origin_ = subsample_augment(
            X, y, factor=self.factor, offsets=self.offsets_, groups=groups
        )
        return (X_aug, y_aug) if groups is None else (X_aug, y_aug, g_aug)

    def transform(self, X):
        check_is_fitted(self, "offsets_")
        if self.on_array_ and not isinstance(X, TrialSet):
            check_n_channels(self, check_array3d(X))
        return subsample_augment(X, factor=self.factor, offsets=[0])[0]
