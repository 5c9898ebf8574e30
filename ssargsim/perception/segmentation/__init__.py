"""Category-agnostic instance segmentation (Sec. III-A): SS-Net (Swin backbone) and its Mask R-CNN
rival (ResNet backbone), composed from torchvision's detection parts; the paper's loss (Eq. 5-7);
the frame-to-network input and the network-to-frame instances."""

from ssargsim.perception.segmentation.config import (
    CLASSES, DetectorConfig, LossWeights, MaskRCNNConfig, ResNetConfig, SSNetConfig, SwinConfig,
)
from ssargsim.perception.segmentation.inputs import Window, network_image
from ssargsim.perception.segmentation.meta_arch import (
    SegmentationLoss, build_maskrcnn, build_ssnet, build_transform, segmentation_loss,
)
from ssargsim.perception.segmentation.postprocess import frame_instances

__all__ = [
    "CLASSES", "DetectorConfig", "LossWeights", "MaskRCNNConfig", "ResNetConfig", "SSNetConfig", "SegmentationLoss",
    "SwinConfig", "Window", "build_maskrcnn", "build_ssnet", "build_transform", "frame_instances", "network_image",
    "segmentation_loss",
]
