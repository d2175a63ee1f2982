"""The haptic-image CNN of Gao et al. 2018 (paper 001, "Recognizing multi-modal haptic images with CNNs").

A haptic image is ``C x T``: ``C`` signals (PAC, PDC, TAC, TDC and four PCA electrodes in each of four
EPs: 32 rows) of ``T`` samples. The paper's Caffe model (its Figure 11):

* ``Convolution_1`` and ``Convolution_2`` with ``group = C`` so that the signals do not interact before
  the fully connected layer, each followed by average pooling (``Pooling_1``, ``Pooling_2``);
* ``Fc_0``: 64 units + ReLU, then dropout;
* heads ``Fc_hard`` (6), ``Fc_thermal`` (6), ``Fc_rough`` (4), ``Fc_texture`` (3), and ``Fc_object``
  (the category) computed from the *concatenated outputs of the four feature heads* (``Haptic_all``);
* five ``SoftmaxWithLoss`` losses, summed; SGD with momentum 0.9 and the ``inv`` policy
  (base_lr 0.01, gamma 1e-4, power 0.75), batch 1000, 600 iterations.

Deviation: the kernel sizes and filters per group are not in the text; we use 4 filters per signal of
width 5 and 2 more per filter of width 3 (so 4C and 8C maps), average pooling of 2, and dropout 0.5.
``Dropout_1..5`` are placed after ``Fc_0`` and on ``Haptic_all``. The defaults train with Adam so that the
tiny presets converge in few epochs; ``optimizer="sgd", lr=0.01, momentum=0.9, lr_policy="inv"`` is the
paper's schedule (:meth:`HapticImageCNNClassifier.paper_schedule`).
"""

from __future__ import annotations

import torch
from torch import nn

from ._engine import conv_out

__all__ = ["HapticImageCNN", "HAPTIC_IMAGE_HEADS"]

#: head names and sizes of paper 001, in the order of the target columns
HAPTIC_IMAGE_HEADS = (("hardness", 6), ("thermal_conductivity", 6), ("roughness", 4), ("texture", 3), ("category", 6))


class HapticImageCNN(nn.Module):
    """Grouped-convolution CNN over a ``C x T`` haptic image with the paper's head structure.

    With several heads and ``category_from_heads=True`` the last head reads the concatenated logits of the
    others (``Fc_object`` on ``Haptic_all``); with one head it reads ``Fc_0``.
    """

    def __init__(
        self,
        input_shape,
        n_outputs,
        *,
        filters=(4, 2),
        kernels=(5, 3),
        pool=2,
        n_hidden=64,
        dropout=0.5,
        category_from_heads=True,
    ):
        super().__init__()
        n_channels, n_times = input_shape
        c1 = n_channels * filters[0]
        c2 = c1 * filters[1]
        length = conv_out(conv_out(n_times, kernels[0]), pool, pool)
        length = conv_out(conv_out(length, kernels[1]), pool, pool)
        if length < 1:
            raise ValueError(f"haptic image of length {n_times} is too short for kernels {kernels} and pooling {pool}")
        self.features = nn.Sequential(
            nn.Conv1d(n_channels, c1, kernels[0], groups=n_channels),
            nn.AvgPool1d(pool),
            nn.Conv1d(c1, c2, kernels[1], groups=n_channels),
            nn.AvgPool1d(pool),
            nn.Flatten(),
            nn.Linear(c2 * length, n_hidden),
            nn.ReLU(),
            nn.Dropout(dropout),
        )
        n_outputs = tuple(n_outputs)
        self.category_from_heads = bool(category_from_heads and len(n_outputs) > 1)
        feature_heads = n_outputs[:-1] if self.category_from_heads else n_outputs
        self.heads = nn.ModuleList(nn.Linear(n_hidden, n) for n in feature_heads)
        if self.category_from_heads:
            self.haptic_all_dropout = nn.Dropout(dropout)
            self.category = nn.Linear(sum(feature_heads), n_outputs[-1])

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.features(x)
        outs = [head(h) for head in self.heads]
        if self.category_from_heads:
            haptic_all = torch.cat(outs, dim=1)
            outs.append(self.category(self.haptic_all_dropout(haptic_all)))
        return torch.cat(outs, dim=1)
