"""A small image CNN trained from scratch (for tests and tiny data): conv 3x3 16 / 32 / 64 with ReLU, 2x2 max
pooling after the first two, global average pooling, 64-d features."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["SmallVisualCNN"]


class SmallVisualCNN(nn.Module):
    """A small image CNN trained from scratch; ``feature_dim`` is the last width."""

    def __init__(self, in_channels: int = 3, widths=(16, 32, 64)):
        super().__init__()
        layers: list[nn.Module] = []
        c = in_channels
        for i, w in enumerate(widths):
            layers += [nn.Conv2d(c, w, 3, padding=1), nn.ReLU()]
            if i < len(widths) - 1:
                layers.append(nn.MaxPool2d(2))
            c = w
        self.body = nn.Sequential(*layers)
        self.feature_dim = c

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.body(x).mean(dim=(2, 3))
