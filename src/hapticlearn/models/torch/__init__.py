"""Neural models of the papers as scikit-learn estimators (needs the ``torch`` extra).

Nothing outside this subpackage imports torch; ``import hapticlearn.models.torch`` is the opt-in.
"""

from ._efficientnet import EfficientNetLite0, load_efficientnet_lite0
from ._engine import BaseTorchClassifier, InvLR, count_parameters, resolve_device
from ._export import ESTIMATORS, OnnxModel, export_onnx, load_model, save_model
from ._haptic_image_cnn import HAPTIC_IMAGE_HEADS, HapticImageCNN, HapticImageCNNClassifier
from ._multitask import MULTITASK_METHODS, MultitaskClassifier, MultitaskNet
from ._nico import (
    NICO_CHANNEL_GROUPS,
    NicoCNN,
    NicoCNNClassifier,
    NicoLSTM,
    NicoLSTMClassifier,
    NicoMLP,
    NicoMLPClassifier,
)
from ._tactile_cnn import TactileCNN, TactileCNNClassifier
from ._tune import TABLE_I_SPACES, tune
from ._visual import SmallVisualCNN, VisualClassifier, VisualNet

__all__ = [
    "BaseTorchClassifier",
    "InvLR",
    "count_parameters",
    "resolve_device",
    "HAPTIC_IMAGE_HEADS",
    "HapticImageCNN",
    "HapticImageCNNClassifier",
    "NICO_CHANNEL_GROUPS",
    "NicoCNN",
    "NicoCNNClassifier",
    "NicoLSTM",
    "NicoLSTMClassifier",
    "NicoMLP",
    "NicoMLPClassifier",
    "TactileCNN",
    "TactileCNNClassifier",
    "EfficientNetLite0",
    "load_efficientnet_lite0",
    "SmallVisualCNN",
    "VisualClassifier",
    "VisualNet",
    "MULTITASK_METHODS",
    "MultitaskClassifier",
    "MultitaskNet",
    "ESTIMATORS",
    "OnnxModel",
    "export_onnx",
    "load_model",
    "save_model",
    "TABLE_I_SPACES",
    "tune",
]
