"""Backbones: Swin-Transformer (SS-Net), ResNet (the rival), and the FPN that fuses their stages."""

from ssargsim.perception.segmentation.backbone.fpn import FPNBackbone
from ssargsim.perception.segmentation.backbone.resnet import resnet_body
from ssargsim.perception.segmentation.backbone.swin import SwinBackbone

__all__ = ["FPNBackbone", "SwinBackbone", "resnet_body"]
