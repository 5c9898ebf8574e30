"""Configuration of SS-Net (Sec. III-A, Fig. 2), its Mask R-CNN rival and their loss (Eq. 5-7); frozen.

Both networks share everything after the backbone (`DetectorConfig`): the FPN, anchors, RPN,
RoIAlign, box and mask heads and the input transform, so that they differ only in the backbone.
Sizes are pixels of the network input (the frame's window resized to max_size x min_size).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.perception.checks import counts, int_tuple, is_number, probability, require

CLASSES = ("background", "object")
"""Category-agnostic: one foreground class."""

FPN_LEVELS = 5
"""The FPN's outputs: the four fused stages (strides 4, 8, 16, 32; the paper's P1-P4) and the
max-pooled level (stride 64)."""


@dataclass(frozen=True)
class SwinConfig:
    """The Swin-Transformer backbone of SS-Net: four stages of shifted-window blocks.

    Stage i works at 1/(patch_size * 2**i) of the input with embed_dim * 2**i channels; patch
    merging halves the map between stages. The defaults are sized for 2 CPU threads at 512x288.
    """

    embed_dim: int = 48
    """Channels of the first stage (Swin-T: 96)."""
    depths: tuple[int, ...] = (2, 2, 2, 2)
    """Blocks per stage, alternately regular and shifted windows (Swin-T: 2, 2, 6, 2)."""
    num_heads: tuple[int, ...] = (3, 6, 12, 24)
    """Attention heads per stage; each must divide the stage's channels."""
    window_size: int = 7
    """Side of the square attention window (tokens); maps are padded to multiples of it."""
    patch_size: int = 4
    """Side of the square patch embedded as one token (px): the first stage's stride."""
    mlp_ratio: float = 4.0
    """Hidden width of a block's MLP over its channels."""
    stochastic_depth: float = 0.1
    """Drop-path probability of the last block, rising linearly from 0 at the first."""

    def __post_init__(self) -> None:
        counts(self, embed_dim=1, window_size=2, patch_size=1)
        require(self, "depths", int_tuple(self.depths, 1) and len(self.depths) == 4,
                 "four positive integers (stages at strides 4, 8, 16, 32)")
        require(self, "num_heads", int_tuple(self.num_heads, 1) and len(self.num_heads) == 4,
                 "four positive integers")
        for stage, heads in enumerate(self.num_heads):
            channels = self.embed_dim * 2**stage
            require(self, "num_heads", channels % heads == 0,
                     f"heads dividing each stage's channels; stage {stage} has {channels}")
        require(self, "mlp_ratio", is_number(self.mlp_ratio) and self.mlp_ratio > 0, "a positive number")
        probability(self, "stochastic_depth")

    @property
    def channels(self) -> tuple[int, ...]:
        """Channels of the four stages' outputs."""
        return tuple(self.embed_dim * 2**stage for stage in range(4))


@dataclass(frozen=True)
class ResNetConfig:
    """The rival's ResNet backbone (torchvision), randomly initialised: no pretrained weights."""

    depth: int = 18
    """18, 34 or 50 layers."""
    norm: str = "batch"
    """"batch" (BatchNorm2d, trained) or "group" (GroupNorm, 32 groups: batch-size independent, as
    detectron2 trains Mask R-CNN from scratch)."""

    def __post_init__(self) -> None:
        require(self, "depth", self.depth in (18, 34, 50), "18, 34 or 50")
        require(self, "norm", self.norm in ("batch", "group"), '"batch" or "group"')


@dataclass(frozen=True)
class DetectorConfig:
    """Everything after the backbone, shared by SS-Net and the rival (torchvision's Mask R-CNN parts).

    Sizes in pixels of the network input. The RPN's top-n counts are per FPN level before NMS and
    per image after it, as torchvision counts them.
    """

    min_size: int = 288
    """GeneralizedRCNNTransform scales an image so that its short side is min_size (px) ..."""
    max_size: int = 512
    """... and its long side at most max_size (px): 512x288 passes unchanged (torchvision's
    default 800 / 1333 would upscale it, 7 s a frame on this CPU)."""
    rgb_mean: tuple[float, float, float] = (0.485, 0.456, 0.406)
    """Per-channel mean of RGB in [0, 1] subtracted by the transform (ImageNet's)."""
    rgb_std: tuple[float, float, float] = (0.229, 0.224, 0.225)
    depth_std_m: float = 0.05
    """The depth channel (m, relative to the window's median depth: see inputs.py) is divided by it."""
    fpn_channels: int = 64
    """Channels of every FPN level (torchvision's default: 256)."""
    anchor_sizes: tuple[int, ...] = (16, 32, 64, 128, 256)
    """Anchor side (px, sqrt of its area) on each FPN level, strides 4 to 64: objects of 20-200 px."""
    aspect_ratios: tuple[float, ...] = (0.5, 1.0, 2.0)
    """Anchor height / width, the same on every level."""
    rpn_pre_nms_top_n_train: int = 1000
    rpn_pre_nms_top_n_test: int = 500
    rpn_post_nms_top_n_train: int = 500
    rpn_post_nms_top_n_test: int = 100
    rpn_nms_threshold: float = 0.7
    rpn_fg_iou: float = 0.7
    """Anchors overlapping a ground-truth box by at least this IoU are positive ..."""
    rpn_bg_iou: float = 0.3
    """... and below this negative."""
    rpn_batch_size: int = 256
    """Anchors sampled per image for the RPN's loss (Eq. 6)."""
    rpn_positive_fraction: float = 0.5
    box_head_width: int = 256
    """Width of the box head's two fully connected layers (torchvision's default: 1024)."""
    box_fg_iou: float = 0.5
    box_bg_iou: float = 0.5
    box_batch_size: int = 512
    """Proposals sampled per image for the box and mask heads' losses."""
    box_positive_fraction: float = 0.25
    mask_head_convs: int = 4
    """3x3 convolutions of the mask head on its 14x14 RoI features ..."""
    mask_head_channels: int = 64
    """... each this wide (torchvision's default: 256)."""
    score_threshold: float = 0.5
    """The box head drops detections below this score before NMS and mask pasting (a runtime
    attribute, `model.roi_heads.score_thresh`: lower it, e.g. to 0.05, for COCO AP)."""
    box_nms_threshold: float = 0.5
    detections_per_image: int = 100

    def __post_init__(self) -> None:
        counts(self, min_size=32, max_size=32, fpn_channels=1, rpn_pre_nms_top_n_train=1,
                rpn_pre_nms_top_n_test=1, rpn_post_nms_top_n_train=1, rpn_post_nms_top_n_test=1,
                rpn_batch_size=1, box_head_width=1, box_batch_size=1, mask_head_convs=1, mask_head_channels=1,
                detections_per_image=1)
        require(self, "max_size", self.max_size >= self.min_size, f"at least min_size = {self.min_size}")
        for name in ("rgb_mean", "rgb_std"):
            value = getattr(self, name)
            require(self, name, isinstance(value, tuple) and len(value) == 3 and all(map(is_number, value)),
                     "three numbers (R, G, B)")
        require(self, "rgb_std", all(s > 0 for s in self.rgb_std), "three positive numbers")
        require(self, "depth_std_m", is_number(self.depth_std_m) and self.depth_std_m > 0, "a positive number (m)")
        require(self, "anchor_sizes", int_tuple(self.anchor_sizes, 1) and len(self.anchor_sizes) == FPN_LEVELS,
                 f"{FPN_LEVELS} positive integers (px), one per FPN level")
        require(self, "aspect_ratios", isinstance(self.aspect_ratios, tuple) and len(self.aspect_ratios) >= 1
                 and all(is_number(r) and r > 0 for r in self.aspect_ratios), "positive numbers (height / width)")
        for name in ("rpn_nms_threshold", "rpn_fg_iou", "rpn_bg_iou", "rpn_positive_fraction", "box_fg_iou",
                     "box_bg_iou", "box_positive_fraction", "score_threshold", "box_nms_threshold"):
            value = getattr(self, name)
            require(self, name, is_number(value) and 0.0 <= value <= 1.0, "a number in [0, 1]")
        require(self, "rpn_bg_iou", self.rpn_bg_iou <= self.rpn_fg_iou, f"at most rpn_fg_iou = {self.rpn_fg_iou}")
        require(self, "box_bg_iou", self.box_bg_iou <= self.box_fg_iou, f"at most box_fg_iou = {self.box_fg_iou}")

    def image_mean(self, input_channels: int) -> list[float]:
        """The transform's per-channel mean: RGB, then 0 for the (relative) depth."""
        return [*self.rgb_mean, 0.0][:input_channels]

    def image_std(self, input_channels: int) -> list[float]:
        """The transform's per-channel standard deviation: RGB, then depth_std_m."""
        return [*self.rgb_std, self.depth_std_m][:input_channels]


@dataclass(frozen=True)
class LossWeights:
    """Weights of the training loss (Eq. 5-7) over torchvision's five loss terms.

    total = alpha * L_rpn + (1 - alpha) * L_mask + box_weight * L_box, where L_rpn = box offsets +
    beta * objectness (Eq. 6), L_mask the mask BCE (Eq. 7) and L_box the box head's classification
    and box regression, which the paper's Eq. 5 leaves out but detection needs. The defaults give
    half of torchvision's plain sum of the five terms.
    """

    alpha: float = 0.5
    """Eq. 5: weight of L_rpn against L_mask, in [0, 1]."""
    beta: float = 1.0
    """Eq. 6: weight of the objectness cross-entropy against the anchors' box offsets."""
    box_weight: float = 0.5
    """Weight of the box head's classification + regression losses."""

    def __post_init__(self) -> None:
        require(self, "alpha", is_number(self.alpha) and 0.0 <= self.alpha <= 1.0, "a number in [0, 1]")
        for name in ("beta", "box_weight"):
            require(self, name, is_number(getattr(self, name)) and getattr(self, name) >= 0, "a non-negative number")


@dataclass(frozen=True)
class SSNetConfig:
    """SS-Net: Swin backbone + FPN + RPN + RoIAlign + box and mask heads, one class (object)."""

    input_channels: int = 3
    """3 for RGB, 4 for RGB-D (depth as a fourth channel)."""
    swin: SwinConfig = field(default_factory=SwinConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    loss: LossWeights = field(default_factory=LossWeights)

    def __post_init__(self) -> None:
        _channels(self)
        _types(self, swin=SwinConfig, detector=DetectorConfig, loss=LossWeights)


@dataclass(frozen=True)
class MaskRCNNConfig:
    """The rival (Fig. 6): SS-Net's FPN, RPN and heads on a ResNet backbone, trained the same way."""

    input_channels: int = 3
    """3 for RGB, 4 for RGB-D."""
    resnet: ResNetConfig = field(default_factory=ResNetConfig)
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    loss: LossWeights = field(default_factory=LossWeights)

    def __post_init__(self) -> None:
        _channels(self)
        _types(self, resnet=ResNetConfig, detector=DetectorConfig, loss=LossWeights)


def _channels(config: object) -> None:
    require(config, "input_channels", getattr(config, "input_channels") in (3, 4), "3 (RGB) or 4 (RGB-D)")


def _types(config: object, **types: type) -> None:
    for name, kind in types.items():
        require(config, name, isinstance(getattr(config, name), kind), f"a {kind.__name__}")
