"""The image classifier of paper 000's visual branches as an estimator, with the image augmentation of issue 5.

Input images are ``(n_cases, 3, height, width)`` float arrays. ``augmentation=`` takes
:class:`hapticlearn.preprocessing.ImageAugmentation` (the paper's 70-130 % brightness, contrast and saturation,
300 x 300 resize, random 224 x 224 crop, horizontal flip): training cases get a fresh random draw on every
access, validation and predicted cases its deterministic resize and centre crop.
"""

from __future__ import annotations

import numpy as np
import torch
from sklearn.base import clone

from ._engine import TorchPreset
from ._visual_net import VisualNet

__all__ = ["VisualClassifier"]


class _AugmentedImages(torch.utils.data.Dataset):
    """Training images drawn through the augmentation's random ``fit_transform``, a fresh draw on every access.

    The draws come from one seeded generator consumed in the order skorch asks for cases, so a seeded fit
    repeats (single-process loading).
    """

    def __init__(self, X: np.ndarray, y: np.ndarray, augmentation, seed: int):
        self.X = np.ascontiguousarray(X.transpose(0, 2, 3, 1))
        self.y = y
        self.augmentation = augmentation
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.X)

    def __getitem__(self, i):
        aug = clone(self.augmentation).set_params(random_state=int(self.rng.integers(2**31)))
        img = np.asarray(aug.fit_transform(self.X[i : i + 1]), dtype=np.float32)[0]
        return torch.as_tensor(np.ascontiguousarray(img.transpose(2, 0, 1))), torch.as_tensor(self.y[i])


class VisualClassifier(TorchPreset):
    """An image classifier on a visual branch of paper 000 (:class:`VisualNet`).

    Network parameters ``backbone`` (``"small"`` or ``"efficientnet_lite0"``), ``pretrained``,
    ``freeze_backbone``, ``dropout``. ``scale_input`` standardises each colour channel with the training
    images' statistics.

    Parameters
    ----------
    augmentation : ImageAugmentation or None
        Random augmentation of the training images; its deterministic view for validation and prediction.
    """

    network = VisualNet
    module_params = ("backbone", "pretrained", "freeze_backbone", "dropout")
    defaults = {"max_epochs": 50, "batch_size": 4, "lr": 2e-5}
    _case_ndim = 3

    def __init__(self, module=None, *, augmentation=None, **kwargs):
        self.augmentation = augmentation
        super().__init__(module, **kwargs)

    def _start_fit(self, X) -> None:
        self.augmentation_ = None if self.augmentation is None else clone(self.augmentation)

    def _model_view(self, X):
        """Test-time view: the augmentation's deterministic ``transform`` (resize, centre crop), channels first."""
        if getattr(self, "augmentation_", None) is None:
            return X
        out = self.augmentation_.transform(np.ascontiguousarray(X.transpose(0, 2, 3, 1)))
        return np.ascontiguousarray(np.asarray(out, dtype=np.float32).transpose(0, 3, 1, 2))

    def _training_dataset(self, X, y_enc):
        if self.augmentation_ is None:
            return super()._training_dataset(X, y_enc)
        seed = np.random.default_rng(self.random_state).integers(2**31)
        return _AugmentedImages(X, y_enc, self.augmentation_, int(seed))
