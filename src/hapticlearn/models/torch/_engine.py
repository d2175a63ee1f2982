"""The training engine: torch modules behind a scikit-learn face, trained by skorch.

Every estimator of :mod:`hapticlearn.models.torch` derives from :class:`BaseTorchClassifier`. It is a
plain scikit-learn estimator (explicit keyword parameters, learned state in ``name_`` attributes), so
``clone``, ``Pipeline``, ``cross_validate`` and ``GridSearchCV`` work unchanged. ``fit`` builds a skorch
``NeuralNet`` around the architecture's ``nn.Module`` and lets skorch run the loop, the callbacks, early
stopping and checkpointing. Composition (rather than subclassing skorch as braindecode does) is used for
two reasons: skorch forwards every ``fit`` keyword to ``module.forward``, so ``groups`` could not reach the
validation split, and the target encoding (several softmax heads, multi-hot blocks) must be learned from
``y`` before the module exists.

Targets
-------
* ``y`` of shape ``(n_cases,)``: one softmax head.
* ``y`` of shape ``(n_cases, n_outputs)`` with labels: one softmax head per column (``predict`` returns
  the same shape).
* ``y`` a 0/1 indicator matrix: one multi-hot head trained with binary cross-entropy on the logits,
  predicted by thresholding the logits at 0.

Every module returns the logits of all heads concatenated, one tensor ``(n_cases, sum(n_outputs))``,
which keeps export to ONNX a single output.
"""

from __future__ import annotations

import copy
import logging
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.model_selection import StratifiedShuffleSplit
from sklearn.utils.multiclass import type_of_target
from sklearn.utils.validation import check_is_fitted
from torch import nn

from ...model_selection import object_train_test_split
from ...utils import logger

__all__ = ["BaseTorchClassifier", "HeadSpec", "InvLR", "count_parameters", "resolve_device", "seed_everything"]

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


class _MultiHeadLoss(nn.Module):
    """Sum of the heads' losses: cross-entropy for softmax heads, BCE-with-logits for multi-hot heads.

    The encoded target has one column per softmax head (the class index) followed by the multi-hot
    columns, in head order; see :meth:`BaseTorchClassifier._encode_y`.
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


def _make_skorch_net(**kwargs):
    """A skorch ``NeuralNet`` whose loss adds the module's own penalty (soft parameter sharing)."""
    from skorch import NeuralNet

    class _HapticNet(NeuralNet):
        def get_loss(self, y_pred, y_true, X=None, training=False):
            loss = super().get_loss(y_pred, y_true, X=X, training=training)
            penalty = getattr(self.module_, "penalty", None)
            if training and callable(penalty):
                loss = loss + penalty()
            return loss

    return _HapticNet(**kwargs)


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


class BaseTorchClassifier(ClassifierMixin, BaseEstimator):
    """Shared fit/predict logic of the torch classifiers (not used directly).

    Subclasses define ``__init__`` with their architecture's parameters followed by the training
    parameters below (an explicit keyword signature, which ``get_params`` reads) ending in
    ``self._store_params(locals())``, and implement :meth:`_build_module`.

    Training parameters
    -------------------
    max_epochs : int
        Upper bound on training epochs.
    batch_size : int
        Mini-batch size.
    optimizer : {"adam", "sgd", "adadelta"}
        Optimiser; ``lr`` is its learning rate, ``momentum`` applies to SGD.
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
        Standardise every input channel with the training mean and standard deviation.
    classes : list, list of lists or None
        Fix the class list of each softmax head (a label outside it is refused); ``None`` infers them.
    device : str
        ``"auto"`` picks CUDA when available.
    checkpoint_dir : str or None
        Folder where skorch checkpoints the best parameters during training.
    random_state : int or None
        Seed of initialisation, batch order and the validation split.
    verbose : int
        0 silent, 1 skorch's epoch table.
    """

    #: number of array dimensions of one input case; 2 → (C, T) series, 3 → (C, H, W) images
    #: ``groups`` (object ids) reach ``fit`` through scikit-learn's metadata routing.
    __metadata_request__fit = {"groups": True}

    _case_ndim: int = 2
    _training_param_names = (
        "max_epochs",
        "batch_size",
        "optimizer",
        "lr",
        "momentum",
        "lr_policy",
        "lr_gamma",
        "lr_power",
        "weight_decay",
        "patience",
        "validation_fraction",
        "scale_input",
        "classes",
        "device",
        "checkpoint_dir",
        "random_state",
        "verbose",
    )

    def _store_params(self, params: dict[str, Any]) -> None:
        """Store every ``__init__`` argument in ``params`` (its ``locals()``) untouched, under its own name."""
        for name in self._get_param_names():
            setattr(self, name, params[name])

    # ------------------------------------------------------------------ to override
    def _build_module(self, input_shape: tuple[int, ...], n_outputs: tuple[int, ...]) -> nn.Module:
        raise NotImplementedError

    def _make_heads(self, y: np.ndarray) -> list[HeadSpec]:
        """Infer the output heads from ``y`` (see the module docstring)."""
        classes = self.classes
        if y.ndim == 1:
            labels = [list(classes)] if classes is not None else [None]
            return [self._multiclass_head("y", y, labels[0])]
        if type_of_target(y) == "multilabel-indicator" and classes is None:
            return [HeadSpec("labels", "multilabel", y.shape[1], list(range(y.shape[1])))]
        if classes is not None and (
            len(classes) != y.shape[1] or not all(isinstance(c, (list, tuple)) for c in classes)
        ):
            raise ValueError(f"classes must be one list per target column ({y.shape[1]}), got {classes!r}")
        return [
            self._multiclass_head(f"y{j}", y[:, j], None if classes is None else list(classes[j]))
            for j in range(y.shape[1])
        ]

    @staticmethod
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

    # ------------------------------------------------------------------ input checks
    def _check_X(self, X, *, reset: bool) -> np.ndarray:
        X = np.asarray(X)
        if X.dtype == object or not np.issubdtype(X.dtype, np.number):
            raise ValueError(f"{type(self).__name__} expects a numeric array, got dtype {X.dtype}")
        want = self._case_ndim + 1
        if X.ndim != want:
            layout = "(n_cases, n_channels, n_timepoints)" if want == 3 else "(n_cases, n_channels, height, width)"
            raise ValueError(f"{type(self).__name__} expects X of shape {layout}, got an array of shape {X.shape}")
        bad = ~np.isfinite(X).reshape(len(X), -1).all(axis=1)
        if bad.any():
            raise ValueError(
                f"X has NaN or infinite values in {int(bad.sum())} case(s), "
                f"first at index {int(np.flatnonzero(bad)[0])}"
            )
        if reset:
            if len(X) < 2:
                raise ValueError(f"need at least 2 cases to fit, got {len(X)}")
        else:
            fitted = tuple(getattr(self, "raw_input_shape_", self.input_shape_))
            if tuple(X.shape[1:]) != fitted:
                raise ValueError(
                    f"X has case shape {tuple(X.shape[1:])}, but {type(self).__name__} was fitted on {fitted}"
                )
        return X.astype(np.float32, copy=False)

    # array helpers; the multitask estimator overrides them for {"tactile", "image"} dict inputs
    @staticmethod
    def _n_cases(X) -> int:
        return len(X)

    @staticmethod
    def _index(X, idx):
        return X[idx]

    @staticmethod
    def _tactile(X):
        return X

    @staticmethod
    def _case_shape(X):
        return tuple(int(s) for s in X.shape[1:])

    # hooks for estimators that transform their input (the visual augmentation): identity here
    def _start_fit(self, X) -> None:
        """Called once in ``fit`` before anything is learned."""

    def _model_view(self, X):
        """The deterministic input the module sees for raw cases ``X`` (validation, statistics, predict)."""
        return X

    def _training_data(self, X, y_enc):
        """What skorch trains on: arrays here, a randomly augmenting dataset for images."""
        return X, y_enc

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

    def _check_y(self, y) -> np.ndarray:
        y = np.asarray(y)
        if y.ndim not in (1, 2):
            raise ValueError(f"y must be 1-D (one label per case) or 2-D, got shape {y.shape}")
        if y.dtype.kind == "f" and not np.isfinite(y).all():
            raise ValueError("y has NaN or infinite values")
        return y

    # ------------------------------------------------------------------ fit
    def _input_stats(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        axes = (0,) + tuple(range(2, X.ndim))
        mean = X.mean(axis=axes, keepdims=True)[0]
        std = X.std(axis=axes, keepdims=True)[0]
        return mean.astype(np.float32), np.where(std > 1e-8, std, 1.0).astype(np.float32)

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
        strat = y_enc[:, 0] if self.heads_[0].kind == "multiclass" else None
        try:
            splitter = StratifiedShuffleSplit(n_splits=1, test_size=frac, random_state=self.random_state)
            return next(splitter.split(np.zeros(n), strat if strat is not None else np.zeros(n)))
        except ValueError:
            rng = np.random.default_rng(self.random_state)
            perm = rng.permutation(n)
            n_val = max(1, int(round(frac * n)))
            return np.sort(perm[n_val:]), np.sort(perm[:n_val])

    def _make_optimizer_kwargs(self) -> dict[str, Any]:
        if self.optimizer not in _OPTIMIZERS:
            raise ValueError(f"optimizer must be one of {sorted(_OPTIMIZERS)}, got {self.optimizer!r}")
        kwargs: dict[str, Any] = {"optimizer": _OPTIMIZERS[self.optimizer], "lr": self.lr}
        if self.weight_decay:
            kwargs["optimizer__weight_decay"] = self.weight_decay
        if self.optimizer == "sgd" and self.momentum:
            kwargs["optimizer__momentum"] = self.momentum
        return kwargs

    def _callbacks(self, has_valid: bool) -> list:
        from skorch.callbacks import Checkpoint, EarlyStopping, LRScheduler

        callbacks: list = []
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
        elif self.lr_policy is not None:
            raise ValueError(f"lr_policy must be None or 'inv', got {self.lr_policy!r}")
        if has_valid and self.patience is not None:
            callbacks.append(
                ("early_stopping", EarlyStopping(monitor="valid_loss", patience=self.patience, load_best=True))
            )
        callbacks.extend(getattr(self, "_extra_callbacks", []))  # set by tune(), not a parameter
        if self.checkpoint_dir is not None:
            monitor = "valid_loss_best" if has_valid else "train_loss_best"
            callbacks.append(
                (
                    "checkpoint",
                    Checkpoint(
                        monitor=monitor,
                        dirname=str(self.checkpoint_dir),
                        f_optimizer=None,
                        f_criterion=None,
                        f_history="history.json",
                    ),
                )
            )
        return callbacks

    def fit(self, X, y, groups=None):
        """Train on ``X`` (cases first) and ``y``; ``groups`` (object ids) keep the validation split object-disjoint."""
        from skorch.dataset import Dataset
        from skorch.helper import predefined_split

        X = self._check_X(X, reset=True)
        y = self._check_y(y)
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
        self.device_ = resolve_device(self.device)

        split = self._validation_indices(y_enc, groups)
        train_idx = np.arange(n_cases) if split is None else split[0]
        if self.scale_input:
            self.input_mean_, self.input_std_ = self._input_stats(
                self._tactile(self._model_view(self._index(X, train_idx)))
            )
        seed_everything(self.random_state)
        core = self._build_module(self.input_shape_, self.n_outputs_)
        module = _StandardizeInput(core, self.input_mean_, self.input_std_) if self.scale_input else core

        kwargs = self._make_optimizer_kwargs()
        if split is None:
            kwargs["train_split"] = None
        else:
            kwargs["train_split"] = predefined_split(
                Dataset(self._model_view(self._index(X, split[1])), y_enc[split[1]])
            )
        self.net_ = _make_skorch_net(
            module=module,
            criterion=_MultiHeadLoss([h.kind for h in self.heads_], list(self.n_outputs_)),
            max_epochs=self.max_epochs,
            batch_size=self.batch_size,
            iterator_train__shuffle=True,
            callbacks=self._callbacks(split is not None),
            device=self.device_,
            verbose=self.verbose,
            **kwargs,
        )
        logger.debug(
            "%s: %d parameters, input %s, heads %s",
            type(self).__name__,
            count_parameters(module),
            self.input_shape_,
            [h.to_dict() for h in self.heads_],
        )
        self.net_.fit(*self._training_data(self._index(X, train_idx), y_enc[train_idx]))
        self.module_ = self.net_.module_
        self.history_ = [{k: v for k, v in row.items() if k != "batches"} for row in self.net_.history]
        self.n_epochs_ = len(self.history_)
        self.n_parameters_ = count_parameters(core)
        self.classes_ = _classes_of(self.heads_)
        return self

    # ------------------------------------------------------------------ predict
    def decision_function(self, X) -> np.ndarray:
        """Logits of all heads, concatenated: ``(n_cases, sum(n_outputs_))``."""
        check_is_fitted(self, "module_")
        X = self._check_X(X, reset=False)
        return self._forward(self._model_view(X))

    def _forward(self, X) -> np.ndarray:
        self.module_.eval()
        out = []
        n_cases = self._n_cases(X)
        with torch.no_grad():
            for start in range(0, n_cases, 1024):
                batch = self._index(X, np.arange(start, min(start + 1024, n_cases)))
                if isinstance(batch, dict):
                    tensors = {k: torch.as_tensor(v, device=self.device_) for k, v in batch.items()}
                    out.append(self.module_(**tensors).float().cpu().numpy())
                else:
                    out.append(self.module_(torch.as_tensor(batch, device=self.device_)).float().cpu().numpy())
        return np.concatenate(out) if out else np.zeros((0, sum(self.n_outputs_)), dtype=np.float32)

    def _split_logits(self, logits: np.ndarray) -> list[np.ndarray]:
        edges = np.cumsum((0,) + self.n_outputs_)
        return [logits[:, a:b] for a, b in zip(edges[:-1], edges[1:])]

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
                z = logits - logits.max(axis=1, keepdims=True)
                p = np.exp(z)
                parts.append(p / p.sum(axis=1, keepdims=True))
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
        """Trainable parameters of the fitted architecture (input scaling buffers excluded)."""
        check_is_fitted(self, "module_")
        return self.n_parameters_

    def get_config(self) -> dict[str, Any]:
        """Everything needed to rebuild the fitted module, as JSON-able data (see :mod:`._export`)."""
        check_is_fitted(self, "module_")
        return {
            "estimator": type(self).__name__,
            "params": copy.deepcopy(self.get_params(deep=False)),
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


def conv_out(length: int, kernel: int, stride: int = 1, padding: int = 0) -> int:
    """Output length of a convolution or pooling along one axis."""
    return math.floor((length + 2 * padding - kernel) / stride) + 1


logging.getLogger("skorch").setLevel(logging.WARNING)
