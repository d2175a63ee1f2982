"""The multitask heads of Zhang et al. (paper 000): object description from fused visual-tactile features.

Every method shares the same fused feature extractor so that the comparison is fair: the tactile 1D CNN
(:mod:`._tactile_cnn`, ``d_t``) and, when images are given, a visual branch (:mod:`._visual`, ``d_v``),
concatenated to ``d_f = [d_v; d_t]`` (Eq. 1). The classification part differs (section IV.C.2):

* ``"mmm"`` multitask-multilabel: one merged multi-hot vector over colour, shape, material attributes and
  the category one-hot (Eq. 2), binary cross-entropy with logits (Eq. 3), labels where the logit > 0 (Eq. 4);
* ``"hard"`` hard parameter sharing: one shared FC layer, one output layer per task;
* ``"soft"`` soft parameter sharing: one FC tower per task, an L2 penalty between the towers' weights;
* ``"cross_stitch"``: one FC tower per task mixed by a learned cross-stitch unit (Misra et al. 2016);
* ``"separate"``: one complete network (extractor and tower) per task, trained side by side.

The non-MMM methods use the multi-label loss for colour, shape and material and softmax cross-entropy for
the category (Eq. 7, 8). Every FC output is batch-normalised (Eq. 9, eps 1e-5) with 20 % dropout; Adam with
learning rate 2e-5, batch size 4 and 250 epochs are the paper's settings (our default ``max_epochs`` is
smaller, with early stopping).

Deviations: the FC width is not given in the text (we use 256); the paper's Table 6 parameter counts are
not in the text either, so we report ours (:meth:`MultitaskClassifier.count_parameters`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch
from sklearn.utils.validation import check_is_fitted
from torch import nn

from ._engine import BaseTorchClassifier, HeadSpec
from ._tactile_cnn import TactileCNN
from ._visual import make_visual_backbone

__all__ = ["MULTITASK_METHODS", "FusedExtractor", "MultitaskNet", "MultitaskClassifier"]

MULTITASK_METHODS = ("mmm", "hard", "soft", "cross_stitch", "separate")


class FusedExtractor(nn.Module):
    """Tactile 1D CNN features, concatenated with visual features when an image branch is configured."""

    def __init__(self, tactile_shape, image_shape=None, *, visual="small", pretrained=True, tactile_kwargs=None):
        super().__init__()
        self.tactile = TactileCNN(tactile_shape, (), **(tactile_kwargs or {}))
        self.visual = None
        dim = self.tactile.feature_dim
        if image_shape is not None:
            self.visual = make_visual_backbone(visual, pretrained=pretrained, in_channels=image_shape[0])
            dim += self.visual.feature_dim
        self.feature_dim = dim

    def forward(self, tactile: torch.Tensor, image: torch.Tensor | None = None) -> torch.Tensor:
        d_t = self.tactile(tactile)
        if self.visual is None:
            return d_t
        if image is None:
            raise ValueError("this network was built with a visual branch; pass the images too")
        return torch.cat([self.visual(image), d_t], dim=1)


def _fc(n_in: int, n_out: int, dropout: float) -> nn.Sequential:
    return nn.Sequential(nn.Linear(n_in, n_out), nn.BatchNorm1d(n_out, eps=1e-5), nn.ReLU(), nn.Dropout(dropout))


class _CrossStitch(nn.Module):
    """``h'_k = sum_j alpha_kj h_j`` over the task towers; alpha starts near the identity."""

    def __init__(self, n_tasks: int, self_weight: float = 0.9):
        super().__init__()
        off = (1 - self_weight) / max(n_tasks - 1, 1)
        alpha = torch.full((n_tasks, n_tasks), off)
        alpha.fill_diagonal_(self_weight if n_tasks > 1 else 1.0)
        self.alpha = nn.Parameter(alpha)

    def forward(self, hs: list[torch.Tensor]) -> list[torch.Tensor]:
        stacked = torch.stack(hs, dim=0)  # (tasks, n, width)
        mixed = torch.einsum("kj,jnw->knw", self.alpha, stacked)
        return list(mixed.unbind(0))


class MultitaskNet(nn.Module):
    """Fused extractor plus the classification part of ``method`` (see the module docstring).

    ``forward`` returns the concatenated logits of the tasks, ``(n_cases, sum(task_sizes))``.
    """

    def __init__(
        self,
        tactile_shape,
        task_sizes,
        *,
        method="mmm",
        image_shape=None,
        visual="small",
        pretrained=True,
        n_hidden=256,
        dropout=0.2,
        soft_penalty=1e-3,
        tactile_kwargs=None,
    ):
        super().__init__()
        if method not in MULTITASK_METHODS:
            raise ValueError(f"method must be one of {MULTITASK_METHODS}, got {method!r}")
        self.method = method
        self.task_sizes = tuple(int(s) for s in task_sizes)
        self.soft_penalty = float(soft_penalty)

        def extractor():
            return FusedExtractor(
                tactile_shape, image_shape, visual=visual, pretrained=pretrained, tactile_kwargs=tactile_kwargs
            )

        n_tasks = len(self.task_sizes)
        if method == "separate":
            self.extractors = nn.ModuleList(extractor() for _ in range(n_tasks))
            d_f = self.extractors[0].feature_dim
        else:
            self.extractor = extractor()
            d_f = self.extractor.feature_dim
        if method == "mmm":
            self.shared = _fc(d_f, n_hidden, dropout)
            self.out = nn.Linear(n_hidden, sum(self.task_sizes))
        elif method == "hard":
            self.shared = _fc(d_f, n_hidden, dropout)
            self.outs = nn.ModuleList(nn.Linear(n_hidden, s) for s in self.task_sizes)
        elif method == "cross_stitch":
            self.towers = nn.ModuleList(
                nn.Sequential(nn.Linear(d_f, n_hidden), nn.BatchNorm1d(n_hidden, eps=1e-5), nn.ReLU())
                for _ in self.task_sizes
            )
            self.stitch = _CrossStitch(n_tasks)
            self.dropout = nn.Dropout(dropout)
            self.outs = nn.ModuleList(nn.Linear(n_hidden, s) for s in self.task_sizes)
        else:  # soft, separate
            self.towers = nn.ModuleList(_fc(d_f, n_hidden, dropout) for _ in self.task_sizes)
            self.outs = nn.ModuleList(nn.Linear(n_hidden, s) for s in self.task_sizes)

    def forward(self, tactile: torch.Tensor, image: torch.Tensor | None = None) -> torch.Tensor:
        if self.method == "separate":
            outs = [out(tower(ex(tactile, image))) for ex, tower, out in zip(self.extractors, self.towers, self.outs)]
            return torch.cat(outs, dim=1)
        d_f = self.extractor(tactile, image)
        if self.method == "mmm":
            return self.out(self.shared(d_f))
        if self.method == "hard":
            h = self.shared(d_f)
            return torch.cat([out(h) for out in self.outs], dim=1)
        if self.method == "cross_stitch":
            hs = self.stitch([tower(d_f) for tower in self.towers])
            return torch.cat([out(self.dropout(h)) for out, h in zip(self.outs, hs)], dim=1)
        return torch.cat([out(tower(d_f)) for tower, out in zip(self.towers, self.outs)], dim=1)

    def penalty(self) -> torch.Tensor:
        """Soft sharing: ``soft_penalty * sum_{k<j} ||W_k - W_j||^2`` over the towers' first layers; else 0."""
        if self.method != "soft" or len(self.towers) < 2:
            return torch.zeros((), device=next(self.parameters()).device)
        weights = [tower[0].weight for tower in self.towers]
        total = weights[0].new_zeros(())
        for k in range(len(weights)):
            for j in range(k + 1, len(weights)):
                total = total + (weights[k] - weights[j]).pow(2).sum()
        return self.soft_penalty * total


class MultitaskClassifier(BaseTorchClassifier):
    """Object description with the multitask methods of paper 000, as an estimator.

    Parameters
    ----------
    method : {"mmm", "hard", "soft", "cross_stitch", "separate"}
        Classification part, see the module docstring.
    tasks : sequence of (name, n_labels) or (name, n_labels, kind), optional
        The blocks of the merged multi-hot ``y``, in column order; ``kind`` is ``"multilabel"`` (default)
        or ``"multiclass"`` (a one-hot block, e.g. the category). ``None``: one multi-label task over all
        columns.
    visual : {"small", "efficientnet_lite0"}
        Visual branch used when ``X`` carries images.
    pretrained : bool
        Load ImageNet weights into EfficientNet-Lite0.
    n_hidden, dropout, soft_penalty
        FC width, dropout after each FC layer, L2 weight of soft sharing.
    tactile_channels, tactile_kernels, tactile_strides
        The tactile 1D CNN (:class:`~hapticlearn.models.torch.TactileCNN`).

    Notes
    -----
    ``X`` is the tactile array ``(n_cases, n_channels, n_timepoints)`` or a dict
    ``{"tactile": array, "image": (n_cases, 3, height, width)}`` of paired cases. ``y`` is always the merged
    multi-hot matrix, and ``predict`` returns the same layout for every method (the category block of the
    non-MMM methods is the one-hot of the argmax), so that exact-match accuracy (``score``) compares alike;
    ``predict_proba`` has that layout too (sigmoid per label, softmax over a one-hot task's block).
    Dict inputs work in ``fit``/``predict`` and in a ``Pipeline``; scikit-learn's ``cross_validate`` needs
    array ``X``, so split dict inputs by index yourself.
    """

    def __init__(
        self,
        *,
        method="mmm",
        tasks=None,
        visual="small",
        pretrained=True,
        n_hidden=256,
        dropout=0.2,
        soft_penalty=1e-3,
        tactile_channels=(64, 64, 32),
        tactile_kernels=(8, 8, 4),
        tactile_strides=(2, 2, 2),
        max_epochs=50,
        batch_size=4,
        optimizer="adam",
        lr=2e-5,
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
    ):
        self._store_params(locals())

    # ------------------------------------------------------------------ dict inputs
    @staticmethod
    def _n_cases(X) -> int:
        return len(X["tactile"]) if isinstance(X, dict) else len(X)

    @staticmethod
    def _index(X, idx):
        return {k: v[idx] for k, v in X.items()} if isinstance(X, dict) else X[idx]

    @staticmethod
    def _tactile(X):
        return X["tactile"] if isinstance(X, dict) else X

    @staticmethod
    def _case_shape(X):
        if isinstance(X, dict):
            return {k: tuple(int(s) for s in v.shape[1:]) for k, v in X.items()}
        return tuple(int(s) for s in X.shape[1:])

    def _check_X(self, X, *, reset: bool):
        if not isinstance(X, dict):
            return BaseTorchClassifier._check_X(self, X, reset=reset)
        unknown = set(X) - {"tactile", "image"}
        if "tactile" not in X or unknown:
            raise ValueError(f"dict X needs the key 'tactile' and optionally 'image', got {sorted(X)}")
        out = {}
        for key, ndim in (("tactile", 3), ("image", 4)):
            if key not in X:
                continue
            arr = np.asarray(X[key])
            if arr.ndim != ndim or not np.issubdtype(arr.dtype, np.number):
                raise ValueError(
                    f"X[{key!r}] must be a numeric {ndim}-D array, got shape {arr.shape}, dtype {arr.dtype}"
                )
            if not np.isfinite(arr).all():
                raise ValueError(f"X[{key!r}] has NaN or infinite values")
            out[key] = arr.astype(np.float32, copy=False)
        if "image" in out and len(out["image"]) != len(out["tactile"]):
            raise ValueError(f"{len(out['tactile'])} tactile cases but {len(out['image'])} images")
        if not reset and self._case_shape(out) != self.input_shape_:
            raise ValueError(f"X has case shapes {self._case_shape(out)}, fitted on {self.input_shape_}")
        return out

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

    def _build_module(self, input_shape, n_outputs):
        shapes = input_shape if isinstance(input_shape, dict) else {"tactile": input_shape}
        return MultitaskNet(
            shapes["tactile"],
            [s for _, s, _ in self.tasks_],
            method=self.method,
            image_shape=shapes.get("image"),
            visual=self.visual,
            pretrained=self.pretrained,
            n_hidden=self.n_hidden,
            dropout=self.dropout,
            soft_penalty=self.soft_penalty,
            tactile_kwargs={
                "channels": tuple(self.tactile_channels),
                "kernels": tuple(self.tactile_kernels),
                "strides": tuple(self.tactile_strides),
            },
        )

    # ------------------------------------------------------------------ predict (merged layout)
    def _proba_from_logits(self, logits: np.ndarray) -> np.ndarray:
        out = 1.0 / (1.0 + np.exp(-logits))
        start = 0
        for head in self.heads_:
            if head.kind == "multiclass":
                z = logits[:, start : start + head.n_outputs]
                z = np.exp(z - z.max(axis=1, keepdims=True))
                out[:, start : start + head.n_outputs] = z / z.sum(axis=1, keepdims=True)
            start += head.n_outputs
        return out

    def _predict_from_logits(self, logits: np.ndarray) -> np.ndarray:
        pred = (logits > 0).astype(int)
        start = 0
        for head in self.heads_:
            if head.kind == "multiclass":
                block = np.zeros((len(logits), head.n_outputs), dtype=int)
                block[np.arange(len(logits)), logits[:, start : start + head.n_outputs].argmax(axis=1)] = 1
                pred[:, start : start + head.n_outputs] = block
            start += head.n_outputs
        return pred

    def task_slices(self) -> dict[str, slice]:
        """Column slice of every task in the merged layout."""
        check_is_fitted(self, "module_")
        out, start = {}, 0
        for name, size, _ in self.tasks_:
            out[name] = slice(start, start + size)
            start += size
        return out

    def get_config(self) -> dict[str, Any]:
        config = super().get_config()
        config["tasks"] = [list(t) for t in self.tasks_]
        return config
