"""Small deep fusion networks over modality feature vectors, with missing modalities.

The five schemes compared in the visuo-haptic literature (``000``, Table 5: LFM / MoF / Late / Mid), each
``module(xs, mask)``: a list of ``(B, d_m)`` tensors and a ``(B, n_modalities)`` availability mask to
``(B, n_classes)`` logits.

* ``"early"``: data level; the (masked) inputs and the availability mask are concatenated and fed
  to one MLP.
* ``"intermediate"``: feature level; one encoder per modality, embeddings concatenated; the
  embedding sizes follow ``dim_ratio`` (``000`` finds ``d_v : d_t ≈ 1.5 : 1`` better than 1 : 4).
* ``"late"``: decision level; one classifier per modality, log-probabilities averaged over the
  modalities a case has.
* ``"lowrank"``: low-rank multimodal fusion (Liu et al. 2018): each embedding gets a constant 1
  appended and the outer product of all of them is contracted with rank-``rank`` factors.
* ``"moe"``: mixture of experts; one expert per modality and a gate on the inputs whose weights
  are renormalised over the available modalities.

Missing modality: a missing input is zeroed and flagged in the mask. Late and mixture-of-experts use only the
available experts; low-rank fusion then sees only the appended constant of that modality (its factor reduces
to a bias); early and intermediate fusion see zeros and the mask. :class:`DeepFusionNet`, the network of
:class:`hapticlearn.fusion.DeepFusionClassifier`, adds *modality dropout* in training (each available modality
dropped with probability ``modality_dropout``, never all) so the networks learn to cope.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import nn

__all__ = ["FUSION_KINDS", "DeepFusionNet", "make_fusion_module"]

FUSION_KINDS = ("early", "intermediate", "late", "lowrank", "moe")


def _mlp(d_in: int, hidden: int, d_out: int, dropout: float) -> nn.Module:
    return nn.Sequential(nn.Linear(d_in, hidden), nn.ReLU(), nn.Dropout(dropout), nn.Linear(hidden, d_out))


def _masked(xs: list[torch.Tensor], mask: torch.Tensor) -> list[torch.Tensor]:
    return [x * mask[:, j : j + 1] for j, x in enumerate(xs)]


class EarlyFusion(nn.Module):
    def __init__(self, input_dims, n_classes, hidden=64, dropout=0.1):
        super().__init__()
        self.net = _mlp(sum(input_dims) + len(input_dims), hidden, n_classes, dropout)

    def forward(self, xs, mask):
        return self.net(torch.cat([*_masked(xs, mask), mask], dim=1))


class IntermediateFusion(nn.Module):
    def __init__(self, input_dims, n_classes, hidden=64, dim_ratio=None, dropout=0.1):
        super().__init__()
        ratio = np.ones(len(input_dims)) if dim_ratio is None else np.asarray(dim_ratio, dtype=float)
        if len(ratio) != len(input_dims) or np.any(ratio <= 0):
            raise ValueError(f"dim_ratio needs one positive entry per modality, got {dim_ratio}")
        self.embedding_dims = [max(1, int(round(hidden * r / ratio.sum()))) for r in ratio]
        self.encoders = nn.ModuleList(
            nn.Sequential(nn.Linear(d, e), nn.ReLU()) for d, e in zip(input_dims, self.embedding_dims)
        )
        self.head = nn.Sequential(nn.Dropout(dropout), nn.Linear(sum(self.embedding_dims) + len(input_dims), n_classes))

    def forward(self, xs, mask):
        z = [enc(x) * mask[:, j : j + 1] for j, (enc, x) in enumerate(zip(self.encoders, xs))]
        return self.head(torch.cat([*z, mask], dim=1))


class LateFusion(nn.Module):
    def __init__(self, input_dims, n_classes, hidden=64, dropout=0.1):
        super().__init__()
        self.experts = nn.ModuleList(_mlp(d, hidden, n_classes, dropout) for d in input_dims)

    def forward(self, xs, mask):
        logp = torch.stack([torch.log_softmax(e(x), dim=1) for e, x in zip(self.experts, xs)], dim=1)
        w = mask / mask.sum(dim=1, keepdim=True).clamp(min=1.0)
        return (logp * w[:, :, None]).sum(dim=1)


class LowRankFusion(nn.Module):
    def __init__(self, input_dims, n_classes, hidden=64, rank=4, dropout=0.1):
        super().__init__()
        self.encoders = nn.ModuleList(nn.Sequential(nn.Linear(d, hidden), nn.ReLU()) for d in input_dims)
        self.factors = nn.ParameterList(
            nn.Parameter(torch.randn(rank, hidden + 1, hidden) * (hidden + 1) ** -0.5) for _ in input_dims
        )
        self.rank_weights = nn.Parameter(torch.full((1, rank), 1.0 / rank))
        self.bias = nn.Parameter(torch.zeros(hidden))
        self.head = nn.Sequential(nn.ReLU(), nn.Dropout(dropout), nn.Linear(hidden, n_classes))

    def forward(self, xs, mask):
        fused = None
        for j, (enc, factor, x) in enumerate(zip(self.encoders, self.factors, xs)):
            z = enc(x) * mask[:, j : j + 1]
            z1 = torch.cat([z, torch.ones_like(z[:, :1])], dim=1)  # (B, h+1)
            proj = torch.einsum("bi,rio->rbo", z1, factor)  # (rank, B, h)
            fused = proj if fused is None else fused * proj
        out = torch.einsum("r,rbo->bo", self.rank_weights[0], fused) + self.bias
        return self.head(out)


class MixtureOfExpertsFusion(nn.Module):
    def __init__(self, input_dims, n_classes, hidden=64, dropout=0.1):
        super().__init__()
        self.experts = nn.ModuleList(_mlp(d, hidden, n_classes, dropout) for d in input_dims)
        self.gate = _mlp(sum(input_dims) + len(input_dims), hidden, len(input_dims), dropout)

    def forward(self, xs, mask):
        logits = self.gate(torch.cat([*_masked(xs, mask), mask], dim=1))
        logits = logits.masked_fill(mask <= 0, float("-inf"))
        log_gate = torch.log_softmax(logits, dim=1)  # over available experts only
        logp = torch.stack([torch.log_softmax(e(x), dim=1) for e, x in zip(self.experts, xs)], dim=1)
        log_gate = torch.nan_to_num(log_gate, nan=0.0, neginf=-1e4)
        return torch.logsumexp(log_gate[:, :, None] + logp, dim=1)


_NETWORKS = {
    "early": EarlyFusion,
    "intermediate": IntermediateFusion,
    "late": LateFusion,
    "lowrank": LowRankFusion,
    "moe": MixtureOfExpertsFusion,
}


def make_fusion_module(
    kind: str,
    input_dims: Sequence[int],
    n_classes: int,
    *,
    hidden: int = 64,
    dim_ratio: Sequence[float] | None = None,
    rank: int = 4,
    dropout: float = 0.1,
) -> nn.Module:
    """Build a fusion network; ``module(xs, mask)`` maps a list of ``(B, d_m)`` tensors and a
    ``(B, n_modalities)`` availability mask to ``(B, n_classes)`` logits.

    Parameters
    ----------
    kind : {"early", "intermediate", "late", "lowrank", "moe"}
    input_dims : sequence of int
        Feature count of each modality.
    n_classes : int
    hidden : int, default=64
        Hidden width; for ``"intermediate"`` the total embedding size, split by ``dim_ratio``.
    dim_ratio : sequence of float, optional
        ``"intermediate"`` only: relative embedding sizes, e.g. ``(1.5, 1)`` for ``d_v : d_t = 1.5 : 1``.
    rank : int, default=4
        ``"lowrank"`` only.
    dropout : float, default=0.1
    """
    if kind not in FUSION_KINDS:
        raise ValueError(f"Invalid value for the 'kind' parameter. Allowed values are {FUSION_KINDS}, got {kind!r}")
    if dim_ratio is not None and kind != "intermediate":
        raise ValueError(f"dim_ratio applies to kind='intermediate' only, not {kind!r}")
    extra = {"dim_ratio": dim_ratio} if kind == "intermediate" else {"rank": rank} if kind == "lowrank" else {}
    return _NETWORKS[kind](list(input_dims), n_classes, hidden=hidden, dropout=dropout, **extra)


class DeepFusionNet(nn.Module):
    """A fusion network of :func:`make_fusion_module` over named modalities, with modality dropout in training.

    ``input_shape`` maps every modality to its case shape ``(d_m,)`` and ``"mask"`` to ``(n_modalities,)``;
    ``forward(mask, **modalities)`` takes the (standardised, zero-filled) modalities by name.
    """

    def __init__(
        self,
        input_shape,
        n_outputs,
        *,
        kind="late",
        hidden=64,
        dim_ratio=None,
        rank=4,
        dropout=0.1,
        modality_dropout=0.2,
    ):
        super().__init__()
        self.modalities = [name for name in input_shape if name != "mask"]
        dims = [int(input_shape[name][0]) for name in self.modalities]
        (n_classes,) = n_outputs
        self.fusion = make_fusion_module(
            kind, dims, n_classes, hidden=hidden, dim_ratio=dim_ratio, rank=rank, dropout=dropout
        )
        self.modality_dropout = float(modality_dropout)

    def forward(self, mask: torch.Tensor, **modalities: torch.Tensor) -> torch.Tensor:
        if self.training and self.modality_dropout > 0 and mask.shape[1] > 1:
            drop = (torch.rand_like(mask) < self.modality_dropout) & (mask > 0)
            drop[(mask * ~drop).sum(dim=1) == 0] = False  # never drop every modality of a case
            mask = mask * ~drop
        return self.fusion([modalities[name] for name in self.modalities], mask)
