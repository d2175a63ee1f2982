"""Small deep fusion networks over modality feature vectors, with missing modalities (torch imported lazily).

The five schemes compared in the visuo-haptic literature (``000``, Table 5: LFM / MoF / Late / Mid):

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

Missing modality: a missing input is zeroed and flagged in a mask ``(batch, n_modalities)``. Late
and mixture-of-experts use only the available experts; low-rank fusion then sees only the appended
constant of that modality (its factor reduces to a bias); early and intermediate fusion see zeros
and the mask. :class:`DeepFusionClassifier` trains with *modality dropout* (each available modality
dropped with probability ``modality_dropout``, never all) so the networks learn to cope.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import cache
from types import SimpleNamespace

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin
from sklearn.utils.validation import check_is_fitted, check_random_state

__all__ = ["DeepFusionClassifier", "FUSION_KINDS", "make_fusion_module"]

FUSION_KINDS = ("early", "intermediate", "late", "lowrank", "moe")


def _import_torch():
    try:
        import torch
    except ImportError as err:  # pragma: no cover - torch is an optional extra
        raise ImportError("deep fusion needs torch: pip install 'hapticlearn[torch]'") from err
    return torch


@cache
def _modules() -> SimpleNamespace:
    """Define the torch modules on first use, so importing hapticlearn.fusion never needs torch."""
    torch = _import_torch()
    nn = torch.nn

    def mlp(d_in: int, hidden: int, d_out: int, dropout: float) -> nn.Module:
        return nn.Sequential(nn.Linear(d_in, hidden), nn.ReLU(), nn.Dropout(dropout), nn.Linear(hidden, d_out))

    def masked(xs, mask):
        return [x * mask[:, j : j + 1] for j, x in enumerate(xs)]

    class EarlyFusion(nn.Module):
        def __init__(self, input_dims, n_classes, hidden=64, dropout=0.1):
            super().__init__()
            self.net = mlp(sum(input_dims) + len(input_dims), hidden, n_classes, dropout)

        def forward(self, xs, mask):
            return self.net(torch.cat([*masked(xs, mask), mask], dim=1))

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
            self.head = nn.Sequential(
                nn.Dropout(dropout), nn.Linear(sum(self.embedding_dims) + len(input_dims), n_classes)
            )

        def forward(self, xs, mask):
            z = [enc(x) * mask[:, j : j + 1] for j, (enc, x) in enumerate(zip(self.encoders, xs))]
            return self.head(torch.cat([*z, mask], dim=1))

    class LateFusion(nn.Module):
        def __init__(self, input_dims, n_classes, hidden=64, dropout=0.1):
            super().__init__()
            self.experts = nn.ModuleList(mlp(d, hidden, n_classes, dropout) for d in input_dims)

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
            self.experts = nn.ModuleList(mlp(d, hidden, n_classes, dropout) for d in input_dims)
            self.gate = mlp(sum(input_dims) + len(input_dims), hidden, len(input_dims), dropout)

        def forward(self, xs, mask):
            logits = self.gate(torch.cat([*masked(xs, mask), mask], dim=1))
            logits = logits.masked_fill(mask <= 0, float("-inf"))
            log_gate = torch.log_softmax(logits, dim=1)  # over available experts only
            logp = torch.stack([torch.log_softmax(e(x), dim=1) for e, x in zip(self.experts, xs)], dim=1)
            log_gate = torch.nan_to_num(log_gate, nan=0.0, neginf=-1e4)
            return torch.logsumexp(log_gate[:, :, None] + logp, dim=1)

    return SimpleNamespace(
        early=EarlyFusion,
        intermediate=IntermediateFusion,
        late=LateFusion,
        lowrank=LowRankFusion,
        moe=MixtureOfExpertsFusion,
    )


def make_fusion_module(
    kind: str,
    input_dims: Sequence[int],
    n_classes: int,
    *,
    hidden: int = 64,
    dim_ratio: Sequence[float] | None = None,
    rank: int = 4,
    dropout: float = 0.1,
):
    """Build a fusion ``torch.nn.Module``; ``module(xs, mask)`` maps a list of ``(B, d_m)`` tensors and a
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
    cls = getattr(_modules(), kind)
    extra = {"dim_ratio": dim_ratio} if kind == "intermediate" else {"rank": rank} if kind == "lowrank" else {}
    return cls(list(input_dims), n_classes, hidden=hidden, dropout=dropout, **extra)


class DeepFusionClassifier(ClassifierMixin, BaseEstimator):
    """scikit-learn classifier around a fusion network of :func:`make_fusion_module`.

    ``fit(X, y)`` takes paired cases: ``X`` a dict ``{modality: (n_cases, d_m) array}`` where a
    NaN row means that case lacks the modality. Each modality is standardised with statistics of
    its available training rows. Training uses Adam, cross-entropy and modality dropout.

    Parameters
    ----------
    kind : {"early", "intermediate", "late", "lowrank", "moe"}, default="late"
    hidden, dim_ratio, rank, dropout : see :func:`make_fusion_module`
    max_epochs : int, default=200
    lr : float, default=1e-2
    batch_size : int, default=64
    weight_decay : float, default=1e-4
    modality_dropout : float, default=0.2
    random_state : int or None, default=None

    Attributes
    ----------
    modalities_ : list of str
    classes_ : ndarray
    module_ : torch.nn.Module
    """

    def __init__(
        self,
        *,
        kind="late",
        hidden=64,
        dim_ratio=None,
        rank=4,
        dropout=0.1,
        max_epochs=200,
        lr=1e-2,
        batch_size=64,
        weight_decay=1e-4,
        modality_dropout=0.2,
        random_state=None,
    ):
        self.kind = kind
        self.hidden = hidden
        self.dim_ratio = dim_ratio
        self.rank = rank
        self.dropout = dropout
        self.max_epochs = max_epochs
        self.lr = lr
        self.batch_size = batch_size
        self.weight_decay = weight_decay
        self.modality_dropout = modality_dropout
        self.random_state = random_state

    def _arrays(self, X: Mapping, names: Sequence[str], n: int | None = None):
        if not isinstance(X, Mapping):
            raise TypeError(f"X must be a dict {{modality: array}}, got {type(X).__name__}")
        arrays, masks = [], []
        for name, d in zip(names, self.n_features_):
            A = X.get(name)
            if A is None:
                if n is None:
                    n = next(len(v) for v in X.values() if v is not None)
                A = np.full((n, d), np.nan)
            A = np.asarray(A, dtype=float)
            if A.ndim != 2 or A.shape[1] != d:
                raise ValueError(f"modality {name!r} must have shape (n_cases, {d}), got {A.shape}")
            m = ~np.all(np.isnan(A), axis=1)
            A = np.where(m[:, None], (A - self.mean_[name]) / self.scale_[name], 0.0)
            if np.isnan(A).any():
                raise ValueError(f"modality {name!r} has NaN in a row that is not all NaN")
            arrays.append(A)
            masks.append(m)
        lengths = {len(a) for a in arrays}
        if len(lengths) > 1:
            raise ValueError("modalities have different numbers of cases")
        return arrays, np.column_stack(masks).astype(float)

    def fit(self, X, y):
        """Train the fusion network on paired cases (NaN rows = missing modality)."""
        torch = _import_torch()
        if not isinstance(X, Mapping):
            raise TypeError(f"X must be a dict {{modality: array}}, got {type(X).__name__}")
        y = np.asarray(y)
        names, dims, self.mean_, self.scale_ = [], [], {}, {}
        for name, A in X.items():
            if A is None:
                continue
            A = np.asarray(A, dtype=float)
            if A.ndim != 2 or len(A) != len(y):
                raise ValueError(f"modality {name!r} must have shape (n_cases={len(y)}, d), got {A.shape}")
            rows = A[~np.all(np.isnan(A), axis=1)]
            if not len(rows):
                continue
            names.append(name)
            dims.append(A.shape[1])
            self.mean_[name] = rows.mean(axis=0)
            self.scale_[name] = np.where(rows.std(axis=0) > 0, rows.std(axis=0), 1.0)
        if not names:
            raise ValueError("no modality has training data")
        self.modalities_, self.n_features_ = names, dims
        self.classes_, y_idx = np.unique(y, return_inverse=True)
        arrays, mask = self._arrays(X, names, len(y))
        rng = check_random_state(self.random_state)
        torch.manual_seed(rng.randint(2**31 - 1))
        self.module_ = make_fusion_module(
            self.kind,
            dims,
            len(self.classes_),
            hidden=self.hidden,
            dim_ratio=self.dim_ratio,
            rank=self.rank,
            dropout=self.dropout,
        )
        opt = torch.optim.Adam(self.module_.parameters(), lr=self.lr, weight_decay=self.weight_decay)
        xs = [torch.as_tensor(a, dtype=torch.float32) for a in arrays]
        target = torch.as_tensor(y_idx, dtype=torch.long)
        n = len(y)
        self.module_.train()
        for _ in range(self.max_epochs):
            order = rng.permutation(n)
            for start in range(0, n, self.batch_size):
                idx = order[start : start + self.batch_size]
                m = mask[idx].copy()
                if self.modality_dropout > 0 and m.shape[1] > 1:
                    drop = rng.random_sample(m.shape) < self.modality_dropout
                    drop[(m * ~drop).sum(axis=1) == 0] = False  # never drop every modality of a case
                    m = m * ~drop
                idx_t = torch.as_tensor(idx)
                logits = self.module_([x[idx_t] for x in xs], torch.as_tensor(m, dtype=torch.float32))
                loss = torch.nn.functional.cross_entropy(logits, target[idx_t])
                opt.zero_grad()
                loss.backward()
                opt.step()
        self.module_.eval()
        return self

    def modalities_used(self, X) -> np.ndarray:
        """Boolean mask ``(n_cases, n_modalities)``: which of ``modalities_`` each prediction uses."""
        check_is_fitted(self)
        return self._arrays(X, self.modalities_)[1].astype(bool)

    def predict_proba(self, X, return_modalities: bool = False):
        """Class probabilities per case; optionally the mask of modalities used."""
        torch = _import_torch()
        check_is_fitted(self)
        arrays, mask = self._arrays(X, self.modalities_)
        with torch.no_grad():
            logits = self.module_(
                [torch.as_tensor(a, dtype=torch.float32) for a in arrays], torch.as_tensor(mask, dtype=torch.float32)
            )
            proba = torch.softmax(logits, dim=1).numpy().astype(float)
        none = mask.sum(axis=1) == 0
        proba[none] = 1.0 / len(self.classes_)
        return (proba, mask.astype(bool)) if return_modalities else proba

    def predict(self, X) -> np.ndarray:
        """Most probable class per case."""
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]
