"""Object description with the multitask methods of paper 000 (Zhang et al.), as an estimator.

The networks are :class:`~hapticlearn.models.torch.MultitaskNet` (see :mod:`._multitask_net` for the five
methods). ``X`` is a :class:`~hapticlearn.MultimodalArrays` (or a dict) ``{"tactile": (n, C, T), "image":
(n, 3, H, W)}`` of paired cases, or the tactile array alone. ``y`` is always the merged multi-hot matrix, and
``predict`` returns the same layout for every method (the category block of the non-MMM methods is the
one-hot of the argmax), so that exact-match accuracy (``score``) compares alike; ``predict_proba`` has that
layout too (sigmoid per label, softmax over a one-hot task's block).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sklearn.utils.validation import check_is_fitted

from ._engine import HeadSpec, TorchPreset, _softmax
from ._multitask_net import MultitaskNet

__all__ = ["MultitaskClassifier"]


class MultitaskClassifier(TorchPreset):
    """Object description with the multitask methods of paper 000 (:class:`MultitaskNet`).

    Parameters
    ----------
    method : {"mmm", "hard", "soft", "cross_stitch", "separate"}
        Classification part, see :mod:`._multitask_net`.
    tasks : sequence of (name, n_labels) or (name, n_labels, kind), optional
        The blocks of the merged multi-hot ``y``, in column order; ``kind`` is ``"multilabel"`` (default)
        or ``"multiclass"`` (a one-hot block, e.g. the category). ``None``: one multi-label task over all
        columns.
    **kwargs
        Network parameters ``visual`` (``"small"`` or ``"efficientnet_lite0"``, used when ``X`` carries
        images), ``pretrained``, ``n_hidden``, ``dropout``, ``soft_penalty``, ``tactile_channels``,
        ``tactile_kernels``, ``tactile_strides``; training parameters of
        :class:`~hapticlearn.models.torch.TorchClassifier`.
    """

    network = MultitaskNet
    module_params = (
        "visual",
        "pretrained",
        "n_hidden",
        "dropout",
        "soft_penalty",
        "tactile_channels",
        "tactile_kernels",
        "tactile_strides",
    )
    defaults = {"max_epochs": 50, "batch_size": 4, "lr": 2e-5}

    def __init__(self, module=None, *, method="mmm", tasks=None, **kwargs):
        self.method = method
        self.tasks = tasks
        super().__init__(module, **kwargs)

    def _build_module(self, **overrides):
        sizes = [s for _, s, _ in self.tasks_]
        return self.module(
            self.input_shape_, sizes, method=self.method, **{**self.get_params_for("module"), **overrides}
        )

    def _check_X(self, X, *, reset: bool):
        X = super()._check_X(X, reset=reset)
        arrays = X if isinstance(X, dict) else {"tactile": X}
        if "tactile" not in arrays or set(arrays) - {"tactile", "image"}:
            raise ValueError(f"X needs the input 'tactile' and optionally 'image', got {sorted(arrays)}")
        for key, ndim in (("tactile", 3), ("image", 4)):
            if key in arrays and arrays[key].ndim != ndim:
                raise ValueError(f"X[{key!r}] must be a {ndim}-D array, got shape {arrays[key].shape}")
        return X

    # ------------------------------------------------------------------ targets
    def _task_specs(self, n_columns: int) -> list[tuple[str, int, str]]:
        if self.tasks is None:
            return [("labels", n_columns, "multilabel")]
        specs = []
        for task in self.tasks:
            name, size = task[0], int(task[1])
            kind = task[2] if len(task) > 2 else "multilabel"
            if kind not in ("multilabel", "multiclass"):
                raise ValueError(f"task {name!r}: kind must be 'multilabel' or 'multiclass', got {kind!r}")
            specs.append((str(name), size, kind))
        if sum(s for _, s, _ in specs) != n_columns:
            raise ValueError(f"tasks cover {sum(s for _, s, _ in specs)} columns but y has {n_columns}")
        return specs

    def _make_heads(self, y: np.ndarray) -> list[HeadSpec]:
        if y.ndim != 2:
            raise ValueError(f"y must be the merged multi-hot matrix (n_cases, n_labels), got shape {y.shape}")
        if not np.isin(y, (0, 1)).all():
            raise ValueError("y must hold only 0 and 1 (a merged multi-hot matrix)")
        self.tasks_ = self._task_specs(y.shape[1])
        if self.method == "mmm":
            return [HeadSpec("merged", "multilabel", y.shape[1], list(range(y.shape[1])))]
        return [HeadSpec(name, kind, size, list(range(size))) for name, size, kind in self.tasks_]

    def _encode_y(self, y: np.ndarray) -> np.ndarray:
        cols, start = [], 0
        for head in self.heads_:
            block = np.asarray(y[:, start : start + head.n_outputs])
            if head.kind == "multiclass":
                if not (block.sum(axis=1) == 1).all():
                    bad = int(np.flatnonzero(block.sum(axis=1) != 1)[0])
                    raise ValueError(f"task {head.name!r} is one-hot but case {bad} has {int(block[bad].sum())} ones")
                cols.append(block.argmax(axis=1).astype(np.float32)[:, None])
            else:
                cols.append(block.astype(np.float32))
            start += head.n_outputs
        return np.hstack(cols)

    # ------------------------------------------------------------------ predict (merged layout)
    def _proba_from_logits(self, logits: np.ndarray) -> np.ndarray:
        out = 1.0 / (1.0 + np.exp(-logits))
        for head, block in zip(self.heads_, self._head_slices()):
            if head.kind == "multiclass":
                out[:, block] = _softmax(logits[:, block])
        return out

    def _predict_from_logits(self, logits: np.ndarray) -> np.ndarray:
        pred = (logits > 0).astype(int)
        for head, block in zip(self.heads_, self._head_slices()):
            if head.kind == "multiclass":
                pred[:, block] = np.eye(head.n_outputs, dtype=int)[logits[:, block].argmax(axis=1)]
        return pred

    def task_slices(self) -> dict[str, slice]:
        """Column slice of every task in the merged layout."""
        check_is_fitted(self, "tasks_")
        out, start = {}, 0
        for name, size, _ in self.tasks_:
            out[name] = slice(start, start + size)
            start += size
        return out

    def get_config(self) -> dict[str, Any]:
        config = super().get_config()
        config["tasks"] = [list(t) for t in self.tasks_]
        return config
