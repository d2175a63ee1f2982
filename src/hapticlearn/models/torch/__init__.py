"""Neural models of the papers as scikit-learn estimators (needs the ``torch`` extra).

One engine, :class:`TorchClassifier` (a skorch net: ``module=`` a network class, ``module__*`` its
parameters), and named presets that fix a network and the paper's defaults. One file per network.
Nothing outside this subpackage imports torch; ``import hapticlearn.models.torch`` is the opt-in.
"""

from ._efficientnet import EfficientNetLite0, load_efficientnet_lite0
from ._efficientnet_embedding import EfficientNetEmbedding
from ._engine import InvLR, MultiHeadLoss, TorchClassifier, TorchPreset, count_parameters, resolve_device
from ._export import ESTIMATORS, NETWORKS, ModelFileError, OnnxModel, export_onnx, load_model, save_model
from ._fusion_nets import DeepFusionNet
from ._haptic_image_cnn import HAPTIC_IMAGE_HEADS, HapticImageCNN
from ._multitask import MultitaskClassifier
from ._multitask_net import MULTITASK_METHODS, MultitaskNet
from ._nico_channels import NICO_CHANNEL_GROUPS
from ._nico_cnn import NicoCNN
from ._nico_lstm import NicoLSTM
from ._nico_mlp import NicoMLP
from ._presets import (
    HapticImageCNNClassifier,
    NicoCNNClassifier,
    NicoLSTMClassifier,
    NicoMLPClassifier,
    TactileCNNClassifier,
)
from ._small_visual_cnn import SmallVisualCNN
from ._tactile_cnn import TactileCNN
from ._tune import TABLE_I_SPACES, tune
from ._visual import VisualClassifier
from ._visual_net import VisualNet

__all__ = [
    "TorchClassifier",
    "TorchPreset",
    "MultiHeadLoss",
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
    "EfficientNetEmbedding",
    "SmallVisualCNN",
    "VisualClassifier",
    "VisualNet",
    "MULTITASK_METHODS",
    "MultitaskClassifier",
    "MultitaskNet",
    "DeepFusionNet",
    "ESTIMATORS",
    "NETWORKS",
    "OnnxModel",
    "export_onnx",
    "load_model",
    "ModelFileError",
    "save_model",
    "TABLE_I_SPACES",
    "tune",
]
