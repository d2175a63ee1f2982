"""The NICO LSTM of Kerzel et al. 2019 (paper 003): 52 units over the 52 time steps, dropout 0.5, softmax."""

from __future__ import annotations

import torch
from torch import nn

from ._nico_channels import ChannelSelect

__all__ = ["NicoLSTM"]


class NicoLSTM(nn.Module):
    """LSTM over the time steps, dropout on its last output, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_units=52, dropout=0.5):
        super().__init__()
        n_channels, _ = input_shape
        self.select = ChannelSelect(channels, n_channels)
        self.lstm = nn.LSTM(self.select.n_selected, n_units, batch_first=True)
        self.dropout = nn.Dropout(dropout)
        self.out = nn.Linear(n_units, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        seq, _ = self.lstm(self.select(x).transpose(1, 2))
        return self.out(self.dropout(seq[:, -1]))
