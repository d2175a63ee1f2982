"""The training engine: one skorch net, :class:`TorchClassifier`, for every network of hapticlearn.

``TorchClassifier(module=TactileCNN, module__channels=(64, 64, 32), max_epochs=100, ...)`` is a skorch
``NeuralNet`` (the braindecode style): the network class is ``module``, its parameters are ``module__*``, and
the training parameters below are declared once, here. The named estimators (:class:`TactileCNNClassifier`,
...) are thin presets that only fix ``module`` and defaults (:class:`TorchPreset`).

``fit(X, y, groups=None)`` learns what the network is built from before skorch initialises it: the output heads
(read off ``y``), the input shape, the object-disjoint validation split (from ``groups``) and the input
scaling (from the training part of that split). Then skorch runs the loop, the callbacks, early stopping and
checkpointing. ``groups`` stop at ``fit``: skorch 1.4 forwards every ``fit`` keyword to ``module.forward``
as well as to ``train_split`` (with and without scikit-learn's metadata routing; measured, see
``models/torch/tests/test_torch_engine.py``), so the net consumes them and hands skorch the split datasets
(:meth:`TorchClassifier.get_split_datasets`).

Every network is built as ``module(input_shape, n_outputs, **module__params)``: ``input_shape`` is the shape of
one case (a dict of shapes for dict inputs), ``n_outputs`` the size of every head.

Targets
-------
* ``y`` of shape ``(n_cases,)``: one softmax head.
* ``y`` of shape ``(n_cases, n_outputs)`` with labels: one softmax head per column (``predict`` returns
  the same shape).
* ``y`` a 0/1 indicator matrix: one multi-hot head trained with binary cross-entropy on the logits,
  predicted by thresholding the logits at 0.

Every network returns the logits of all heads concatenated, one tensor ``(n_cases, sum(n_outputs))``,
which keeps export to ONNX a single output.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from sklearn.base import ClassifierMixin
from sklearn.model_selection import StratifiedShuffleSplit
from sklearn.utils.multiclass import type_of_target
from sklearn.utils.validation import check_is_fitted
from skorch import NeuralNet
from skorch.callbacks import Checkpoint, EarlyStopping, LRScheduler
from torch import nn

from ...model_selection import object_train_test_split
from ...utils._logging import progress_bar

__all__ = [
    "HeadSpec",
    "InvLR",
    "MultiHeadLoss",
    "TorchClassifier",
    "TorchPreset",
    "count_parameters",
    "resolve_device",
    "seed_everything",
]

_OPTIMIZERS = {
    "adam": torch.optim.Adam,
    "sgd": torch.optim.SGD,
    "adadelta": torch.optim.Adadelta,
}


def resolve_device(device: str | None) -> str:
    """``"auto"`` (or ``None``) is CUDA when available, else CPU; anything else is passed through."""
    if device in (None, "auto"):
        return "cuda" if torch.cuda.is_available() else "cpu"
    return str(device)


def seed_everything(seed: int | None) -> None:
    """Seed torch (CPU and CUDA) so that initialisation and batch order repeat."""
    if seed is None:
        return
    torch.manual_seed(int(seed))
    if torch.cuda.is_available():
        torch.cuda.manual_seed_all(int(seed))


def count_parameters(module: nn.Module, *, trainable_only: bool = True) -> int:
    """Number of (trainable) parameters of ``module``."""
    return int(sum(p.numel() for p in module.parameters() if p.requires_grad or not trainable_only))


def conv_out(length: int, kernel: int, stride: int = 1, padding: int = 0) -> int:
    """Output length of a convolution or pooling along one axis."""
    return math.floor((length + 2 * padding - kernel) / stride) + 1


class InvLR:
    """Caffe's ``inv`` learning-rate policy as a multiplier: ``(1 + gamma * iter) ** -power``.

    With ``base_lr = 0.01``, ``gamma = 1e-4`` and ``power = 0.75`` this is the schedule of Gao et al. 2018
    (paper 001, Eq. 2). A class rather than a lambda so that the net stays picklable.
    """

    def __init__(self, gamma: float = 1e-4, power: float = 0.75):
        self.gamma = gamma
        self.power = power

    def __call__(self, iteration: int) -> float:
        return (1.0 + self.gamma * iteration) ** (-self.power)


@dataclass
class HeadSpec:
    """One output head: ``kind`` is ``"multiclass"`` (softmax over ``classes``) or ``"multilabel"``."""

    name: str
    kind: str
    n_outputs: int
    classes: list = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {"name": self.name, "kind": self.kind, "n_outputs": self.n_outputs, "classes": list(self.classes)}


class MultiHeadLoss(nn.Module):
    """Sum of the heads' losses: cross-entropy for softmax heads, BCE-with-logits for multi-hot heads.

    The encoded target has one column per softmax head (the class index) followed by the multi-hot
    columns, in head order; see :meth:`TorchClassifier._encode_y`.
    """

    def __init__(self, kinds: list[str], sizes: list[int]):
        super().__init__()
        self.kinds = list(kinds)
        self.sizes = list(sizes)

    def forward(self, logits: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        total = logits.new_zeros(())
        out_col, y_col = 0, 0
        for kind, size in zip(self.kinds, self.sizes):
            head = logits[:, out_col : out_col + size]
            if kind == "multiclass":
                total = total + nn.functional.cross_entropy(head, target[:, y_col].long())
                y_col += 1
            else:
                total = total + nn.functional.binary_cross_entropy_with_logits(
                    head, target[:, y_col : y_col + size].float()
                )
                y_col += size
            out_col += size
        return total


class _StandardizeInput(nn.Module):
    """Per-channel standardisation learned on the training cases, kept inside the module (and the ONNX graph).

    Only the first input (the tactile series) is scaled; a second input (an image) passes through.
    """

    def __init__(self, core: nn.Module, mean: np.ndarray, std: np.ndarray):
        super().__init__()
        self.core = core
        self.register_buffer("mean", torch.as_tensor(mean, dtype=torch.float32))
        self.register_buffer("std", torch.as_tensor(std, dtype=torch.float32))

    def forward(self, tactile: torch.Tensor, image: torch.Tensor | None = None) -> torch.Tensor:
        scaled = (tactile - self.mean) / self.std
        return self.core(scaled) if image is None else self.core(scaled, image)


class TorchClassifier(ClassifierMixin, NeuralNet):
    """A torch network as a scikit-learn classifier: ``module`` is the network class, ``module__*`` its parameters.

    Parameters
    ----------
    module : type of torch.nn.Module
        Built in ``fit`` as ``module(input_shape, n_outputs, **module__params)`` (see the module docstring).
    criterion : type of torch.nn.Module
        Built with the heads' ``kinds`` and ``sizes``; the default sums cross-entropy and BCE-with-logits.
    optimizer : {"adam", "sgd", "adadelta"} or type of torch.optim.Optimizer
        Optimiser; ``lr`` is its learning rate, ``momentum`` applies to SGD, ``optimizer__*`` to any.
    max_epochs, batch_size : int
        Upper bound on training epochs; mini-batch size.
    lr_policy : {None, "inv"}
        ``"inv"`` applies Caffe's inv schedule (:class:`InvLR`) per iteration with ``lr_gamma``, ``lr_power``.
    weight_decay : float
        L2 penalty of the optimiser.
    patience : int or None
        Early stopping: stop after this many epochs without a better validation loss and restore the best
        weights. ``None`` trains for ``max_epochs``.
    validation_fraction : float
        Fraction of the training *objects* (``groups`` passed to ``fit``) held out for early stopping;
        without groups the cases are split stratified by the first target. 0 disables the split.
    scale_input : bool
        Standardise every input channel with the training mean and standard deviation (inside the module).
    classes : list, list of lists or None
        Fix the class list of each softmax head (a label outside it is refused); ``None`` infers them.
    device : str
        ``"auto"`` picks CUDA when available (resolved when the net is initialised, as skorch does on load).
    checkpoint_dir : str or None
        Folder where skorch checkpoints the best parameters during training.
    random_state : int or None
        Seed of initialisation, batch order and the validation split.
    verbose : int
        0 silent, 1 skorch's epoch table.
    callbacks : list of (name, skorch.callbacks.Callback) or None
        Extra skorch callbacks, after the ones the parameters above switch on.
    **kwargs
        ``module__*``, ``optimizer__*``, ``iterator_train__*`` ... as in skorch.

    Attributes
    ----------
    module_, optimizer_, history_ : the skorch net's
    heads_ : list of HeadSpec
    classes_ : ndarray, or one per head
    input_shape_, raw_input_shape_ : shape of one case as the network sees it / as passed to ``fit``
    validation_split_ : (train indices, validation indices) into ``fit``'s cases, or None
    n_epochs_, n_parameters_ : int
    """

    # ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    #: number of array dimensions of one case (2: (C, T) series, 3: (C, H, W) images); None accepts any
    _case_ndim: int | None = None

    def __init__(
        self,
        module,
        *,
        criterion=MultiHeadLoss,
        optimizer="adam",
        lr=1e-3,
        max_epochs=100,
        batch_size=64,
        momentum=0.0,
        lr_policy=None,
        lr_gamma=1e-4,
        lr_power=0.75,
        weight_decay=0.0,
        patience=10,
        validation_fraction=0.2,
        scale_input=True,
        classes=None,
        device="auto",
        checkpoint_dir=None,
        random_state=None,
        verbose=0,
        callbacks=None,
        iterator_train__shuffle=True,
        **kwargs,
    ):
        self.momentum = momentum
        self.lr_policy = lr_policy
        self.lr_gamma = lr_gamma
        self.lr_power = lr_power
        self.weight_decay = weight_decay
        self.patience = patience
        self.validation_fraction = validation_fraction
        self.scale_input = scale_input
        self.classes = classes
        self.checkpoint_dir = checkpoint_dir
        self.random_state = random_state
        if kwargs.pop("train_split", None) is not None:
            raise ValueError("train_split is not used: the validation split is validation_fraction of the groups")
        super().__init__(
            module,
            criterion,
            optimizer=optimizer,
            lr=lr,
            max_epochs=max_epochs,
            batch_size=batch_size,
            train_split=None,  # the split is learned in fit from groups (get_split_datasets)
            callbacks=callbacks,
            verbose=verbose,
            device=device,
            iterator_train__shuffle=iterator_train__shuffle,
            **kwargs,
        )

    # ------------------------------------------------------------------ skorch components
    def initialize(self):
        if self.lr_policy not in (None, "inv"):  # checked here, not in set_params (scikit-learn's contract)
            raise ValueError(f"lr_policy must be None or 'inv', got {self.lr_policy!r}")
        self.device = resolve_device(self.device)
        return super().initialize()

    def fit_loop(self, X, y=None, epochs=None, **fit_params):
        """skorch's training loop, with a bar over the epochs on a terminal (none while ``verbose`` prints a table)."""
        total = self.max_epochs if epochs is None else epochs
        name = getattr(self.module, "__name__", type(self.module).__name__)
        with progress_bar(f"training {name}", total=total, verbose=False if self.verbose else None) as advance:
            self._epoch_bar_ = advance  # trailing underscore: not a parameter (skorch's get_params skips it)
            try:
                return super().fit_loop(X, y, epochs=epochs, **fit_params)
            finally:
                del self._epoch_bar_

    def on_epoch_end(self, net, **kwargs):
        super().on_epoch_end(net, **kwargs)
        advance = getattr(self, "_epoch_bar_", None)
        if advance is not None:
            advance()

    def get_default_callbacks(self):
        callbacks = list(super().get_default_callbacks())
        if self.lr_policy == "inv":
            callbacks.append(
                (
                    "lr_inv",
                    LRScheduler(
                        policy=torch.optim.lr_scheduler.LambdaLR,
                        lr_lambda=InvLR(self.lr_gamma, self.lr_power),
                        step_every="batch",
                    ),
                )
            )
        has_valid = getattr(self, "validation_split_", None) is not None
        if has_valid and self.patience is not None:
            callbacks.append(
                ("early_stopping", EarlyStopping(monitor="valid_loss", patience=self.patience, load_best=True))
            )
        if self.checkpoint_dir is not None:
            callbacks.append(
                (
                    "checkpoint",
                    Checkpoint(
                        monitor="valid_loss_best" if has_valid else "train_loss_best",
                        dirname=str(self.checkpoint_dir),
                        f_optimizer=None,
                        f_criterion=None,
                        f_history="history.json",
                    ),
                )
            )
        return callbacks

    def _build_module(self, **overrides) -> nn.Module:
        """The bare network for the fitted shapes and heads; ``overrides`` replace ``module__*`` values."""
        if not isinstance(self.module, type) or not issubclass(self.module, nn.Module):
            raise TypeError(f"module must be a torch.nn.Module class, got {self.module!r}")
        kwargs = {**self.get_params_for("module"), **overrides}
        return self.module(self.input_shape_, self.n_outputs_, **kwargs)

    def initialize_module(self):
        core = self._build_module()
        self.n_parameters_ = count_parameters(core)
        self.module_ = _StandardizeInput(core, self.input_mean_, self.input_std_) if self.scale_input else core
        return self

    def initialize_criterion(self):
        kwargs = self.get_params_for("criterion")
        self.criterion_ = self.criterion([h.kind for h in self.heads_], list(self.n_outputs_), **kwargs)
        return self

    def initialize_optimizer(self, triggered_directly=None):
        optimizer = self.optimizer
        if isinstance(optimizer, str):
            if optimizer not in _OPTIMIZERS:
                raise ValueError(f"optimizer must be one of {sorted(_OPTIMIZERS)}, got {optimizer!r}")
            optimizer = _OPTIMIZERS[optimizer]
        args, kwargs = self.get_params_for_optimizer("optimizer", self.get_all_learnable_params())
        if self.weight_decay:
            kwargs.setdefault("weight_decay", self.weight_decay)
        if optimizer is torch.optim.SGD and self.momentum:
            kwargs.setdefault("momentum", self.momentum)
        self.optimizer_ = optimizer(*args, **kwargs)
        return self

    def get_loss(self, y_pred, y_true, X=None, training=False):
        """The criterion plus, in training, the network's own ``penalty()`` (soft parameter sharing)."""
        loss = super().get_loss(y_pred, y_true, X=X, training=training)
        penalty = getattr(self.module_, "penalty", None)
        if training and callable(penalty):
            loss = loss + penalty()
        return loss

    def get_split_datasets(self, X, y=None, **fit_params):
        """Training and validation datasets from ``validation_split_`` (drawn in ``fit`` from ``groups``)."""
        if self.validation_split_ is None:
            return self._training_dataset(X, y), None
        train, valid = self.validation_split_
        return (
            self._training_dataset(self._index(X, train), y[train]),
            self.get_dataset(self._model_view(self._index(X, valid)), y[valid]),
        )

    # ------------------------------------------------------------------ hooks of the presets
    def _make_heads(self, y: np.ndarray) -> list[HeadSpec]:
        """Infer the output heads from ``y`` (see the module docstring)."""
        classes = self.classes
        if y.ndim == 1:
            return [_multiclass_head("y", y, None if classes is None else list(classes))]
        if type_of_target(y) == "multilabel-indicator" and classes is None:
            return [HeadSpec("labels", "multilabel", y.shape[1], list(range(y.shape[1])))]
        if classes is not None and (
            len(classes) != y.shape[1] or not all(isinstance(c, (list, tuple)) for c in classes)
        ):
            raise ValueError(f"classes must be one list per target column ({y.shape[1]}), got {classes!r}")
        return [
            _multiclass_head(f"y{j}", y[:, j], None if classes is None else list(classes[j])) for j in range(y.shape[1])
        ]

    def _encode_y(self, y: np.ndarray) -> np.ndarray:
        cols = []
        y2 = y.reshape(len(y), -1)
        j = 0
        for head in self.heads_:
            if head.kind == "multiclass":
                lookup = {c: i for i, c in enumerate(head.classes)}
                try:
                    cols.append(np.array([lookup[v] for v in y2[:, j].tolist()], dtype=np.float32)[:, None])
                except KeyError as err:
                    raise ValueError(f"target {head.name!r} has unknown class {err.args[0]!r}") from None
                j += 1
            else:
                block = y2[:, j : j + head.n_outputs]
                if not np.isin(block, (0, 1)).all():
                    raise ValueError(f"multi-hot target {head.name!r} must hold only 0 and 1")
                cols.append(block.astype(np.float32))
                j += head.n_outputs
        return np.hstack(cols)

    def _check_X(self, X, *, reset: bool):
        """Float32 arrays (a dict of them for a mapping input such as MultimodalArrays), checked by name."""
        if isinstance(X, Mapping):
            X = {str(k): _check_array(v, f"X[{k!r}]") for k, v in X.items()}
            lengths = {len(v) for v in X.values()}
            if len(lengths) > 1:
                raise ValueError(f"the inputs have different numbers of cases: { {k: len(v) for k, v in X.items()} }")
        else:
            X = _check_array(X, "X")
            want = self._case_ndim
            if want is not None and X.ndim != want + 1:
                layout = "(n_cases, n_channels, n_timepoints)" if want == 2 else "(n_cases, n_channels, height, width)"
                raise ValueError(f"{type(self).__name__} expects X of shape {layout}, got an array of shape {X.shape}")
        if reset and self._n_cases(X) < 2:
            raise ValueError(f"need at least 2 cases to fit, got {self._n_cases(X)}")
        if not reset and self._case_shape(X) != self.raw_input_shape_:
            raise ValueError(
                f"X has case shape {self._case_shape(X)}, "
                f"but {type(self).__name__} was fitted on {self.raw_input_shape_}"
            )
        return X

    @staticmethod
    def _n_cases(X) -> int:
        return len(next(iter(X.values()))) if isinstance(X, dict) else len(X)

    @staticmethod
    def _index(X, idx):
        return {k: v[idx] for k, v in X.items()} if isinstance(X, dict) else X[idx]

    @staticmethod
    def _case_shape(X):
        if isinstance(X, dict):
            return {k: tuple(int(s) for s in v.shape[1:]) for k, v in X.items()}
        return tuple(int(s) for s in X.shape[1:])

    @staticmethod
    def _scaled(X):
        """The input that ``scale_input`` standardises: the array, or the ``"tactile"`` entry of a dict."""
        return X["tactile"] if isinstance(X, dict) else X

    def _start_fit(self, X) -> None:
        """Called once in ``fit`` before anything else is learned from ``X``."""

    def _model_view(self, X):
        """The deterministic input the module sees for checked cases ``X`` (validation, statistics, predict)."""
        return X

    def _training_dataset(self, X, y_enc):
        """What skorch trains on: the module's view of the training cases; a randomly augmenting dataset for images."""
        return self.get_dataset(self._model_view(X), y_enc)

    # ------------------------------------------------------------------ fit
    def _validation_indices(self, y_enc: np.ndarray, groups) -> tuple[np.ndarray, np.ndarray] | None:
        frac = self.validation_fraction
        if not frac:
            return None
        n = len(y_enc)
        if groups is not None:
            groups = np.asarray(groups)
            if len(groups) != n:
                raise ValueError(f"groups has {len(groups)} entries for {n} cases")
            if len(np.unique(groups)) < 2:
                raise ValueError("need at least 2 objects in groups to hold some out for validation")
            return object_train_test_split(groups, test_size=frac, random_state=self.random_state)
        strat = y_enc[:, 0] if self.heads_[0].kind == "multiclass" else np.zeros(n)
        try:
            splitter = StratifiedShuffleSplit(n_splits=1, test_size=frac, random_state=self.random_state)
            return next(splitter.split(np.zeros(n), strat))
        except ValueError:
            perm = np.random.default_rng(self.random_state).permutation(n)
            n_val = max(1, int(round(frac * n)))
            return np.sort(perm[n_val:]), np.sort(perm[:n_val])

    def fit(self, X, y, groups=None):
        """Train on ``X`` (cases first) and ``y``; ``groups`` (object ids) keep the validation split object-disjoint."""
        X = self._check_X(X, reset=True)
        y = _check_y(y)
        n_cases = self._n_cases(X)
        if len(y) != n_cases:
            raise ValueError(f"X has {n_cases} cases but y has {len(y)}")
        self.heads_ = self._make_heads(y)
        self.y_ndim_ = y.ndim
        y_enc = self._encode_y(y)
        self.raw_input_shape_ = self._case_shape(X)
        self._start_fit(X)
        self.input_shape_ = self._case_shape(self._model_view(self._index(X, np.arange(1))))
        self.n_outputs_ = tuple(h.n_outputs for h in self.heads_)
        self.validation_split_ = self._validation_indices(y_enc, groups)
        if self.scale_input:
            train = np.arange(n_cases) if self.validation_split_ is None else self.validation_split_[0]
            self.input_mean_, self.input_std_ = _input_stats(self._scaled(self._model_view(self._index(X, train))))
        seed_everything(self.random_state)
        super().fit(X, y_enc)
        self.n_epochs_ = len(self.history_)
        self.classes_ = _classes_of(self.heads_)
        return self

    def partial_fit(self, X, y=None, classes=None, **fit_params):
        """Not supported: the heads, the split and the input scaling are learned by ``fit`` (``warm_start`` too)."""
        if fit_params.pop("_routing_method", None) != "fit":  # skorch's fit calls partial_fit with this marker
            raise NotImplementedError(f"{type(self).__name__} learns in fit only; partial_fit is not supported")
        return super().partial_fit(X, y, _routing_method="fit", **fit_params)

    # ------------------------------------------------------------------ predict
    def decision_function(self, X) -> np.ndarray:
        """Logits of all heads, concatenated: ``(n_cases, sum(n_outputs_))``."""
        check_is_fitted(self, "heads_")
        X = self._check_X(X, reset=False)
        return self.forward(self._model_view(X), training=False).float().numpy()

    def _head_slices(self) -> list[slice]:
        """Columns of every head in the concatenated logits."""
        edges = np.cumsum((0,) + self.n_outputs_)
        return [slice(int(a), int(b)) for a, b in zip(edges[:-1], edges[1:])]

    def _split_logits(self, logits: np.ndarray) -> list[np.ndarray]:
        return [logits[:, s] for s in self._head_slices()]

    def predict_proba(self, X):
        """Class probabilities: an array for one softmax head, a list of arrays for several; sigmoid for multi-hot."""
        return self._proba_from_logits(self.decision_function(X))

    def predict(self, X):
        """Labels: 1-D for one softmax head, one column per head otherwise; multi-hot heads threshold logits at 0."""
        return self._predict_from_logits(self.decision_function(X))

    def _proba_from_logits(self, all_logits: np.ndarray):
        parts = []
        for head, logits in zip(self.heads_, self._split_logits(all_logits)):
            if head.kind == "multiclass":
                parts.append(_softmax(logits))
            else:
                parts.append(1.0 / (1.0 + np.exp(-logits)))
        return parts[0] if len(parts) == 1 else parts

    def _predict_from_logits(self, all_logits: np.ndarray):
        cols = []
        for head, logits in zip(self.heads_, self._split_logits(all_logits)):
            if head.kind == "multiclass":
                cols.append(np.asarray(head.classes, dtype=object)[logits.argmax(axis=1)][:, None])
            else:
                cols.append((logits > 0).astype(int))
        if len(cols) == 1 and self.heads_[0].kind == "multiclass":
            return _tidy(cols[0][:, 0])
        if all(h.kind == "multilabel" for h in self.heads_):
            return np.hstack(cols)
        return _tidy(np.hstack(cols))

    def score(self, X, y, sample_weight=None) -> float:
        """Mean accuracy; for several outputs, the fraction of cases with every output right (exact match)."""
        y = np.asarray(y)
        pred = self.predict(X)
        if y.ndim == 1:
            return float(np.average(pred == y, weights=sample_weight))
        return float(np.average((pred == y).all(axis=1), weights=sample_weight))

    # ------------------------------------------------------------------ misc
    def count_parameters(self) -> int:
        """Trainable parameters of the fitted network (input scaling buffers excluded)."""
        check_is_fitted(self, "heads_")
        return self.n_parameters_

    def get_config(self) -> dict[str, Any]:
        """Everything needed to rebuild the fitted module, as plain data (see :mod:`._export`)."""
        check_is_fitted(self, "heads_")
        return {
            "estimator": type(self).__name__,
            "params": _plain_params(self),
            "raw_input_shape": _shape_as_lists(self.raw_input_shape_),
            "input_shape": _shape_as_lists(self.input_shape_),
            "heads": [h.to_dict() for h in self.heads_],
            "y_ndim": self.y_ndim_,
            "preprocessing": {"scale_input": bool(self.scale_input)},
            "n_parameters": self.n_parameters_,
            "n_epochs": self.n_epochs_,
        }

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.non_deterministic = self.random_state is None
        tags.target_tags.single_output = True
        tags.target_tags.multi_output = True
        return tags


class TorchPreset(TorchClassifier):
    """A :class:`TorchClassifier` with its network (``network``) and training defaults (``defaults``) fixed.

    The network's parameters may be given by their short names (``channels=`` for ``module__channels=``), in
    the constructor and in ``set_params``, so that ``TactileCNNClassifier(channels=(8, 8, 8))`` reads as before.
    """

    network: type[nn.Module]
    defaults: dict[str, Any] = {}
    #: short names of ``module__*`` parameters
    module_params: tuple[str, ...] = ()

    def __init__(self, module=None, **kwargs):
        super().__init__(self.network if module is None else module, **{**self.defaults, **self._long_names(kwargs)})

    def set_params(self, **params):
        return super().set_params(**self._long_names(params))

    @classmethod
    def _long_names(cls, params: dict[str, Any]) -> dict[str, Any]:
        out = {}
        for key, value in params.items():
            name = f"module__{key}" if key in cls.module_params else key
            if name in out:
                raise ValueError(f"{cls.__name__}: {key!r} and {name!r} name the same parameter; give one")
            out[name] = value
        return out


def _multiclass_head(name: str, column: np.ndarray, classes: list | None) -> HeadSpec:
    if classes is None:
        classes = np.unique(column).tolist()
    else:
        unknown = sorted(set(np.unique(column).tolist()) - set(classes), key=str)
        if unknown:
            raise ValueError(f"target {name!r} has unknown class(es) {unknown[:10]}; allowed: {classes}")
    if len(classes) < 2:
        raise ValueError(f"target {name!r} needs at least 2 classes, got {classes}")
    return HeadSpec(name, "multiclass", len(classes), list(classes))


def _check_array(X, name: str) -> np.ndarray:
    X = np.asarray(X)
    if X.dtype == object or not np.issubdtype(X.dtype, np.number):
        raise ValueError(f"{name} must be a numeric array, got dtype {X.dtype}")
    if X.ndim < 2:
        raise ValueError(f"{name} must have one row per case and at least one feature axis, got shape {X.shape}")
    bad = ~np.isfinite(X).reshape(len(X), -1).all(axis=1)
    if bad.any():
        raise ValueError(
            f"{name} has NaN or infinite values in {int(bad.sum())} case(s), "
            f"first at index {int(np.flatnonzero(bad)[0])}"
        )
    return X.astype(np.float32, copy=False)


def _check_y(y) -> np.ndarray:
    y = np.asarray(y)
    if y.ndim not in (1, 2):
        raise ValueError(f"y must be 1-D (one label per case) or 2-D, got shape {y.shape}")
    if y.dtype.kind == "f" and not np.isfinite(y).all():
        raise ValueError("y has NaN or infinite values")
    return y


def _input_stats(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard deviation of every channel (axis 1) over cases and the remaining axes."""
    axes = (0,) + tuple(range(2, X.ndim))
    mean = X.mean(axis=axes, keepdims=True)[0]
    std = X.std(axis=axes, keepdims=True)[0]
    return mean.astype(np.float32), np.where(std > 1e-8, std, 1.0).astype(np.float32)


def _softmax(logits: np.ndarray) -> np.ndarray:
    p = np.exp(logits - logits.max(axis=1, keepdims=True))
    return p / p.sum(axis=1, keepdims=True)


def _plain_params(est: TorchClassifier) -> dict[str, Any]:
    """The parameters that differ from the class's defaults, without the network and skorch's bookkeeping."""
    fresh = type(est)(module=est.module).get_params(deep=False)
    return {
        k: v
        for k, v in est.get_params(deep=False).items()
        if k != "module" and not k.startswith("_") and (k not in fresh or not _same(fresh[k], v))
    }


def _same(a, b) -> bool:
    try:
        return bool(a == b) if not isinstance(a, np.ndarray) else np.array_equal(a, b)
    except (TypeError, ValueError):
        return a is b


def _classes_of(heads: list[HeadSpec]):
    """``classes_``: one array for a single softmax head, else one array per head."""
    if len(heads) == 1 and heads[0].kind == "multiclass":
        return np.asarray(heads[0].classes)
    return [np.asarray(h.classes) for h in heads]


def _shape_as_lists(shape):
    """A case shape (a tuple, or a dict of tuples for dict inputs) as JSON-able lists."""
    return {k: list(v) for k, v in shape.items()} if isinstance(shape, dict) else list(shape)


def _tidy(labels: np.ndarray) -> np.ndarray:
    """Object arrays of numbers back to a numeric dtype (labels keep the type they were fitted with)."""
    try:
        values = labels.tolist()
        flat = np.ravel(labels).tolist()
        if all(isinstance(v, (bool, np.bool_)) for v in flat):
            return labels.astype(bool)
        if all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in flat):
            return np.asarray(values, dtype=np.int64)
        if all(isinstance(v, (float, np.floating)) for v in flat):
            return np.asarray(values, dtype=np.float64)
        if all(isinstance(v, str) for v in flat):
            return np.asarray(values, dtype=str)
    except (TypeError, ValueError):
        pass
    return labels


logging.getLogger("skorch").setLevel(logging.WARNING)
