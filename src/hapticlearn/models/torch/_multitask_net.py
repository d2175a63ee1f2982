"""The multitask heads of Zhang et al. (paper 000): object description from fused visual-tactile features.

Every method shares the same fused feature extractor so that the comparison is fair: the tactile 1D CNN
(:mod:`._tactile_cnn`, ``d_t``) and, when images are given, a visual branch (:mod:`._visual_net`, ``d_v``),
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
not in the text either, so we report ours (``count_parameters``).
"""

from __future__ import annotations

import torch
from torch import nn

from ._tactile_cnn import TactileCNN
from ._visual_net import make_visual_backbone

__all__ = ["MULTITASK_METHODS", "FusedExtractor", "MultitaskNet"]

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

    ``input_shape`` is the tactile case shape ``(C, T)`` or ``{"tactile": (C, T), "image": (3, H, W)}``;
    ``n_outputs`` the size of every task. ``forward`` returns the concatenated logits of the tasks,
    ``(n_cases, sum(n_outputs))``.
    """

    def __init__(
        self,
        input_shape,
        n_outputs,
        *,
        method="mmm",
        visual="small",
        pretrained=True,
        n_hidden=256,
        dropout=0.2,
        soft_penalty=1e-3,
        tactile_channels=(64, 64, 32),
        tactile_kernels=(8, 8, 4),
        tactile_strides=(2, 2, 2),
    ):
        super().__init__()
        shapes = input_shape if isinstance(input_shape, dict) else {"tactile": input_shape}
        tactile_kwargs = {"channels": tactile_channels, "kernels": tactile_kernels, "strides": tactile_strides}
        if method not in MULTITASK_METHODS:
            raise ValueError(f"method must be one of {MULTITASK_METHODS}, got {method!r}")
        self.method = method
        self.task_sizes = tuple(int(s) for s in n_outputs)
        self.soft_penalty = float(soft_penalty)

        def extractor():
            return FusedExtractor(
                shapes["tactile"],
                shapes.get("image"),
                visual=visual,
                pretrained=pretrained,
                tactile_kwargs=tactile_kwargs,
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
