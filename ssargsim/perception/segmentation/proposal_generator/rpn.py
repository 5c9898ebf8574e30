"""The Region Proposal Network: torchvision's RPNHead and RegionProposalNetwork on the FPN levels.

Its training losses are Eq. 6's two terms: "loss_rpn_box_reg" (smooth-L1 of the anchors' box
offsets; torchvision's threshold is 1/9, Detectron's, where the paper writes 1) and
"loss_objectness" (binary cross-entropy of object vs background over the sampled anchors).
"""

from __future__ import annotations

from torchvision.models.detection.rpn import RegionProposalNetwork, RPNHead

from ssargsim.perception.segmentation.config import DetectorConfig
from ssargsim.perception.segmentation.proposal_generator.anchors import build_anchor_generator


def build_rpn(config: DetectorConfig, in_channels: int) -> RegionProposalNetwork:
    """The RPN over FPN features `in_channels` wide: proposals (x0, y0, x1, y1), network-input px."""
    anchors = build_anchor_generator(config)
    return RegionProposalNetwork(
        anchors,
        RPNHead(in_channels, anchors.num_anchors_per_location()[0]),
        fg_iou_thresh=config.rpn_fg_iou,
        bg_iou_thresh=config.rpn_bg_iou,
        batch_size_per_image=config.rpn_batch_size,
        positive_fraction=config.rpn_positive_fraction,
        pre_nms_top_n={"training": config.rpn_pre_nms_top_n_train, "testing": config.rpn_pre_nms_top_n_test},
        post_nms_top_n={"training": config.rpn_post_nms_top_n_train, "testing": config.rpn_post_nms_top_n_test},
        nms_thresh=config.rpn_nms_threshold,
    )
