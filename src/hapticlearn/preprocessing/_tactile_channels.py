"""Derived and merged channels: the fingertip force norm (paper 003) and finger concatenation (paper 000)."""

from __future__ import annotations

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal, Trial
from .._trialset import TrialSet
from ._tactile_base import blocks_of, check_array3d, check_n_channels, map_signals, n_channels_of, rebuild
from ._tags import haptic_tags

__all__ = ["ForceNorm", "FingerConcatenation"]


class ForceNorm(TransformerMixin, BaseEstimator):
    """Append the Euclidean norm of the three fingertip force components as a new channel.

    Kerzel et al. (paper 003) feed ``‖(f_x, f_y, f_z)‖`` to the network as an eighth value of every
    NICO squeeze step, to compensate for the force direction changing during the grasp. Follow it
    with ``SignalMinMaxScaler(feature_range=(-1, 1))`` for the paper's grasp-sequence scaling.

    Parameters
    ----------
    channels : tuple of str, default=("force_x", "force_y", "force_z")
        For arrays: channel indices.
    name : str, default="force_norm"
    modality : str, default="nico_hand"
    """

    def __init__(self, *, channels=("force_x", "force_y", "force_z"), name="force_norm", modality="nico_hand"):
        self.channels = channels
        self.name = name
        self.modality = modality

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def fit(self, X, y=None):
        if isinstance(X, TrialSet):
            sig = next(
                (t.signals[ep][self.modality] for t in X for ep in t.eps if self.modality in t.signals[ep]), None
            )
            if sig is None:
                raise ValueError(f"no modality {self.modality!r} in any trial")
            missing = [c for c in self.channels if c not in sig.ch_names]
            if missing:
                raise ValueError(f"{self.modality!r} lacks channels {missing}; it has {list(sig.ch_names)}")
            self.feature_names_in_ = np.asarray(sig.ch_names, dtype=object)
            self.on_array_ = False
        else:
            X = check_array3d(X)
            idx = (
                [int(c) for c in self.channels]
                if all(isinstance(c, (int, np.integer)) for c in self.channels)
                else None
            )
            if idx is None or max(idx) >= X.shape[1]:
                raise ValueError(f"for arrays, channels must be indices below {X.shape[1]}, got {self.channels}")
            self.feature_names_in_ = np.asarray([f"ch{i}" for i in range(X.shape[1])], dtype=object)
            self.on_array_ = True
        self.n_features_in_ = len(self.feature_names_in_)
        return self

    def transform(self, X):
        check_is_fitted(self, "feature_names_in_")
        if isinstance(X, TrialSet):

            def add(trial, ep, mod, sig):
                missing = [c for c in self.channels if c not in sig.ch_names]
                if missing:
                    raise ValueError(f"trial {trial.trial_id!r}, EP {ep!r}, {mod!r} lacks channels {missing}")
                idx = [sig.ch_names.index(c) for c in self.channels]
                norm = np.linalg.norm(sig.data[idx], axis=0)
                unit = sig.units[idx[0]]
                return Signal(
                    np.vstack([sig.data, norm]), sig.sfreq, [*sig.ch_names, self.name], [*sig.units, unit], sig.sensor
                )

            return map_signals(X, add, None, [self.modality])
        X = check_array3d(X)
        if self.on_array_:
            check_n_channels(self, X)
        norm = np.linalg.norm(X[:, [int(c) for c in self.channels]], axis=1, keepdims=True)
        return np.concatenate([X, norm], axis=1)

    def get_feature_names_out(self, input_features=None):
        check_is_fitted(self, "feature_names_in_")
        return np.asarray([*self.feature_names_in_, self.name], dtype=object)


class FingerConcatenation(TransformerMixin, BaseEstimator):
    """Merge the same modality of several fingers into one modality, channels side by side.

    Paper 000 concatenates the left and right NumaTac's PDC and PAC into one ``4 × 300`` input;
    PHAC-2 pipelines do the same with two BioTacs. Channel names get the finger as a prefix
    (``biotac0:PDC``); every merged signal must share a sampling rate and length within a trial.
    An EP that lacks one of the fingers is left as it is.

    Parameters
    ----------
    fingers : tuple of str, default=("biotac0", "biotac1")
        Modalities to merge, in order.
    name : str, default="fingers"
        The new modality.
    keep : bool, default=False
        Keep the original modalities too.
    """

    def __init__(self, *, fingers=("biotac0", "biotac1"), name="fingers", keep=False):
        self.fingers = fingers
        self.name = name
        self.keep = keep

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "trialset")

    def fit(self, X, y=None):
        if not isinstance(X, TrialSet):
            raise TypeError("FingerConcatenation needs a TrialSet; for arrays use numpy.concatenate(axis=1)")
        if len(self.fingers) < 2:
            raise ValueError("give at least two fingers to concatenate")
        self.n_features_in_ = n_channels_of(blocks_of(X, None, list(self.fingers)))
        return self

    def transform(self, X):
        check_is_fitted(self, "n_features_in_")
        trials = []
        for t in X:
            signals = {}
            for ep, mods in t.signals.items():
                merge = all(f in mods for f in self.fingers)
                # an EP that lacks one of the fingers keeps what it has rather than losing it silently
                signals[ep] = {m: s for m, s in mods.items() if self.keep or not merge or m not in self.fingers}
                if merge:
                    parts = [mods[f] for f in self.fingers]
                    if len({(p.sfreq, p.n_samples) for p in parts}) != 1:
                        raise ValueError(f"trial {t.trial_id!r}, EP {ep!r}: fingers differ in rate or length")
                    signals[ep][self.name] = Signal(
                        np.vstack([p.data for p in parts]),
                        parts[0].sfreq,
                        [f"{f}:{c}" for f, p in zip(self.fingers, parts) for c in p.ch_names],
                        [u for p in parts for u in p.units],
                        parts[0].sensor,
                    )
            trials.append(Trial(signals, trial_id=t.trial_id, object_id=t.object_id, images=t.images, meta=t.meta))
        return rebuild(X, trials)
