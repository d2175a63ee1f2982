"""The NICO MLP of Kerzel et al. 2019 (paper 003) on the *last* time step: dense 644 and 358 with ReLU and
dropout 0.62 and 0.017, softmax."""

from __future__ import annotations

import torch
from torch import nn

from ._nico_channels import ChannelSelect

__all__ = ["NicoMLP"]


class NicoMLP(nn.Module):
    """Two dense + ReLU + dropout pairs on the last time step, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_units=(644, 358), dropout=(0.62, 0.017)):
        super().__init__()
        n_channels, _ = input_shape
        self.select = ChannelSelect(channels, n_channels)
        layers: list[nn.Module] = []
        width = self.select.n_selected
        for units, rate in zip(n_units, dropout):
            layers += [nn.Linear(width, units), nn.ReLU(), nn.Dropout(rate)]
            width = units
        self.body = nn.Sequential(*layers)
        self.out = nn.Linear(width, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(self.select(x)[:, :, -1]))
