"""The mask head: RoIAlign 14x14 on the fused FPN levels, mask_head_convs 3x3 convolutions,
then a 2x transposed convolution to per-class 28x28 mask logits (torchvision's Mask R-CNN parts).

Its loss "loss_mask" is Eq. 7, the binary cross-entropy of the object's 28x28 mask against the
ground truth cropped to the proposal.
"""

from __future__ import annotations

from torchvision.models.detection.mask_rcnn import MaskRCNNHeads, MaskRCNNPredictor
from torchvision.ops import MultiScaleRoIAlign

from ssargsim.perception.segmentation.config import CLASSES, DetectorConfig
from ssargsim.perception.segmentation.roi_heads.box_head import LEVELS

MASK_POOL = 14
"""RoIAlign output side of the mask head (bins); the predicted masks are twice that."""


def mask_roi_pool() -> MultiScaleRoIAlign:
    """RoIAlign of each detection to 14x14 bins, 2x2 samples per bin."""
    return MultiScaleRoIAlign(featmap_names=LEVELS, output_size=MASK_POOL, sampling_ratio=2)


def mask_head(config: DetectorConfig, in_channels: int) -> MaskRCNNHeads:
    """(R, in_channels, 14, 14) -> (R, mask_head_channels, 14, 14)."""
    return MaskRCNNHeads(in_channels, [config.mask_head_channels] * config.mask_head_convs, dilation=1)


def mask_predictor(config: DetectorConfig) -> MaskRCNNPredictor:
    """(R, mask_head_channels, 14, 14) -> mask logits (R, 2, 28, 28), one map per class."""
    return MaskRCNNPredictor(config.mask_head_channels, config.mask_head_channels, len(CLASSES))
