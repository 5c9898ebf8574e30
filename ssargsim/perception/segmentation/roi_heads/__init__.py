"""RoI heads: RoIAlign, the box head and the mask head."""

from ssargsim.perception.segmentation.roi_heads.box_head import box_head, box_predictor, box_roi_pool
from ssargsim.perception.segmentation.roi_heads.mask_head import mask_head, mask_predictor, mask_roi_pool
from ssargsim.perception.segmentation.roi_heads.roi_heads import build_roi_heads

__all__ = ["box_head", "box_predictor", "box_roi_pool", "build_roi_heads", "mask_head", "mask_predictor",
           "mask_roi_pool"]
