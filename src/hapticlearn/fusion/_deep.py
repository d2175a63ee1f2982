"""Deep fusion of modality feature vectors with missing modalities, trained by the torch engine.

:class:`DeepFusionClassifier` is a preset of :class:`hapticlearn.models.torch.TorchClassifier` whose network is
:class:`~hapticlearn.models.torch.DeepFusionNet` (the five fusion schemes of :func:`make_fusion_module`): device
handling, seeds, the object-disjoint validation split and early stopping are the engine's. This module needs
torch; :mod:`hapticlearn.fusion` imports it on first use of these names.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ..models.torch._engine import TorchPreset
from ..models.torch._fusion_nets import FUSION_KINDS, DeepFusionNet, make_fusion_module

__all__ = ["DeepFusionClassifier", "FUSION_KINDS", "make_fusion_module"]


class DeepFusionClassifier(TorchPreset):
    """A fusion network over paired modality feature vectors, NaN rows marking a missing modality.

    ``X`` is a :class:`~hapticlearn.MultimodalArrays` (or a dict) ``{modality: (n_cases, d_m) array}``; a NaN
    row means that case lacks the modality, and a modality may be left out at predict time. Each modality is
    standardised with the statistics of its available training rows. Training uses cross-entropy and
    modality dropout.

    Parameters
    ----------
    kind : {"early", "intermediate", "late", "lowrank", "moe"}, default="late"
    hidden, dim_ratio, rank, dropout, modality_dropout
        The network, see :func:`make_fusion_module` and :class:`~hapticlearn.models.torch.DeepFusionNet`.
    max_epochs, lr, batch_size, weight_decay, random_state, ...
        Training, see :class:`~hapticlearn.models.torch.TorchClassifier` (defaults: Adam, 200 epochs, lr 1e-2,
        batch 64, weight decay 1e-4, no validation split).

    Attributes
    ----------
    modalities_ : list of str
        The modalities with training data, in input order.
    mean_, scale_ : dict of str to ndarray
        Standardisation of every modality.
    """

    network = DeepFusionNet
    module_params = ("kind", "hidden", "dim_ratio", "rank", "dropout", "modality_dropout")
    defaults = {
        "max_epochs": 200,
        "lr": 1e-2,
        "batch_size": 64,
        "weight_decay": 1e-4,
        "patience": None,
        "validation_fraction": 0,
        "scale_input": False,
    }

    def _check_X(self, X, *, reset: bool):
        if not isinstance(X, Mapping):
            raise TypeError(f"X must be a MultimodalArrays (or dict) {{modality: array}}, got {type(X).__name__}")
        present = {str(k): v for k, v in X.items() if v is not None}
        if not present:
            raise ValueError("X holds no modality")
        n = len(next(iter(present.values())))
        names = list(present) if reset else self.modalities_
        out = {}
        for name in names:
            if name == "mask":
                raise ValueError("'mask' is reserved for the availability mask; rename that modality")
            A = present.get(name)
            if A is None:
                A = np.full((n, self.raw_input_shape_[name][0]), np.nan, dtype=np.float32)
            A = np.asarray(A, dtype=np.float32)
            if A.ndim != 2 or len(A) != n:
                raise ValueError(f"modality {name!r} must have shape (n_cases={n}, n_features), got {A.shape}")
            available = _available(A)
            if not np.isfinite(A[available]).all():
                bad = int(np.flatnonzero(available & ~np.isfinite(A).all(axis=1))[0])
                raise ValueError(
                    f"modality {name!r} has NaN or infinite values in case {bad}, a row that is not all NaN"
                )
            if not reset or available.any():  # a modality without any training row is left out
                out[name] = A
        if not out:
            raise ValueError("no modality has training data")
        if reset and n < 2:
            raise ValueError(f"need at least 2 cases to fit, got {n}")
        if not reset and self._case_shape(out) != self.raw_input_shape_:
            raise ValueError(f"X has modality shapes {self._case_shape(out)}, fitted on {self.raw_input_shape_}")
        return out

    def _start_fit(self, X) -> None:
        self.modalities_ = list(X)
        self.mean_, self.scale_ = {}, {}
        for name, A in X.items():
            rows = A[_available(A)]
            std = rows.std(axis=0)
            self.mean_[name], self.scale_[name] = rows.mean(axis=0), np.where(std > 0, std, 1.0).astype(np.float32)

    def _model_view(self, X):
        """Standardised modalities with missing rows zeroed, and the availability ``mask``."""
        view, masks = {}, []
        for name in self.modalities_:
            A, available = X[name], _available(X[name])
            scaled = (A - self.mean_[name]) / self.scale_[name]
            view[name] = np.where(available[:, None], scaled, 0.0).astype(np.float32)
            masks.append(available)
        view["mask"] = np.column_stack(masks).astype(np.float32)
        return view

    def modalities_used(self, X) -> np.ndarray:
        """Boolean mask ``(n_cases, n_modalities)``: which of ``modalities_`` each prediction uses."""
        check_is_fitted(self, "modalities_")
        X = self._check_X(X, reset=False)
        return np.column_stack([_available(X[name]) for name in self.modalities_])

    def predict_proba(self, X, return_modalities: bool = False):
        """Class probabilities per case (uniform for a case without any modality); optionally the mask used."""
        proba = super().predict_proba(X).astype(float)
        used = self.modalities_used(X)
        proba[~used.any(axis=1)] = 1.0 / len(self.classes_)
        return (proba, used) if return_modalities else proba

    def predict(self, X) -> np.ndarray:
        """Most probable class per case."""
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]


def _available(A: np.ndarray) -> np.ndarray:
    """Rows that are not all NaN."""
    return ~np.isnan(A).all(axis=1)
