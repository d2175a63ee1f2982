"""Saving, loading and ONNX export of the fitted torch estimators, without pickle of arbitrary code.

A saved model is a folder:

* ``config.json``: the estimator's class name and its network's (looked up in :data:`ESTIMATORS` and
  :data:`NETWORKS`, never imported from the file), the parameters that differ from the defaults, input shape,
  heads with their class names, preprocessing, parameter count and the versions it was made with;
* ``weights.pt``: the module's ``state_dict``, tensors only, read back with ``torch.load(weights_only=True)``.

:func:`export_onnx` writes an ONNX graph of the same module (input scaling included) whose metadata
carries the config; :class:`OnnxModel` runs it with onnxruntime and decodes the logits exactly as the
estimator does.
"""

from __future__ import annotations

import inspect
import json
import os
import tempfile
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from ...utils import to_jsonable, write_json
from ...utils._sysinfo import sys_info
from ._engine import HeadSpec, TorchClassifier, _classes_of, resolve_device
from ._haptic_image_cnn import HapticImageCNN
from ._multitask import MultitaskClassifier
from ._multitask_net import MultitaskNet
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
from ._tactile_cnn import TactileCNN
from ._visual import VisualClassifier
from ._visual_net import VisualNet

__all__ = [
    "ESTIMATORS",
    "NETWORKS",
    "save_model",
    "load_model",
    "export_onnx",
    "OnnxModel",
    "FORMAT_VERSION",
    "MAX_MODEL_WEIGHTS",
    "MAX_INPUT_ELEMENTS",
    "ModelFileError",
]

FORMAT_VERSION = 2
#: the estimators a saved model may name
ESTIMATORS: dict[str, type[TorchClassifier]] = {
    cls.__name__: cls
    for cls in (
        TorchClassifier,
        TactileCNNClassifier,
        HapticImageCNNClassifier,
        NicoCNNClassifier,
        NicoLSTMClassifier,
        NicoMLPClassifier,
        VisualClassifier,
        MultitaskClassifier,
    )
}
#: the networks a saved model may name as its ``module``
NETWORKS: dict[str, type[torch.nn.Module]] = {
    cls.__name__: cls for cls in (TactileCNN, HapticImageCNN, NicoCNN, NicoLSTM, NicoMLP, VisualNet, MultitaskNet)
}


def _allowed_transformers() -> dict[str, type]:
    """The only estimator-valued parameters a saved model may hold (rebuilt by name, never unpickled)."""
    from ...preprocessing import ImageAugmentation

    return {"ImageAugmentation": ImageAugmentation}


def _encode_params(value):
    """Tuples survive JSON as ``{"__tuple__": [...]}`` so that loaded parameters equal the saved ones."""
    if hasattr(value, "get_params") and type(value).__name__ in _allowed_transformers():
        return {"__estimator__": type(value).__name__, "params": _encode_params(value.get_params(deep=False))}
    if isinstance(value, tuple):
        return {"__tuple__": [_encode_params(v) for v in value]}
    if isinstance(value, list):
        return [_encode_params(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _encode_params(v) for k, v in value.items()}
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise TypeError(f"parameter value {value!r} of type {type(value).__name__} cannot be saved as plain data")


def _decode_params(value):
    if isinstance(value, dict):
        if set(value) == {"__tuple__"}:
            return tuple(_decode_params(v) for v in value["__tuple__"])
        if set(value) == {"__estimator__", "params"}:
            allowed = _allowed_transformers()
            if value["__estimator__"] not in allowed:
                raise ValueError(f"unknown transformer {value['__estimator__']!r} in config; known: {sorted(allowed)}")
            return allowed[value["__estimator__"]](**_decode_params(value["params"]))
        return {k: _decode_params(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_decode_params(v) for v in value]
    return value


def _full_config(estimator: TorchClassifier) -> dict[str, Any]:
    config = estimator.get_config()
    network = estimator.module.__name__
    if NETWORKS.get(network) is not estimator.module:
        raise TypeError(f"cannot save a model of network {network}; known networks: {sorted(NETWORKS)}")
    config["module"] = network
    config["params"] = _encode_params(config["params"])
    config["format"] = "hapticlearn-torch-model"
    config["format_version"] = FORMAT_VERSION
    config["versions"] = sys_info()
    return to_jsonable(config)


def save_model(estimator: TorchClassifier, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write the fitted ``estimator`` to the folder ``path`` (``config.json`` + ``weights.pt``)."""
    path = Path(path)
    if type(estimator).__name__ not in ESTIMATORS:
        raise TypeError(f"cannot save {type(estimator).__name__}; known estimators: {sorted(ESTIMATORS)}")
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    config = _full_config(estimator)
    path.mkdir(parents=True, exist_ok=True)
    state = {k: v.detach().cpu().clone() for k, v in estimator.module_.state_dict().items()}
    fd, tmp = tempfile.mkstemp(prefix=".weights.", suffix=".tmp", dir=path)
    os.close(fd)
    try:
        torch.save(state, tmp)
        os.replace(tmp, path / "weights.pt")
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    write_json(path / "config.json", config, overwrite=True)
    return path


def _tuplify(shape):
    if isinstance(shape, dict):
        return {k: tuple(int(s) for s in v) for k, v in shape.items()}
    return tuple(int(s) for s in shape)


def _skeleton(config: dict[str, Any], *, device: str = "cpu") -> TorchClassifier:
    """An estimator with the fitted attributes of ``config`` but no weights yet."""
    if config.get("format") != "hapticlearn-torch-model":
        raise ValueError("not a hapticlearn torch model (config.json lacks format 'hapticlearn-torch-model')")
    if int(config.get("format_version", 0)) > FORMAT_VERSION:
        raise ValueError(f"model format version {config['format_version']} is newer than this hapticlearn reads")
    name = config["estimator"]
    if name not in ESTIMATORS:
        raise ValueError(f"unknown estimator {name!r} in config; known: {sorted(ESTIMATORS)}")
    # format 1 (before the one engine) named only the preset, whose network is fixed
    network = config.get("module", getattr(ESTIMATORS[name], "network", TorchClassifier).__name__)
    if network not in NETWORKS:
        raise ValueError(f"unknown network {network!r} in config; known: {sorted(NETWORKS)}")
    est = ESTIMATORS[name](module=NETWORKS[network], **_decode_params(config["params"]))
    est.heads_ = [HeadSpec(**h) for h in config["heads"]]
    est.input_shape_ = _tuplify(config["input_shape"])
    est.raw_input_shape_ = _tuplify(config.get("raw_input_shape", config["input_shape"]))
    if getattr(est, "augmentation", None) is not None:
        est.augmentation_ = est.augmentation
    est.n_outputs_ = tuple(h.n_outputs for h in est.heads_)
    est.y_ndim_ = config["y_ndim"]
    est.n_parameters_ = config["n_parameters"]
    est.n_epochs_ = config["n_epochs"]
    est.device = resolve_device(device)
    if "tasks" in config:
        est.tasks_ = [tuple(t) for t in config["tasks"]]
    est.classes_ = _classes_of(est.heads_)
    return est


#: Most weights (tensor elements) a saved model may hold, and the largest input a config may declare.
MAX_MODEL_WEIGHTS = 500_000_000
MAX_INPUT_ELEMENTS = 100_000_000


class ModelFileError(ValueError):
    """A saved model folder that cannot be loaded: the message names the file and what is wrong with it."""


def _read_config(file: Path) -> dict[str, Any]:
    try:
        config = json.loads(file.read_text(encoding="utf-8"))
    except UnicodeDecodeError as err:
        raise ModelFileError(f"{file}: not UTF-8 text (byte {err.start})") from None
    except json.JSONDecodeError as err:
        raise ModelFileError(f"{file}: not valid JSON (line {err.lineno}, column {err.colno}: {err.msg})") from None
    if not isinstance(config, dict):
        raise ModelFileError(f"{file}: a model config is a JSON object, got {type(config).__name__}")
    for key in ("estimator", "params", "heads", "input_shape", "y_ndim", "n_parameters", "n_epochs"):
        if key not in config:
            raise ModelFileError(f"{file}: field {key!r} is missing")
    shapes = config["input_shape"].values() if isinstance(config["input_shape"], dict) else [config["input_shape"]]
    for shape in shapes:
        if not isinstance(shape, list) or not all(isinstance(n, int) and 0 < n <= MAX_INPUT_ELEMENTS for n in shape) \
                or int(np.prod(shape, dtype=object)) > MAX_INPUT_ELEMENTS:
            raise ModelFileError(f"{file}: input_shape {shape!r} is not a list of positive sizes of at most "
                                 f"{MAX_INPUT_ELEMENTS:,} elements")
    return config


def _read_weights(file: Path) -> dict[str, torch.Tensor]:
    """The tensors of ``weights.pt`` (``weights_only=True``: no code runs), all finite and within the size limit."""
    if not file.is_file():
        raise FileNotFoundError(f"{file}: the model's weights are missing")
    try:
        with warnings.catch_warnings():  # torch's notes on a foreign pickle protocol: the file is judged below
            warnings.simplefilter("ignore", UserWarning)
            state = torch.load(file, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises UnpicklingError, RuntimeError, EOFError... for a damaged or foreign file
        message = " ".join(str(err).split())[:200]
        raise ModelFileError(f"{file}: not a weights file written by save_model ({type(err).__name__}: {message})") \
            from None
    if not isinstance(state, dict) or not all(isinstance(k, str) and isinstance(v, torch.Tensor)
                                              for k, v in state.items()):
        raise ModelFileError(f"{file}: weights must map parameter names to tensors")
    total = sum(v.numel() for v in state.values())
    if total > MAX_MODEL_WEIGHTS:
        raise ModelFileError(f"{file}: {total:,} weights is above the limit of {MAX_MODEL_WEIGHTS:,}")
    for name, tensor in state.items():
        if tensor.is_floating_point() or tensor.is_complex():
            bad = int((~torch.isfinite(tensor)).sum())
            if bad:
                raise ModelFileError(f"{file}: {bad} of the {tensor.numel()} values of {name!r} are NaN or infinite; "
                                     "a model with non-finite weights is refused")
    return state


def load_model(path: str | os.PathLike, *, device: str = "cpu") -> TorchClassifier:
    """Read a model written by :func:`save_model`; weights are loaded with ``weights_only=True``.

    A damaged or tampered folder raises :class:`ModelFileError` (a ``ValueError``) naming the file: bad JSON,
    missing fields, unknown estimators or networks, weights that are not tensors, do not fit the network, or
    hold NaN or infinite values.
    """
    path = Path(path)
    config = _read_config(path / "config.json")
    try:
        est = _skeleton(config, device=device)
    except (TypeError, KeyError, AttributeError, ValueError) as err:
        what = f"field {err.args[0]!r} is missing" if isinstance(err, KeyError) else " ".join(str(err).split())
        raise ModelFileError(f"{path / 'config.json'}: {what}") from None
    state = _read_weights(path / "weights.pt")
    if est.scale_input:
        if "mean" not in state or "std" not in state:
            raise ModelFileError(f"{path / 'weights.pt'}: the input scaling ('mean', 'std') is missing")
        est.input_mean_, est.input_std_ = state["mean"].numpy(), state["std"].numpy()
    try:
        _initialize_without_imagenet(est)
        est.module_.load_state_dict(state, strict=True)
    except (RuntimeError, TypeError, ValueError, KeyError) as err:
        message = " ".join(str(err).split())[:300]
        raise ModelFileError(f"{path}: the weights do not fit the network its config describes ({message})") from None
    est.module_.eval()
    return est


def _initialize_without_imagenet(est: TorchClassifier) -> None:
    """Initialise the net; the saved weights replace any ImageNet ones, so those are not read."""
    if "pretrained" not in inspect.signature(est.module).parameters:
        est.initialize()
        return
    given = est.get_params(deep=False).get("module__pretrained")
    est.module__pretrained = False  # read by skorch's get_params_for("module")
    try:
        est.initialize()
    finally:
        if given is None:
            del est.module__pretrained
        else:
            est.module__pretrained = given


def _dummy_inputs(est: TorchClassifier) -> tuple[tuple, list[str]]:
    shape = est.input_shape_
    if isinstance(shape, dict):
        names = [k for k in ("tactile", "image") if k in shape]
        return tuple(torch.zeros((2, *shape[k])) for k in names), names
    return (torch.zeros((2, *shape)),), ["input"]


def export_onnx(
    estimator: TorchClassifier, path: str | os.PathLike, *, overwrite: bool = False, opset_version: int = 18
) -> Path:
    """Write the fitted ``estimator``'s module as ONNX (dynamic batch size) with its config in the metadata."""
    import onnx

    path = Path(path)
    if path.exists() and not overwrite:
        raise FileExistsError(f"{path} exists; pass overwrite=True to replace it")
    config = _full_config(estimator)
    module = estimator.module_
    device = next(module.parameters()).device
    module = module.cpu().eval()
    args, names = _dummy_inputs(estimator)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with warnings.catch_warnings():  # the TorchScript exporter's deprecation and tracer notes
            warnings.simplefilter("ignore")
            torch.onnx.export(
                module,
                args,
                str(tmp),
                input_names=names,
                output_names=["logits"],
                dynamic_axes={**{n: {0: "batch"} for n in names}, "logits": {0: "batch"}},
                opset_version=opset_version,
                dynamo=False,
            )
        model = onnx.load(str(tmp))
        entry = model.metadata_props.add()
        entry.key, entry.value = "hapticlearn_config", json.dumps(config)
        onnx.save(model, str(tmp))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        module.to(device)
    return path


class OnnxModel:
    """Inference with onnxruntime on a file written by :func:`export_onnx`: ``decision_function``,
    ``predict_proba`` and ``predict`` behave as the estimator's."""

    def __init__(self, path: str | os.PathLike):
        import onnxruntime as ort

        self.path = Path(path)
        self.session = ort.InferenceSession(str(self.path), providers=["CPUExecutionProvider"])
        meta = self.session.get_modelmeta().custom_metadata_map
        if "hapticlearn_config" not in meta:
            raise ValueError(f"{self.path} was not written by hapticlearn's export_onnx (no config metadata)")
        self.config = json.loads(meta["hapticlearn_config"])
        self._decoder = _skeleton(self.config)
        self.input_names = [i.name for i in self.session.get_inputs()]

    def decision_function(self, X) -> np.ndarray:
        X = self._decoder._model_view(self._decoder._check_X(X, reset=False))
        feeds = (
            {k: np.ascontiguousarray(X[k]) for k in self.input_names}
            if isinstance(X, dict)
            else {self.input_names[0]: np.ascontiguousarray(X)}
        )
        return self.session.run(["logits"], feeds)[0]

    def predict_proba(self, X):
        return self._decoder._proba_from_logits(self.decision_function(X))

    def predict(self, X):
        return self._decoder._predict_from_logits(self.decision_function(X))
