"""The box head: RoIAlign 7x7 on the four fused FPN levels, two fully connected layers, and the
classifier (background, object) with per-class box regression (torchvision's Fast R-CNN parts).

Its losses, "loss_classifier" (cross-entropy) and "loss_box_reg" (smooth-L1), are weighted by
`LossWeights.box_weight`.
"""

from __future__ import annotations

from torchvision.models.detection.faster_rcnn import FastRCNNPredictor, TwoMLPHead
from torchvision.ops import MultiScaleRoIAlign

from ssargsim.perception.segmentation.config import CLASSES, DetectorConfig

LEVELS = ["0", "1", "2", "3"]
"""The FPN levels RoIAlign pools from (P1-P4; not the max-pooled level), chosen per RoI by its size."""
BOX_POOL = 7
"""RoIAlign output side of the box head (bins)."""


def box_roi_pool() -> MultiScaleRoIAlign:
    """RoIAlign of each proposal to 7x7 bins, 2x2 samples per bin."""
    return MultiScaleRoIAlign(featmap_names=LEVELS, output_size=BOX_POOL, sampling_ratio=2)


def box_head(config: DetectorConfig, in_channels: int) -> TwoMLPHead:
    """(R, in_channels, 7, 7) RoI features -> (R, box_head_width)."""
    return TwoMLPHead(in_channels * BOX_POOL**2, config.box_head_width)


def box_predictor(config: DetectorConfig) -> FastRCNNPredictor:
    """(R, box_head_width) -> class logits (R, 2) and box deltas (R, 2 x 4)."""
    return FastRCNNPredictor(config.box_head_width, len(CLASSES))
