"""A backbone's multi-scale features fused by torchvision's `FeaturePyramidNetwork`.

The four stages (strides 4, 8, 16, 32) become the fused levels "0".."3" (the paper's P1-P4: P1
keeps the detail for small objects, P4 segments large ones) plus "pool" (stride 64, max-pooled
from "3"), all `out_channels` wide, as torchvision's detection heads expect.
"""

from __future__ import annotations

from collections import OrderedDict

import torch
from torch import nn
from torchvision.ops import FeaturePyramidNetwork
from torchvision.ops.feature_pyramid_network import LastLevelMaxPool


class FPNBackbone(nn.Module):
    """body: image -> OrderedDict "0".."3" of NCHW features with `in_channels` channels;
    output: OrderedDict "0".."3", "pool" of (B, out_channels, H_i, W_i)."""

    def __init__(self, body: nn.Module, in_channels: list[int], out_channels: int) -> None:
        super().__init__()
        self.body = body
        self.fpn = FeaturePyramidNetwork(in_channels, out_channels, extra_blocks=LastLevelMaxPool())
        self.out_channels = out_channels

    def forward(self, image: torch.Tensor) -> OrderedDict[str, torch.Tensor]:
        return self.fpn(self.body(image))
