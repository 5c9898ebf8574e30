"""Configuration of the grasp networks, their loss and the decoding of their maps (frozen)."""

from __future__ import annotations

from dataclasses import dataclass

from ssargsim.perception.checks import boolean, counts, is_int, is_number, probability, require


@dataclass(frozen=True)
class ArgNetConfig:
    """ARG-Net (Sec. III-C, Fig. 3); with `attention=False` it is the paper's Baseline (Table I).

    Input (B, input_channels, H, W) scaled to [-1, 1], H and W multiples of 8; the paper's is a
    single-target depth map of 240x240.
    """

    input_channels: int = 1
    """1 for depth (the paper's input); 2 for depth and the target's mask (an option,
    `ssargsim.perception.grasping.inputs`); 4 for RGB-D."""
    channels: int = 32
    """Base width c: the encoder widens c -> 2c -> 4c -> 8c while it halves the map three times."""
    residual_modules: int = 5
    """Bottleneck residual modules (BRM) at 1/8 of the input size."""
    bottleneck_ratio: int = 4
    """A BRM squeezes its 8c channels to 8c / bottleneck_ratio around its 3x3 convolution."""
    attention: bool = True
    """CBAM (Eq. 3, Eq. 4) after each BRM; False gives the Baseline."""
    reduction: int = 16
    """Reduction ratio r of the channel-attention MLP (8c -> 8c / r -> 8c)."""
    spatial_kernel: int = 7
    """Kernel size of the spatial-attention convolution (Eq. 4: 7x7)."""
    dropout: float = 0.0
    """Dropout probability in [0, 1) before each of the four heads."""
    sigmoid_quality: bool = False
    """Squash the quality head into (0, 1); False leaves it raw, as GR-ConvNet trains it."""

    def __post_init__(self) -> None:
        counts(self, input_channels=1, channels=1, residual_modules=1, bottleneck_ratio=1, reduction=1)
        require(self, "bottleneck_ratio", (8 * self.channels) % self.bottleneck_ratio == 0,
                 f"a divisor of 8 * channels = {8 * self.channels}")
        require(self, "reduction", self.reduction <= 8 * self.channels,
                 f"at most 8 * channels = {8 * self.channels}")
        require(self, "spatial_kernel", is_int(self.spatial_kernel) and self.spatial_kernel >= 1
                 and self.spatial_kernel % 2 == 1, "an odd positive kernel size")
        probability(self, "dropout")
        boolean(self, "attention", "sigmoid_quality")


@dataclass(frozen=True)
class GRConvNetConfig:
    """GR-ConvNet (Kumra et al. 2020), the paper's reference model [13] in Table I.

    Input (B, input_channels, H, W), H and W multiples of 4.
    """

    input_channels: int = 1
    """1 for depth (as ARG-Net is compared); 2 for depth and the target's mask; 4 for the original
    RGB-D."""
    channels: int = 32
    """Base width c: c -> 2c -> 4c, the residual blocks at 4c and 1/4 of the input size."""
    residual_blocks: int = 5
    """Plain residual blocks (two 3x3 convolutions each)."""
    dropout: float = 0.0
    """Dropout probability in [0, 1) before each of the four heads."""
    sigmoid_quality: bool = False
    """Squash the quality head into (0, 1); False leaves it raw, as the original does."""

    def __post_init__(self) -> None:
        counts(self, input_channels=1, channels=1, residual_blocks=1)
        probability(self, "dropout")
        boolean(self, "sigmoid_quality")


@dataclass(frozen=True)
class LossConfig:
    """Weights of the four smooth-L1 terms of Eq. 8 and the smooth-L1 threshold.

    The total is the weighted sum of the per-head means (GR-ConvNet: all weights 1).
    """

    quality_weight: float = 1.0
    cos_weight: float = 1.0
    sin_weight: float = 1.0
    width_weight: float = 1.0
    beta: float = 1.0
    """Threshold between the quadratic and the linear branch (Eq. 8: 1)."""
    positive_weight: float = 1.0
    """Weight of the pixels inside a labelled grasp (target quality > 0) against 1 for the rest,
    in every head's mean. 1 is GR-ConvNet's plain mean; a larger value keeps the few grasp pixels
    of a small target (under 1 % of a 240 x 240 workspace view) from being drowned by the zeros."""

    def __post_init__(self) -> None:
        for name in ("quality_weight", "cos_weight", "sin_weight", "width_weight"):
            value = getattr(self, name)
            require(self, name, is_number(value) and value >= 0.0, "a non-negative number")
        require(self, "beta", is_number(self.beta) and self.beta > 0.0, "a positive number")
        require(self, "positive_weight", is_number(self.positive_weight) and self.positive_weight > 0.0,
                 "a positive number")


@dataclass(frozen=True)
class DecodeConfig:
    """From the four maps to grasps: smoothing, peak search and de-normalisation.

    GG-CNN and GR-ConvNet smooth q with sigma 2 px, the angle with 2 px and the width with 1 px,
    and search peaks at least 20 px apart above 0.2 (scikit-image's peak_local_max). Here the
    cos 2θ and sin 2θ maps are smoothed (not the angle), which avoids averaging across the
    ±90 deg wrap.
    """

    quality_sigma: float = 2.0
    """Gaussian sigma (px) on the quality map; 0 turns the smoothing off."""
    angle_sigma: float = 2.0
    """Gaussian sigma (px) on the cos 2θ and sin 2θ maps; 0 turns it off."""
    width_sigma: float = 1.0
    """Gaussian sigma (px) on the width map; 0 turns it off."""
    width_scale: float = 150.0
    """Pixels per unit of the normalised width map: width_px = clip(width, 0) * width_scale.
    GR-ConvNet's targets are min(width, 150 px) / 150; kept for 240x240 input."""
    min_distance: int = 20
    """Peaks are at least this many pixels apart (Chebyshev distance), as in GR-ConvNet."""
    threshold: float = 0.2
    """Peaks below this smoothed quality are dropped."""
    max_grasps: int = 1
    """Top-k: at most this many grasps, best first."""
    centroid_prior: float | None = None
    """With a mask, a variant (not the paper's): the smoothed quality times a Gaussian of the
    distance from the mask's centroid whose sigma is this many times the mask's RMS radius (a
    long object lifts near its centre of mass, which one depth map shows only as its middle);
    the quality reported is the weighted one. None: off."""

    def __post_init__(self) -> None:
        if self.centroid_prior is not None:
            require(self, "centroid_prior", is_number(self.centroid_prior) and self.centroid_prior > 0.0,
                    "a positive number (RMS radii of the mask) or None")
        for name in ("quality_sigma", "angle_sigma", "width_sigma"):
            value = getattr(self, name)
            require(self, name, is_number(value) and value >= 0.0, "a non-negative number (px)")
        require(self, "width_scale", is_number(self.width_scale) and self.width_scale > 0.0,
                 "a positive number (px)")
        counts(self, min_distance=0, max_grasps=1)
        require(self, "threshold", is_number(self.threshold), "a number")
