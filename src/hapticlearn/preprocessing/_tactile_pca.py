"""Electrode PCA: the 19 BioTac impedance electrodes reduced to a few components fitted on training trials."""

from __future__ import annotations

from numbers import Integral

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils._param_validation import Interval
from sklearn.utils.validation import check_is_fitted

from .._trial import Signal
from .._trialset import TrialSet
from ._tactile_base import block_names, blocks_of, check_array3d, check_n_channels, map_signals
from ._tags import haptic_tags

__all__ = ["ElectrodePCA"]

ELECTRODES = tuple(f"E{i}" for i in range(1, 20))


def _fit_pca(frames: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    mean = frames.mean(axis=0)
    _, s, vt = np.linalg.svd(frames - mean, full_matrices=False)
    comps = vt[:k]
    idx = np.argmax(np.abs(comps), axis=1)
    signs = np.sign(comps[np.arange(k), idx])
    signs[signs == 0] = 1
    var = s**2 / max(frames.shape[0] - 1, 1)
    return mean, comps * signs[:, None], var[:k] / var.sum()


class ElectrodePCA(TransformerMixin, BaseEstimator):
    """Replace the electrode channels ``E1``–``E19`` by ``n_components`` principal components.

    Four components keep ~95 % of the electrode variance on PHAC-2 (Gao et al. 2016, used by papers 001
    and 000). The PCA is fitted on the frames of the *training* trials only, per EP or shared by all
    EPs; the other channels pass through. Sign convention: each component's largest-magnitude
    loading is positive, so refits on other data give comparable signs.

    Parameters
    ----------
    n_components : int, default=4
    per_ep : bool, default=True
        One PCA per (EP, modality), or one per modality shared across EPs.
    modalities : list of str, optional
        Modalities holding ``E1``–``E19`` (default: every modality that has them). For arrays: all
        channels are electrodes.

    Attributes
    ----------
    components_ : dict of str to ndarray (n_components, 19)
        Keyed ``"ep/modality"`` (or ``"*/modality"`` when shared).
    mean_ : dict of str to ndarray (19,)
    explained_variance_ratio_ : dict of str to ndarray
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, 19, closed="both")],
        "per_ep": ["boolean"],
        "modalities": [list, tuple, None],
    }

    def __init__(self, *, n_components=4, per_ep=True, modalities=None):
        self.n_components = n_components
        self.per_ep = per_ep
        self.modalities = modalities

    def __sklearn_tags__(self):
        return haptic_tags(super().__sklearn_tags__(), "series")

    def _key(self, ep, mod):
        return f"{ep}/{mod}" if self.per_ep else f"*/{mod}"

    def fit(self, X, y=None):
        self._validate_params()
        frames: dict[str, list[np.ndarray]] = {}
        if isinstance(X, TrialSet):
            self.blocks_ = [b for b in blocks_of(X, None, self.modalities) if set(ELECTRODES) <= set(b[2])]
            if not self.blocks_:
                raise ValueError("no modality with channels E1–E19 in every trial")
            for trial in X:
                for ep, mod, _ in self.blocks_:
                    sig = trial.signal(ep, mod).pick(list(ELECTRODES))
                    frames.setdefault(self._key(ep, mod), []).append(sig.data.T)
        else:
            X = check_array3d(X)
            self.blocks_ = None
            frames["array"] = [case.T for case in X]
        self.n_features_in_ = len(ELECTRODES) * len(self.blocks_) if self.blocks_ is not None else X.shape[1]
        self.mean_, self.components_, self.explained_variance_ratio_ = {}, {}, {}
        for key, chunks in frames.items():
            data = np.concatenate(chunks)
            if self.n_components > min(data.shape):
                raise ValueError(f"n_components={self.n_components} > min(n_frames, n_channels) for {key!r}")
            self.mean_[key], self.components_[key], self.explained_variance_ratio_[key] = _fit_pca(
                data, self.n_components
            )
        return self

    def transform(self, X):
        check_is_fitted(self, "components_")
        pcs = [f"PC{i + 1}" for i in range(self.n_components)]
        if isinstance(X, TrialSet):
            if self.blocks_ is None:
                raise TypeError("ElectrodePCA was fitted on an array; transform an array too")
            chosen = {(ep, mod) for ep, mod, _ in self.blocks_}

            def project(trial, ep, mod, sig):
                if (ep, mod) not in chosen and not (not self.per_ep and any(m == mod for _, m in chosen)):
                    return sig
                key = self._key(ep, mod)
                idx = [sig.ch_names.index(c) for c in ELECTRODES]
                keep = [i for i in range(sig.n_channels) if i not in idx]
                data = sig.data
                scores = (self.components_[key] @ (data[idx] - self.mean_[key][:, None])).astype(float)
                return Signal(
                    np.vstack([data[keep], scores]),
                    sig.sfreq,
                    [sig.ch_names[i] for i in keep] + pcs,
                    [sig.units[i] for i in keep] + ["a.u."] * len(pcs),
                    sig.sensor,
                )

            return map_signals(X, project, None, sorted({m for _, m, _ in self.blocks_}))
        X = check_n_channels(self, check_array3d(X))
        return np.einsum("kc,nct->nkt", self.components_["array"], X - self.mean_["array"][None, :, None])

    def get_feature_names_out(self, input_features=None):
        """``PC1``… for arrays; for a TrialSet, ``ep__modality__channel`` of the blocks' channels after the PCA."""
        check_is_fitted(self, "components_")
        pcs = tuple(f"PC{i + 1}" for i in range(self.n_components))
        if self.blocks_ is None:
            return np.asarray(pcs, dtype=object)
        return block_names([(ep, m, tuple(c for c in chs if c not in ELECTRODES) + pcs) for ep, m, chs in self.blocks_])
