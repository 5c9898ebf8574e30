"""The RoI heads wired together: torchvision's `RoIHeads` with the box and mask heads."""

from __future__ import annotations

from torchvision.models.detection.roi_heads import RoIHeads

from ssargsim.perception.segmentation.config import DetectorConfig
from ssargsim.perception.segmentation.roi_heads.box_head import box_head, box_predictor, box_roi_pool
from ssargsim.perception.segmentation.roi_heads.mask_head import mask_head, mask_predictor, mask_roi_pool


def build_roi_heads(config: DetectorConfig, in_channels: int) -> RoIHeads:
    """Proposals -> detections (boxes, scores, labels = 1, 28x28 mask probabilities) in eval mode;
    the box and mask losses in training mode. Box regression weights are torchvision's (10, 10, 5, 5)."""
    return RoIHeads(
        box_roi_pool(), box_head(config, in_channels), box_predictor(config),
        fg_iou_thresh=config.box_fg_iou,
        bg_iou_thresh=config.box_bg_iou,
        batch_size_per_image=config.box_batch_size,
        positive_fraction=config.box_positive_fraction,
        bbox_reg_weights=None,
        score_thresh=config.score_threshold,
        nms_thresh=config.box_nms_threshold,
        detections_per_img=config.detections_per_image,
        mask_roi_pool=mask_roi_pool(),
        mask_head=mask_head(config, in_channels),
        mask_predictor=mask_predictor(config),
    )
