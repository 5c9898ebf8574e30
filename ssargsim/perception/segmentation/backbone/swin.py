"""The Swin-Transformer backbone of SS-Net (Sec. III-A, Fig. 2), from torchvision's Swin blocks.

torchvision's `SwinTransformerBlock` does the windowed attention: it pads a map to multiples of
the window, partitions it, adds the relative position bias and, in a shifted block, rolls the map
by half a window and masks attention between tokens the roll brought together
(`torchvision.models.swin_transformer.shifted_window_attention`). `PatchMerging` halves a map
(padding odd sides). This module stacks them into four stages and returns every stage's output.
"""

from __future__ import annotations

from collections import OrderedDict

import torch
from torch import nn
from torchvision.models.swin_transformer import PatchMerging, SwinTransformerBlock

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.config import SwinConfig


class SwinBackbone(nn.Module):
    """Image (B, C_in, H, W) -> features "0".."3", (B, embed_dim * 2**i, H_i, W_i), NCHW.

    Stage i has stride patch_size * 2**i (4, 8, 16, 32 px of the input): H_0 = H / patch_size,
    H_{i+1} = ceil(H_i / 2). H and W must be multiples of patch_size (torchvision's detection
    transform pads them to multiples of 32). Randomly initialised, as torchvision initialises Swin.
    """

    def __init__(self, config: SwinConfig, input_channels: int) -> None:
        super().__init__()
        self.config = config
        self.input_channels = input_channels
        window = [config.window_size, config.window_size]
        shifted = [config.window_size // 2, config.window_size // 2]
        self.patch_embed = nn.Conv2d(input_channels, config.embed_dim, config.patch_size, stride=config.patch_size)
        self.embed_norm = nn.LayerNorm(config.embed_dim)
        total = sum(config.depths)
        stages, merges, norms = [], [], []
        first = 0
        for stage, (depth, heads, channels) in enumerate(zip(config.depths, config.num_heads, config.channels)):
            stages.append(nn.Sequential(*(
                SwinTransformerBlock(
                    channels, heads, window_size=window, shift_size=shifted if block % 2 else [0, 0],
                    mlp_ratio=config.mlp_ratio,
                    stochastic_depth_prob=config.stochastic_depth * (first + block) / max(total - 1, 1),
                )
                for block in range(depth)
            )))
            norms.append(nn.LayerNorm(channels))
            if stage < len(config.depths) - 1:
                merges.append(PatchMerging(channels))
            first += depth
        self.stages = nn.ModuleList(stages)
        self.merges = nn.ModuleList(merges)
        self.norms = nn.ModuleList(norms)
        for module in self.modules():
            if isinstance(module, nn.Linear):
                nn.init.trunc_normal_(module.weight, std=0.02)
                if module.bias is not None:
                    nn.init.zeros_(module.bias)

    @property
    def out_channels(self) -> list[int]:
        """Channels of features "0".."3"."""
        return list(self.config.channels)

    def forward(self, image: torch.Tensor) -> OrderedDict[str, torch.Tensor]:
        patch = self.config.patch_size
        if image.dim() != 4 or image.shape[1] != self.input_channels:
            raise InputError(f"SwinBackbone: expected an image (B, {self.input_channels}, H, W), "
                             f"got {tuple(image.shape)}")
        if image.shape[2] % patch or image.shape[3] % patch:
            raise InputError(f"SwinBackbone: H and W must be multiples of the patch size {patch}, got "
                             f"{image.shape[2]} x {image.shape[3]}; pad the image")
        tokens = self.embed_norm(self.patch_embed(image).permute(0, 2, 3, 1))  # B, H/4, W/4, C
        features: OrderedDict[str, torch.Tensor] = OrderedDict()
        for stage, blocks in enumerate(self.stages):
            tokens = blocks(tokens)
            features[str(stage)] = self.norms[stage](tokens).permute(0, 3, 1, 2).contiguous()
            if stage < len(self.merges):
                tokens = self.merges[stage](tokens)
        return features
