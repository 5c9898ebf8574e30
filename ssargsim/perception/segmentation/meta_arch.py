"""The meta architecture: backbone + FPN, RPN and RoI heads in torchvision's `GeneralizedRCNN`,
and the paper's loss (Eq. 5-7) over the losses it returns.

A model takes a list of images (C, H, W) float, RGB in [0, 1] (plus depth in m relative to the
window's median for RGB-D, see inputs.py), normalises them with the config's mean and std and
scales them to min_size / max_size (512x288 stays as it is). In training mode, with targets
({"boxes": (N, 4) xyxy px, "labels": (N,) ones, "masks": (N, H, W) uint8} per image), it returns
torchvision's five losses; in eval mode one dict per image of "boxes" (N, 4) xyxy, "labels",
"scores" and "masks" (N, 1, H, W) probabilities, in pixels of the image it was given.
"""

from __future__ import annotations

from typing import NamedTuple

import torch
from torchvision.models.detection.generalized_rcnn import GeneralizedRCNN
from torchvision.models.detection.transform import GeneralizedRCNNTransform

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.backbone import FPNBackbone, SwinBackbone, resnet_body
from ssargsim.perception.segmentation.config import DetectorConfig, LossWeights, MaskRCNNConfig, SSNetConfig
from ssargsim.perception.segmentation.proposal_generator import build_rpn
from ssargsim.perception.segmentation.roi_heads import build_roi_heads

LOSS_TERMS = ("loss_objectness", "loss_rpn_box_reg", "loss_mask", "loss_classifier", "loss_box_reg")
"""The losses torchvision's GeneralizedRCNN returns in training mode."""


def build_ssnet(config: SSNetConfig = SSNetConfig()) -> GeneralizedRCNN:
    """SS-Net: Swin backbone, FPN, RPN, box and mask heads; randomly initialised."""
    body = SwinBackbone(config.swin, config.input_channels)
    return _detector(FPNBackbone(body, body.out_channels, config.detector.fpn_channels), config.detector,
                     config.input_channels)


def build_maskrcnn(config: MaskRCNNConfig = MaskRCNNConfig()) -> GeneralizedRCNN:
    """The Mask R-CNN rival: SS-Net's FPN and heads on a ResNet; randomly initialised."""
    body, channels = resnet_body(config.resnet, config.input_channels)
    return _detector(FPNBackbone(body, channels, config.detector.fpn_channels), config.detector,
                     config.input_channels)


def build_transform(config: DetectorConfig, input_channels: int) -> GeneralizedRCNNTransform:
    """Normalisation, resizing to min_size / max_size and batching (padded to multiples of 32)."""
    return GeneralizedRCNNTransform(config.min_size, config.max_size, config.image_mean(input_channels),
                                    config.image_std(input_channels))


def _detector(backbone: FPNBackbone, config: DetectorConfig, input_channels: int) -> GeneralizedRCNN:
    return GeneralizedRCNN(backbone, build_rpn(config, backbone.out_channels),
                           build_roi_heads(config, backbone.out_channels), build_transform(config, input_channels))


class SegmentationLoss(NamedTuple):
    """The weighted total and its three unweighted parts, scalar tensors."""

    total: torch.Tensor
    rpn: torch.Tensor
    """Eq. 6: box offsets + beta * objectness."""
    mask: torch.Tensor
    """Eq. 7: the mask binary cross-entropy."""
    box: torch.Tensor
    """The box head's classification + box regression."""


def segmentation_loss(losses: dict[str, torch.Tensor], weights: LossWeights) -> SegmentationLoss:
    """The paper's loss from the dict a model returns in training mode.

    total = alpha * L_rpn + (1 - alpha) * L_mask + box_weight * L_box: Eq. 5 plus the box head's
    own losses (classification and box regression, which Eq. 5 leaves out) with their own weight.
    """
    missing = [name for name in LOSS_TERMS if name not in losses]
    if missing:
        raise InputError(f"segmentation_loss: the losses lack {missing}; pass what the model returns in "
                         f"training mode (model.train(), model(images, targets))")
    rpn = losses["loss_rpn_box_reg"] + weights.beta * losses["loss_objectness"]  # Eq. 6
    mask = losses["loss_mask"]  # Eq. 7
    box = losses["loss_classifier"] + losses["loss_box_reg"]
    total = weights.alpha * rpn + (1.0 - weights.alpha) * mask + weights.box_weight * box  # Eq. 5
    return SegmentationLoss(total, rpn, mask, box)

