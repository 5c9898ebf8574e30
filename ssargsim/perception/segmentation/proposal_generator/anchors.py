"""Anchors of the RPN: one size per FPN level, three aspect ratios (torchvision's AnchorGenerator)."""

from __future__ import annotations

from torchvision.models.detection.anchor_utils import AnchorGenerator

from ssargsim.perception.segmentation.config import DetectorConfig


def build_anchor_generator(config: DetectorConfig) -> AnchorGenerator:
    """Anchors of side config.anchor_sizes[l] (px of the network input, sqrt of the area) and
    height / width config.aspect_ratios, centred every stride px of level l (4, 8, 16, 32, 64)."""
    return AnchorGenerator(
        sizes=tuple((size,) for size in config.anchor_sizes),
        aspect_ratios=(tuple(float(r) for r in config.aspect_ratios),) * len(config.anchor_sizes),
    )
