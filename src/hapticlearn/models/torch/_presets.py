"""Named presets of :class:`~hapticlearn.models.torch.TorchClassifier`: each fixes a network and the paper's
training defaults, nothing else.

* :class:`TactileCNNClassifier`: the tactile 1D CNN of paper 000 (Zhang et al.), Adam, learning rate 2e-5,
  batch 4 (250 epochs in the paper; 100 here, with early stopping).
* :class:`HapticImageCNNClassifier`: the haptic-image CNN of paper 001 (Gao et al. 2018); Adam by default so
  that tiny presets converge in few epochs, :meth:`~HapticImageCNNClassifier.paper_schedule` is the paper's.
* :class:`NicoCNNClassifier`, :class:`NicoLSTMClassifier`, :class:`NicoMLPClassifier`: the NICO models of
  paper 003 (Kerzel et al. 2019), one squeeze of 52 time steps x 8 channels, 16 objects. All are trained with
  Adadelta (the paper does not tune the learning rate; Keras's Adadelta, lr 1.0) on categorical cross-entropy
  with early stopping (patience 50 on validation accuracy in the paper; we stop on validation loss) and
  1/9 of the training objects for validation. Published 10-fold accuracies: CNN 0.666 +- 0.029 (batch 36),
  LSTM 0.598 +- 0.058 (batch 28), MLP 0.534 +- 0.021 (batch 76); the CNN on one channel group: position
  0.253 +- 0.022, current 0.525 +- 0.038, tactile 0.476 +- 0.022. Deviation: torch's Adadelta uses rho 0.9
  where Keras uses 0.95.

The network's parameters keep their short names (``channels=`` for ``module__channels=``), see
:class:`~hapticlearn.models.torch.TorchPreset`.
"""

from __future__ import annotations

from ._engine import TorchPreset
from ._haptic_image_cnn import HapticImageCNN
from ._nico_cnn import NicoCNN
from ._nico_lstm import NicoLSTM
from ._nico_mlp import NicoMLP
from ._tactile_cnn import TactileCNN

__all__ = [
    "HapticImageCNNClassifier",
    "NicoCNNClassifier",
    "NicoLSTMClassifier",
    "NicoMLPClassifier",
    "TactileCNNClassifier",
]

_NICO = {
    "max_epochs": 200,
    "optimizer": "adadelta",
    "lr": 1.0,
    "patience": 50,
    "validation_fraction": 1 / 9,
    "scale_input": False,
}


class TactileCNNClassifier(TorchPreset):
    """The tactile 1D CNN of paper 000 (:class:`TactileCNN`) with a linear softmax (or multi-hot) head.

    Network parameters ``channels``, ``kernels``, ``strides``, ``dropout``; training parameters as
    :class:`~hapticlearn.models.torch.TorchClassifier`.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.random.default_rng(0).normal(size=(8, 32, 150)).astype("float32")
    >>> clf = TactileCNNClassifier(max_epochs=1, validation_fraction=0, random_state=0).fit(X, [0, 1] * 4)
    >>> clf.predict(X).shape
    (8,)
    """

    network = TactileCNN
    module_params = ("channels", "kernels", "strides", "dropout")
    defaults = {"max_epochs": 100, "batch_size": 4, "lr": 2e-5}
    _case_ndim = 2


class HapticImageCNNClassifier(TorchPreset):
    """The haptic-image CNN of paper 001 (:class:`HapticImageCNN`).

    ``y`` has one column per head in the order hardness, thermal conductivity, roughness, texture, category
    (:data:`HAPTIC_IMAGE_HEADS`); a single column trains one head. Fix the head sizes of the paper with
    ``classes=[[0, ..., 5], ...]`` when the training data may lack a class. Network parameters ``filters``,
    ``kernels``, ``pool``, ``n_hidden``, ``dropout``, ``category_from_heads``.
    """

    network = HapticImageCNN
    module_params = ("filters", "kernels", "pool", "n_hidden", "dropout", "category_from_heads")
    defaults = {"max_epochs": 100, "batch_size": 64, "lr": 1e-3, "momentum": 0.9}
    _case_ndim = 2

    @staticmethod
    def paper_schedule() -> dict:
        """The training settings of paper 001: SGD, momentum 0.9, inv policy, batch 1000 (600 iterations)."""
        return {
            "optimizer": "sgd",
            "lr": 0.01,
            "momentum": 0.9,
            "lr_policy": "inv",
            "lr_gamma": 1e-4,
            "lr_power": 0.75,
            "batch_size": 1000,
        }


class NicoCNNClassifier(TorchPreset):
    """The NICO CNN of paper 003 (:class:`NicoCNN`: 160 filters of 7 x 4, dense 192).

    ``channels`` is a group of :data:`NICO_CHANNEL_GROUPS` (``"position"``, ``"current"``, ``"tactile"``),
    explicit indices, or None (all 8); further network parameters ``n_filters``, ``kernel_size``, ``n_dense``.
    """

    network = NicoCNN
    module_params = ("channels", "n_filters", "kernel_size", "n_dense")
    defaults = {**_NICO, "batch_size": 36}
    _case_ndim = 2


class NicoLSTMClassifier(TorchPreset):
    """The NICO LSTM of paper 003 (:class:`NicoLSTM`: 52 units, dropout 0.5); ``channels``, ``n_units``, ``dropout``."""

    network = NicoLSTM
    module_params = ("channels", "n_units", "dropout")
    defaults = {**_NICO, "batch_size": 28}
    _case_ndim = 2


class NicoMLPClassifier(TorchPreset):
    """The NICO MLP of paper 003 on the last time step (:class:`NicoMLP`: 644 and 358 units, dropout 0.62 and
    0.017); ``channels``, ``n_units``, ``dropout``."""

    network = NicoMLP
    module_params = ("channels", "n_units", "dropout")
    defaults = {**_NICO, "batch_size": 76}
    _case_ndim = 2
