"""The grasp networks' training loss: smooth-L1 over the four maps (Eq. 8)."""

from __future__ import annotations

from typing import NamedTuple

import torch
from torch.nn import functional

from ssargsim.errors import InputError
from ssargsim.perception.grasping.config import LossConfig
from ssargsim.perception.grasping.maps import GraspMaps


class GraspLoss(NamedTuple):
    """The weighted total and its four unweighted parts, each a scalar tensor (>= 0)."""

    total: torch.Tensor
    quality: torch.Tensor
    cos: torch.Tensor
    sin: torch.Tensor
    width: torch.Tensor


def grasp_loss(prediction: GraspMaps, target: GraspMaps, config: LossConfig = LossConfig(),
               pixel_weight: torch.Tensor | None = None) -> GraspLoss:
    """Eq. 8 for each head, then total = sum of config's head weights x head terms.

    Each head's term is the smooth-L1 (threshold `config.beta`) of prediction minus target, a
    mean over every pixel and image (as GR-ConvNet trains: the targets are 0 off the labelled
    grasps) in which the pixels of positive target quality weigh `config.positive_weight`.
    `pixel_weight` (B, 1, H, W), >= 0, weights the pixels instead: each term becomes
    sum(weight x smooth-L1) / sum(weight), so a 0/1 mask restricts all four heads to the masked
    pixels (an all-zero weight gives 0). Maps are (B, 1, H, W).
    """
    shape = target.quality.shape
    for name, predicted, wanted in zip(GraspMaps._fields, prediction, target):
        if predicted.shape != shape or wanted.shape != shape:
            raise InputError(f"grasp_loss: {name} maps are {tuple(predicted.shape)} (prediction) and "
                             f"{tuple(wanted.shape)} (target); expected both {tuple(shape)}")
    if pixel_weight is not None and pixel_weight.shape != shape:
        raise InputError(f"grasp_loss: pixel_weight is {tuple(pixel_weight.shape)}; expected {tuple(shape)}")

    if pixel_weight is None and config.positive_weight != 1.0:
        pixel_weight = 1.0 + (config.positive_weight - 1.0) * (target.quality > 0).to(target.quality.dtype)

    def term(predicted: torch.Tensor, wanted: torch.Tensor) -> torch.Tensor:  # Eq. 8
        if pixel_weight is None:
            return functional.smooth_l1_loss(predicted, wanted, beta=config.beta)
        pixel_loss = functional.smooth_l1_loss(predicted, wanted, reduction="none", beta=config.beta)
        return (pixel_weight * pixel_loss).sum() / pixel_weight.sum().clamp_min(torch.finfo(pixel_loss.dtype).tiny)

    quality, cos, sin, width = (term(p, t) for p, t in zip(prediction, target))
    total = (config.quality_weight * quality + config.cos_weight * cos + config.sin_weight * sin
             + config.width_weight * width)
    return GraspLoss(total, quality, cos, sin, width)
