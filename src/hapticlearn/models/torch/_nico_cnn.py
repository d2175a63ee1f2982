"""The NICO CNN of Kerzel et al. 2019 (paper 003): one convolution of 160 filters of 7 x 4, dense 192, softmax.

The convolution runs over the (time x channel) plane of one squeeze (52 x 8, as Keras's 52 x 8 image). For the
per-channel-group models the kernel width is clipped to the group's channel count (2 for position and current),
where the paper tuned each group separately.
"""

from __future__ import annotations

import torch
from torch import nn

from ._engine import conv_out
from ._nico_channels import ChannelSelect

__all__ = ["NicoCNN"]


class NicoCNN(nn.Module):
    """Conv2d(1, n_filters, (kernel_time, kernel_channels)) over the (time x channel) plane, dense, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_filters=160, kernel_size=(7, 4), n_dense=192):
        super().__init__()
        n_channels, n_times = input_shape
        self.select = ChannelSelect(channels, n_channels)
        kt, kc = int(kernel_size[0]), min(int(kernel_size[1]), self.select.n_selected)
        out_t, out_c = conv_out(n_times, kt), conv_out(self.select.n_selected, kc)
        if out_t < 1:
            raise ValueError(f"{n_times} time steps is shorter than the kernel ({kt})")
        self.conv = nn.Conv2d(1, n_filters, (kt, kc))
        self.dense = nn.Linear(n_filters * out_t * out_c, n_dense)
        self.out = nn.Linear(n_dense, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.select(x).transpose(1, 2).unsqueeze(1)  # (n, 1, time, channel): Keras's 52 x 8 image
        h = torch.relu(self.conv(x)).flatten(1)
        return self.out(torch.relu(self.dense(h)))
