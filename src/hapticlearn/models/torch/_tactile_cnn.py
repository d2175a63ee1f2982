"""The tactile 1D CNN of Zhang et al. (paper 000, "Object Description Using Visual and Tactile Data").

Three ``Conv1d`` + ReLU layers over a ``C x T`` tactile matrix (32 x 150 for PHAC-2: PDC, PAC, TDC, TAC
and four PCA electrode signals in each of four EPs; 4 x 300 for VHAC: PDC and PAC of two NumaTac fingers)
produce the tactile feature vector ``d_t`` that the paper concatenates with the visual vector ``d_v``.

Deviation: the paper gives each layer's (in, out, kernel, stride) only in its Figure 1, which is not in
the text we have. We use (C, 64, 8, 2), (64, 64, 8, 2), (64, 32, 4, 2): ``d_t`` is 32 x 15 = 480 for
PHAC-2, about 1.5 : 1 against a 768-d visual vector as the paper asks (``d_v : d_t ~ 1.5 : 1``), and
32 x 34 = 1088 for VHAC. All three are parameters.
"""

from __future__ import annotations

import torch
from torch import nn

from ._engine import conv_out

__all__ = ["TactileCNN"]


class TactileCNN(nn.Module):
    """Feature extractor (``features``, output ``feature_dim``) plus one linear layer per head, concatenated.

    Parameters
    ----------
    input_shape : (int, int)
        ``(n_channels, n_timepoints)``.
    n_outputs : tuple of int
        Output units of each head; ``()`` builds the feature extractor alone (``forward`` returns ``d_t``).
    channels, kernels, strides : tuple of int
        Output channels, kernel sizes and strides of the three convolutions.
    dropout : float
        Dropout on ``d_t`` before the heads.
    """

    def __init__(
        self, input_shape, n_outputs=(), *, channels=(64, 64, 32), kernels=(8, 8, 4), strides=(2, 2, 2), dropout=0.0
    ):
        super().__init__()
        n_channels, n_times = input_shape
        layers: list[nn.Module] = []
        length, in_ch = n_times, n_channels
        for out_ch, k, s in zip(channels, kernels, strides):
            layers += [nn.Conv1d(in_ch, out_ch, k, stride=s), nn.ReLU()]
            length = conv_out(length, k, s)
            if length < 1:
                raise ValueError(
                    f"input of {n_times} time points is too short for kernels {kernels}, strides {strides}"
                )
            in_ch = out_ch
        layers.append(nn.Flatten())
        self.features = nn.Sequential(*layers)
        self.feature_dim = in_ch * length
        self.dropout = nn.Dropout(dropout)
        self.heads = nn.ModuleList(nn.Linear(self.feature_dim, n) for n in n_outputs)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        d_t = self.features(x)
        if not len(self.heads):
            return d_t
        d_t = self.dropout(d_t)
        return torch.cat([head(d_t) for head in self.heads], dim=1)
