"""Shared plumbing of the tactile transformers: TrialSet rebuilding, block selection, array checks."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from sklearn.base import OneToOneFeatureMixin
from sklearn.utils import check_array
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal, Trial
from .._trialset import TrialSet

__all__ = [
    "rebuild",
    "map_signals",
    "check_array3d",
    "check_n_channels",
    "n_channels_of",
    "block_names",
    "BlockNamesMixin",
    "signal_type",
    "blocks_of",
    "SIGNAL_TYPES",
]

#: BioTac signal types of paper 001 (eq. 1): the 19 electrodes form one type.
SIGNAL_TYPES = ("PAC", "PDC", "TAC", "TDC", "electrodes")


def signal_type(modality: str, channel: str) -> str:
    """The signal type a channel belongs to (``E1``…``E19`` → ``electrodes``; otherwise the channel)."""
    if channel.startswith("E") and channel[1:].isdigit():
        return "electrodes"
    if channel.startswith("PC") and channel[2:].isdigit():
        return "electrodes"
    return channel


def rebuild(X: TrialSet, trials: list[Trial]) -> TrialSet:
    """A TrialSet with new trials but the same object, label and provenance tables."""
    return TrialSet(
        trials,
        objects=X.objects.loc[list(dict.fromkeys(t.object_id for t in trials))],
        multilabels=X.multilabels,
        object_images=X.object_images,
        provenance=X.provenance,
    )


def map_signals(
    X: TrialSet, fn: Callable[[Trial, str, str, Signal], Signal | None], eps=None, modalities=None
) -> TrialSet:
    """Apply ``fn(trial, ep, modality, signal)`` to the chosen blocks (``None`` from ``fn`` drops the block)."""
    trials = []
    for trial in X:
        signals: dict[str, dict[str, Signal]] = {}
        for ep, mods in trial.signals.items():
            signals[ep] = {}
            for mod, sig in mods.items():
                chosen = (eps is None or ep in eps) and (modalities is None or mod in modalities)
                new = fn(trial, ep, mod, sig) if chosen else sig
                if new is not None:
                    signals[ep][mod] = new
        trials.append(
            Trial(signals, trial_id=trial.trial_id, object_id=trial.object_id, images=trial.images, meta=trial.meta)
        )
    return rebuild(X, trials)


def blocks_of(X: TrialSet, eps=None, modalities=None) -> list[tuple[str, str, tuple[str, ...]]]:
    """``(ep, modality, channels)`` present in every trial, restricted to ``eps``/``modalities``."""
    first = X[0]
    out = []
    for ep in first.eps:
        if eps is not None and ep not in eps:
            continue
        for mod, sig in first.signals[ep].items():
            if modalities is not None and mod not in modalities:
                continue
            if all(ep in t.signals and mod in t.signals[ep] for t in X):
                out.append((ep, mod, sig.ch_names))
    if not out:
        raise ValueError(f"no (EP, modality) block matches eps={eps} and modalities={modalities} in every trial")
    return out


def check_array3d(X, name: str = "X", *, trialset: bool = True) -> np.ndarray:
    """A float array ``(n_cases, n_channels, n_timepoints)``, non-empty and finite, or a clear error.

    scikit-learn's :func:`~sklearn.utils.check_array` words the errors for sparse, complex, non-numeric,
    non-finite and empty input.
    """
    X = check_array(X, dtype=np.float64, ensure_2d=False, allow_nd=True, ensure_min_samples=1, input_name=name)
    if X.ndim != 3:
        what = "a TrialSet or a 3-D array" if trialset else "a 3-D array"
        raise ValueError(f"{name} must be {what} (n_cases, n_channels, n_timepoints), got shape {X.shape}")
    if 0 in X.shape:
        raise ValueError(f"{name} is empty: shape {X.shape} (n_cases, n_channels, n_timepoints)")
    return X


def check_n_channels(estimator, X: np.ndarray) -> np.ndarray:
    """``X`` if it has the ``n_features_in_`` channels ``estimator`` was fitted with, else a ValueError."""
    if X.shape[1] != estimator.n_features_in_:
        raise ValueError(
            f"X has {X.shape[1]} channels; {type(estimator).__name__} was fitted with {estimator.n_features_in_}"
        )
    return X


def n_channels_of(blocks: list[tuple[str, str, tuple[str, ...]]]) -> int:
    """Total channels of ``(ep, modality, channels)`` blocks: ``n_features_in_`` for a TrialSet."""
    return sum(len(channels) for _, _, channels in blocks)


def block_names(blocks: list[tuple[str, str, tuple[str, ...]]]) -> np.ndarray:
    """``ep__modality__channel`` of every channel of ``blocks``."""
    return np.asarray([f"{ep}__{mod}__{c}" for ep, mod, channels in blocks for c in channels], dtype=object)


class BlockNamesMixin(OneToOneFeatureMixin):
    """Feature names of a channel-wise transformer: the fitted ``blocks_`` for a TrialSet, ``x0``… for arrays."""

    def get_feature_names_out(self, input_features=None) -> np.ndarray:
        check_is_fitted(self, "n_features_in_")
        if self.blocks_ is None:
            return super().get_feature_names_out(input_features)
        return block_names(self.blocks_)
