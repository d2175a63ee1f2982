"""The channel groups of the NICO squeeze (paper 003) and the layer that picks one group for a network."""

from __future__ import annotations

import torch
from torch import nn

__all__ = ["NICO_CHANNEL_GROUPS", "ChannelSelect"]

#: channel indices of the three sensory sub-datasets of paper 003
NICO_CHANNEL_GROUPS = {"position": (0, 1), "current": (2, 3), "tactile": (4, 5, 6, 7)}


class ChannelSelect(nn.Module):
    """Keep the channels ``channels`` (a group name of :data:`NICO_CHANNEL_GROUPS`, indices, or None: all).

    ``n_selected`` is the number of channels it passes on.
    """

    def __init__(self, channels, n_channels: int):
        super().__init__()
        chosen = _resolve_channels(channels, n_channels)
        self.n_selected = len(chosen)
        self.identity = chosen == tuple(range(n_channels))
        self.register_buffer("index", torch.as_tensor(chosen, dtype=torch.long))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x if self.identity else x.index_select(1, self.index)


def _resolve_channels(channels, n_channels: int) -> tuple[int, ...]:
    if channels is None:
        return tuple(range(n_channels))
    if isinstance(channels, str):
        if channels not in NICO_CHANNEL_GROUPS:
            raise ValueError(f"channel group must be one of {sorted(NICO_CHANNEL_GROUPS)}, got {channels!r}")
        channels = NICO_CHANNEL_GROUPS[channels]
    channels = tuple(int(c) for c in channels)
    if not channels or max(channels) >= n_channels or min(channels) < 0:
        raise ValueError(f"channels {channels} out of range for an input with {n_channels} channels")
    return channels
