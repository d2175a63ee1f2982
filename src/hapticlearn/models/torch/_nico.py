"""The NICO haptic models of Kerzel et al. 2019 (paper 003, "Neuro-robotic haptic object classification").

Input: one squeeze of the NICO hand, 52 time steps x 8 channels (index-finger position, thumb position,
index-finger current, thumb current, tactile x, y, z force and the Euclidean norm of the force), every
channel scaled to [-1, 1]. 16 objects. Architectures after the paper's Hyperopt search (its Figure 5):

* CNN: one convolution of 160 filters of 7 x 4 (time x channel) over the 52 x 8 input, flatten, dense 192
  + ReLU, 16-way softmax; batch 36. Accuracy 0.666 +- 0.029 (10-fold CV).
* LSTM: 52 units, dropout 0.5, 16-way softmax; batch 28. Accuracy 0.598 +- 0.058.
* MLP on the *last* time step only: dense 644 + ReLU, dropout 0.62, dense 358 + ReLU, dropout 0.017,
  16-way softmax; batch 76. Accuracy 0.534 +- 0.021.
* Channel-group variants (the CNN on one group): position 0.253 +- 0.022, current 0.525 +- 0.038,
  tactile 0.476 +- 0.022.

All are trained with Adadelta (the paper does not tune the learning rate; Keras's Adadelta, lr 1.0) on
categorical cross-entropy with early stopping (patience 50 on validation accuracy in the paper; we stop on
validation loss). Deviations: the per-group CNNs keep 160 x 7 x 4 filters, the kernel width is clipped to the
group's channel count (2 for position and current) where the paper tuned each group separately; torch's
Adadelta uses rho 0.9 where Keras uses 0.95.
"""

from __future__ import annotations

import torch
from torch import nn

from ._engine import BaseTorchClassifier, conv_out

__all__ = [
    "NICO_CHANNEL_GROUPS",
    "NicoCNN",
    "NicoLSTM",
    "NicoMLP",
    "NicoCNNClassifier",
    "NicoLSTMClassifier",
    "NicoMLPClassifier",
]

#: channel indices of the three sensory sub-datasets of paper 003
NICO_CHANNEL_GROUPS = {"position": (0, 1), "current": (2, 3), "tactile": (4, 5, 6, 7)}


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


class _ChannelSelect(nn.Module):
    def __init__(self, channels: tuple[int, ...], n_channels: int):
        super().__init__()
        self.identity = channels == tuple(range(n_channels))
        self.register_buffer("index", torch.as_tensor(channels, dtype=torch.long))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x if self.identity else x.index_select(1, self.index)


class NicoCNN(nn.Module):
    """Conv2d(1, n_filters, (kernel_time, kernel_channels)) over the (time x channel) plane, dense, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_filters=160, kernel_size=(7, 4), n_dense=192):
        super().__init__()
        n_channels, n_times = input_shape
        chosen = _resolve_channels(channels, n_channels)
        self.select = _ChannelSelect(chosen, n_channels)
        kt, kc = int(kernel_size[0]), min(int(kernel_size[1]), len(chosen))
        out_t, out_c = conv_out(n_times, kt), conv_out(len(chosen), kc)
        if out_t < 1:
            raise ValueError(f"{n_times} time steps is shorter than the kernel ({kt})")
        self.conv = nn.Conv2d(1, n_filters, (kt, kc))
        self.dense = nn.Linear(n_filters * out_t * out_c, n_dense)
        self.out = nn.Linear(n_dense, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.select(x).transpose(1, 2).unsqueeze(1)  # (n, 1, time, channel): Keras's 52 x 8 image
        h = torch.relu(self.conv(x)).flatten(1)
        return self.out(torch.relu(self.dense(h)))


class NicoLSTM(nn.Module):
    """LSTM over the time steps, dropout on its last output, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_units=52, dropout=0.5):
        super().__init__()
        n_channels, _ = input_shape
        chosen = _resolve_channels(channels, n_channels)
        self.select = _ChannelSelect(chosen, n_channels)
        self.lstm = nn.LSTM(len(chosen), n_units, batch_first=True)
        self.dropout = nn.Dropout(dropout)
        self.out = nn.Linear(n_units, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        seq, _ = self.lstm(self.select(x).transpose(1, 2))
        return self.out(self.dropout(seq[:, -1]))


class NicoMLP(nn.Module):
    """Two dense + ReLU + dropout pairs on the last time step, softmax."""

    def __init__(self, input_shape, n_outputs, *, channels=None, n_units=(644, 358), dropout=(0.62, 0.017)):
        super().__init__()
        n_channels, _ = input_shape
        chosen = _resolve_channels(channels, n_channels)
        self.select = _ChannelSelect(chosen, n_channels)
        layers: list[nn.Module] = []
        width = len(chosen)
        for units, rate in zip(n_units, dropout):
            layers += [nn.Linear(width, units), nn.ReLU(), nn.Dropout(rate)]
            width = units
        self.body = nn.Sequential(*layers)
        self.out = nn.Linear(width, sum(n_outputs))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.out(self.body(self.select(x)[:, :, -1]))


class NicoCNNClassifier(BaseTorchClassifier):
    """The NICO CNN of paper 003 (160 filters of 7 x 4, dense 192).

    Parameters
    ----------
    channels : {None, "position", "current", "tactile"} or sequence of int
        Channel group (the per-channel-group models) or explicit indices; ``None`` uses all 8.
    n_filters, kernel_size, n_dense
        Architecture, see :class:`NicoCNN`.
    """

    def __init__(
        self,
        *,
        channels=None,
        n_filters=160,
        kernel_size=(7, 4),
        n_dense=192,
        max_epochs=200,
        batch_size=36,
        optimizer="adadelta",
        lr=1.0,
        momentum=0.0,
        lr_policy=None,
        lr_gamma=1e-4,
        lr_power=0.75,
        weight_decay=0.0,
        patience=50,
        validation_fraction=1 / 9,
        scale_input=False,
        classes=None,
        device="auto",
        checkpoint_dir=None,
        random_state=None,
        verbose=0,
    ):
        self._store_params(locals())

    def _build_module(self, input_shape, n_outputs):
        return NicoCNN(
            input_shape,
            n_outputs,
            channels=self.channels,
            n_filters=self.n_filters,
            kernel_size=tuple(self.kernel_size),
            n_dense=self.n_dense,
        )


class NicoLSTMClassifier(BaseTorchClassifier):
    """The NICO LSTM of paper 003 (52 units, dropout 0.5)."""

    def __init__(
        self,
        *,
        channels=None,
        n_units=52,
        dropout=0.5,
        max_epochs=200,
        batch_size=28,
        optimizer="adadelta",
        lr=1.0,
        momentum=0.0,
        lr_policy=None,
        lr_gamma=1e-4,
        lr_power=0.75,
        weight_decay=0.0,
        patience=50,
        validation_fraction=1 / 9,
        scale_input=False,
        classes=None,
        device="auto",
        checkpoint_dir=None,
        random_state=None,
        verbose=0,
    ):
        self._store_params(locals())

    def _build_module(self, input_shape, n_outputs):
        return NicoLSTM(input_shape, n_outputs, channels=self.channels, n_units=self.n_units, dropout=self.dropout)


class NicoMLPClassifier(BaseTorchClassifier):
    """The NICO MLP of paper 003 on the last time step (644 and 358 units, dropout 0.62 and 0.017)."""

    def __init__(
        self,
        *,
        channels=None,
        n_units=(644, 358),
        dropout=(0.62, 0.017),
        max_epochs=200,
        batch_size=76,
        optimizer="adadelta",
        lr=1.0,
        momentum=0.0,
        lr_policy=None,
        lr_gamma=1e-4,
        lr_power=0.75,
        weight_decay=0.0,
        patience=50,
        validation_fraction=1 / 9,
        scale_input=False,
        classes=None,
        device="auto",
        checkpoint_dir=None,
        random_state=None,
        verbose=0,
    ):
        self._store_params(locals())

    def _build_module(self, input_shape, n_outputs):
        return NicoMLP(
            input_shape, n_outputs, channels=self.channels, n_units=tuple(self.n_units), dropout=tuple(self.dropout)
        )
