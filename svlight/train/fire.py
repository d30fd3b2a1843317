"""SqueezeNet Fire modules with ELU and batch norm, and the Fire encoders of Garon et al. 2019.

Naming: the paper's "fire-x-y" "reduces the number of channels to x before expanding to y", so
``x`` is the squeeze width (1×1 convs) and ``y`` the module's *total* output width: as in SqueezeNet
the expand stage is ``y/2`` 1×1 filters concatenated with ``y/2`` 3×3 filters. ``Fire(in_ch, 512,
1024)`` is fire-512-1024.

Each Fire module is followed by a 2×2/stride-2 max pool (floor). That is the only downsampling that
gives the paper's flattened sizes from the DenseNet trunk's maps: global 16×21 -> 8×10 -> 4×5, and
256×4×5 = 5120; local 9×9 -> 4×4 -> 2×2, and 128×2×2 = 512.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn


class Fire(nn.Module):
    """fire-``squeeze``-``expand``: 1×1 squeeze, ELU, [1×1 ‖ 3×3] expand, ELU, then batch norm."""

    def __init__(self, in_ch: int, squeeze: int, expand: int) -> None:
        super().__init__()
        if expand % 2:
            raise ValueError(f"expand must be even (split between 1×1 and 3×3), got {expand}")
        self.squeeze = nn.Conv2d(in_ch, squeeze, kernel_size=1)
        self.expand1x1 = nn.Conv2d(squeeze, expand // 2, kernel_size=1)
        self.expand3x3 = nn.Conv2d(squeeze, expand // 2, kernel_size=3, padding=1)
        self.act = nn.ELU(inplace=False)
        self.norm = nn.BatchNorm2d(expand)
        self.out_channels = expand

    def forward(self, x: Tensor) -> Tensor:
        s = self.act(self.squeeze(x))
        e = torch.cat([self.expand1x1(s), self.expand3x3(s)], dim=1)
        return self.norm(self.act(e))


class FireEncoder(nn.Module):
    """A chain of Fire modules, each followed by 2×2 max pooling, flattened at the end.

    ``forward`` returns ``(flat, maps)``: the flattened last pooled map and, for skip links, every
    Fire module's output *before* its pooling.
    """

    def __init__(self, in_ch: int, specs: Sequence[tuple[int, int]]) -> None:
        super().__init__()
        fires = []
        for squeeze, expand in specs:
            fires.append(Fire(in_ch, squeeze, expand))
            in_ch = expand
        self.fires = nn.ModuleList(fires)
        self.pool = nn.MaxPool2d(kernel_size=2, stride=2)
        self.out_channels = in_ch

    def forward(self, x: Tensor) -> tuple[Tensor, list[Tensor]]:
        maps = []
        for fire in self.fires:
            x = fire(x)
            maps.append(x)
            x = self.pool(x)
        return torch.flatten(x, 1), maps
