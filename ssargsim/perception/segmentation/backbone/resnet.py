"""The rival's ResNet body: torchvision's ResNet, randomly initialised, cut after its four stages."""

from __future__ import annotations

from functools import partial

from torch import nn
from torchvision.models import resnet18, resnet34, resnet50
from torchvision.models.feature_extraction import create_feature_extractor

from ssargsim.perception.segmentation.config import ResNetConfig

_RESNETS = {18: resnet18, 34: resnet34, 50: resnet50}
_STAGES = {"layer1": "0", "layer2": "1", "layer3": "2", "layer4": "3"}


def resnet_body(config: ResNetConfig, input_channels: int) -> tuple[nn.Module, list[int]]:
    """Image (B, C_in, H, W) -> OrderedDict "0".."3" (strides 4, 8, 16, 32), and their channels.

    No pretrained weights (weights=None); a 4-channel input gets its own first convolution.
    """
    norm = nn.BatchNorm2d if config.norm == "batch" else partial(nn.GroupNorm, 32)
    network = _RESNETS[config.depth](weights=None, norm_layer=norm)
    if input_channels != 3:
        network.conv1 = nn.Conv2d(input_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        nn.init.kaiming_normal_(network.conv1.weight, mode="fan_out", nonlinearity="relu")
    expansion = 4 if config.depth == 50 else 1
    channels = [64 * expansion, 128 * expansion, 256 * expansion, 512 * expansion]
    return create_feature_extractor(network, return_nodes=_STAGES), channels
