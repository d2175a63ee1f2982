"""PyTorch bridge: a map-style ``Dataset`` over a TrialSet and a collate function for mixed rates and images.

Every (EP, modality) signal stays at its native rate and length (no resampling), as a
``(n_channels, n_samples)`` tensor; :func:`collate_trials` pads each one to the batch's longest and
returns the true lengths and a boolean mask, so a 100 Hz PDC and a 2200 Hz PAC travel in one batch.
Images of different sizes are padded the same way. torch is imported only when an item is built, so
``import hapticlearn`` never needs it.

Examples
--------
>>> from torch.utils.data import DataLoader  # doctest: +SKIP
>>> loader = DataLoader(TrialDataset(trials, target="material"), batch_size=8, collate_fn=collate_trials)
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._trialset import TrialSet

__all__ = ["TrialDataset", "collate_trials"]


def _torch():
    try:
        import torch
    except ImportError as err:  # pragma: no cover - torch is in the [torch] extra
        raise ImportError("hapticlearn.torch needs PyTorch: pip install 'hapticlearn[torch]'") from err
    return torch


class TrialDataset:
    """Trials as dicts of tensors, one item per trial, for ``torch.utils.data.DataLoader``.

    Parameters
    ----------
    trials : TrialSet
    eps, modalities : str or list of str, optional
        Which signals each item carries (default: every EP and modality of the set). A trial without
        one of them simply lacks that key; :func:`collate_trials` gives it length 0.
    images : bool or list of str, default=False
        Trial images to include (``True``: all of them).
    target : str, optional
        A task of the TrialSet (:meth:`TrialSet.labels`). Single-label tasks give the class index
        (``int64``, classes in :attr:`classes_`), or the value (``float32``) for float columns;
        multi-label tasks a 0/1 ``float32`` vector.
    dtype : str, default="float32"
        torch dtype of the signals.

    Items are ``{"signals": {"ep/modality": (n_channels, n_samples)}, "images": {name: (H, W[, C])},
    "target": tensor, "index": int, "trial_id": str}``.
    """

    def __init__(
        self,
        trials: TrialSet,
        *,
        eps: str | Sequence[str] | None = None,
        modalities: str | Sequence[str] | None = None,
        images: bool | Sequence[str] = False,
        target: str | None = None,
        dtype: str = "float32",
    ) -> None:
        if not isinstance(trials, TrialSet):
            raise TypeError(f"TrialDataset needs a TrialSet, got {type(trials).__name__}")
        self.trials = trials
        self.eps = [eps] if isinstance(eps, str) else list(eps) if eps is not None else trials.eps
        wanted = [modalities] if isinstance(modalities, str) else modalities
        self.keys = [
            f"{ep}/{m}" for ep in self.eps for m in trials.modalities(ep) if wanted is None or m in wanted
        ]
        if not self.keys:
            raise ValueError(f"no signal matches eps={eps!r}, modalities={modalities!r}; the set has {trials.eps}")
        self.sfreq = {}
        for t in trials:
            for key in self.keys:
                ep, mod = key.split("/")
                if mod in t.signals.get(ep, {}):
                    self.sfreq.setdefault(key, t.signals[ep][mod].sfreq)
        if images is True:
            self.images = list(dict.fromkeys(name for t in trials for name in t.images))
        else:
            self.images = list(images) if images else []
        self.target = target
        self.dtype = dtype
        self.classes_ = None
        self._y = None
        if target is not None:
            y, classes = trials.labels(target)
            if y.ndim == 2:
                self._y = np.asarray(y, dtype=np.float32)
            elif np.asarray(y).dtype.kind == "f":
                self._y = np.asarray(y, dtype=np.float32)
            else:
                self.classes_ = classes
                self._y = np.searchsorted(classes, y).astype(np.int64)

    def __len__(self) -> int:
        return len(self.trials)

    def __getitem__(self, index: int) -> dict[str, Any]:
        torch = _torch()
        if not -len(self) <= index < len(self):
            raise IndexError(f"index {index} out of range for {len(self)} trials")
        index = int(index) % len(self)
        trial = self.trials[index]
        dtype = getattr(torch, self.dtype)
        signals = {}
        for key in self.keys:
            ep, mod = key.split("/")
            sig = trial.signals.get(ep, {}).get(mod)
            if sig is not None:
                signals[key] = torch.as_tensor(np.ascontiguousarray(sig.data), dtype=dtype)
        item: dict[str, Any] = {
            "signals": signals,
            "images": {n: torch.as_tensor(np.ascontiguousarray(trial.image(n))) for n in self.images
                       if n in trial.images},
            "index": index,
            "trial_id": trial.trial_id,
        }
        if self._y is not None:
            item["target"] = torch.as_tensor(self._y[index])
        return item


def _pad(tensors: list[Any], shapes: list[tuple[int, ...]], n_pad_dims: int, what: str) -> tuple[Any, Any]:
    """Zero-pad the last ``n_pad_dims`` axes to the longest; ``None`` entries become all-padding."""
    torch = _torch()
    present = [t for t in tensors if t is not None]
    fixed = {tuple(t.shape[: t.ndim - n_pad_dims]) for t in present}
    if len(fixed) > 1:
        raise ValueError(f"collate_trials: {what} has items of incompatible shapes {sorted(fixed)}")
    lead = fixed.pop()
    size = [max(s[k] for s in shapes) for k in range(n_pad_dims)]
    out = torch.zeros((len(tensors), *lead, *size), dtype=present[0].dtype)
    mask = torch.zeros((len(tensors), *size), dtype=torch.bool)
    for i, (t, s) in enumerate(zip(tensors, shapes)):
        if t is not None:
            out[(i, ...) + tuple(slice(0, n) for n in s)] = t
            mask[(i,) + tuple(slice(0, n) for n in s)] = True
    return out, mask


def collate_trials(batch: list[dict[str, Any]]) -> dict[str, Any]:
    """Stack :class:`TrialDataset` items, padding every signal and image to the batch's longest.

    Returns ``{"signals": {key: (batch, n_channels, max_samples)}, "lengths": {key: (batch,) int64},
    "masks": {key: (batch, max_samples) bool}, "images": {name: (batch, max_H, max_W[, C])},
    "image_sizes": {name: (batch, 2)}, "image_masks": {name: (batch, max_H, max_W)}, "target",
    "index", "trial_id"}``. A trial without a signal or image has length 0 (all ``False`` mask).
    Padding is zeros: models must use the masks or lengths.
    """
    torch = _torch()
    if not batch:
        raise ValueError("collate_trials: empty batch")
    out: dict[str, Any] = {"signals": {}, "lengths": {}, "masks": {}, "images": {}, "image_sizes": {},
                           "image_masks": {}}
    keys = list(dict.fromkeys(k for item in batch for k in item["signals"]))
    for key in keys:
        items = [item["signals"].get(key) for item in batch]
        lengths = [t.shape[-1] if t is not None else 0 for t in items]
        out["signals"][key], out["masks"][key] = _pad(items, [(n,) for n in lengths], 1, f"signal {key!r}")
        out["lengths"][key] = torch.as_tensor(lengths, dtype=torch.int64)
    names = list(dict.fromkeys(k for item in batch for k in item["images"]))
    for name in names:
        items = [item["images"].get(name) for item in batch]
        sizes = [tuple(t.shape[:2]) if t is not None else (0, 0) for t in items]
        moved = [t.movedim(2, 0) if t is not None and t.ndim == 3 else t for t in items]  # pad H, W as last axes
        padded, mask = _pad(moved, sizes, 2, f"image {name!r}")
        out["images"][name] = padded.movedim(1, 3) if padded.ndim == 4 else padded
        out["image_masks"][name] = mask
        out["image_sizes"][name] = torch.as_tensor(sizes, dtype=torch.int64)
    if "target" in batch[0]:
        out["target"] = torch.stack([item["target"] for item in batch])
    out["index"] = torch.as_tensor([item["index"] for item in batch], dtype=torch.int64)
    out["trial_id"] = [item["trial_id"] for item in batch]
    return out
