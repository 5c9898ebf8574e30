"""Configuration of a segmentation training run, SS-Net or its Mask R-CNN rival (frozen; used by
`ssargsim.training.ssnet`). Both models share everything here but the backbone: the data, the
schedule, the input window and size (`detector`), the loss and the seed (the paper's Fig. 6)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ssargsim.errors import ConfigError
from ssargsim.perception.precision import check_precision
from ssargsim.perception.segmentation.config import (
    DetectorConfig, LossWeights, MaskRCNNConfig, ResNetConfig, SSNetConfig, SwinConfig,
)

MODELS = ("ssnet", "maskrcnn")
INPUTS = ("rgb", "rgbd")
RESUMABLE_CHANGES = ("max_minutes", "threads", "validate_every", "val_images")
"""Fields a resumed piece may change: they set how a piece runs and reports, not what it learns."""


@dataclass(frozen=True)
class SegTrainConfig:
    """One training run: `steps` steps of `batch_size` frames; `max_minutes` of wall time a piece."""

    model: str = "ssnet"
    input: str = "rgb"
    """`rgb` or `rgbd` (the robust depth as a fourth channel, relative to the window's median)."""
    window_fraction: float = 1.0
    """The frame window the network sees: the centred crop keeping this fraction of the width and
    height (1: the whole 1280x720 frame, resized to 512x288). Stored in the weights."""
    batch_size: int = 2
    learning_rate: float = 2e-4
    """AdamW's peak rate, reached after `warmup_steps` and falling to 0 at `steps` (cosine)."""
    warmup_steps: int = 500
    """The rate rises linearly from learning_rate / 1000 to learning_rate over these steps."""
    weight_decay: float = 0.05
    """AdamW's decoupled weight decay, on weights of rank >= 2 only (not on norms and biases)."""
    clip_norm: float = 10.0
    """Gradients are clipped to this global L2 norm (training from scratch spikes early)."""
    steps: int = 16000
    max_minutes: float = 110.0
    """Wall-time limit of one piece (at most 120: pieces of at most 2 h); the same command resumes."""
    checkpoint_every: int = 50
    """Steps between checkpoints (last.pt): a kill loses at most this many steps."""
    validate_every: int = 500
    val_images: int = 60
    """Validation scores this many val images (evenly spaced over the part), so it stays cheap."""
    augment: bool = True
    """Seeded horizontal flips (p = 0.5) and colour jitter of the RGB (brightness, contrast, saturation, hue)."""
    jitter: float = 0.25
    """Brightness, contrast and saturation factors are drawn from [1 - jitter, 1 + jitter]; hue shifts by
    up to jitter / 5 of a turn."""
    seed: int = 0
    init: str = ""
    """The weights the run starts from: a shipped name (ssnet, ssnet_rgbd, maskrcnn) or a weights file
    whose network is this run's (same model, input and sizes); "" starts from random weights. A
    fine-tuning run has its own schedule (warm-up, cosine) from step 0."""
    threads: int = 2
    precision: str = "float32"
    """`float32`, or `bfloat16`: the forward pass and losses of each step under CPU autocast (mixed
    precision: float32 weights, gradients and optimiser; faster on a CPU with AMX or AVX-512 BF16).
    Validation runs in float32. Part of what a run learns: a resumed piece keeps it."""
    swin: SwinConfig = field(default_factory=SwinConfig)
    """SS-Net's backbone (used when model = ssnet)."""
    resnet: ResNetConfig = field(default_factory=ResNetConfig)
    """The rival's backbone (used when model = maskrcnn)."""
    detector: DetectorConfig = field(default_factory=DetectorConfig)
    loss: LossWeights = field(default_factory=LossWeights)

    def __post_init__(self) -> None:
        check_precision(self.precision)
        if self.model not in MODELS:
            raise ConfigError(f"SegTrainConfig.model = {self.model!r}: use one of {MODELS}")
        if self.input not in INPUTS:
            raise ConfigError(f"SegTrainConfig.input = {self.input!r}: use one of {INPUTS}")
        for name in ("batch_size", "steps", "checkpoint_every", "validate_every", "val_images", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"SegTrainConfig.{name} = {value!r}; it must be an integer >= 1")
        if isinstance(self.warmup_steps, bool) or not isinstance(self.warmup_steps, int) or not \
                0 <= self.warmup_steps < self.steps:
            raise ConfigError(f"SegTrainConfig.warmup_steps = {self.warmup_steps!r}; it must be an integer in "
                              f"[0, steps = {self.steps}): give --warmup-steps below --steps")
        if not 0.0 < self.window_fraction <= 1.0:
            raise ConfigError(f"SegTrainConfig.window_fraction = {self.window_fraction!r}; it must be in (0, 1]")
        if not 0.0 < self.max_minutes <= 120.0:
            raise ConfigError(f"SegTrainConfig.max_minutes = {self.max_minutes!r}; a piece runs at most 120 min, "
                              "resume it with the same command for more")
        if not (self.learning_rate > 0 and self.clip_norm > 0 and self.weight_decay >= 0 and 0 <= self.jitter < 1):
            raise ConfigError("SegTrainConfig: need learning_rate > 0, clip_norm > 0, weight_decay >= 0 and "
                              f"0 <= jitter < 1; got {self.learning_rate}, {self.clip_norm}, {self.weight_decay}, "
                              f"{self.jitter}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"SegTrainConfig.seed = {self.seed!r}; it must be an integer >= 0")

    def network(self) -> SSNetConfig | MaskRCNNConfig:
        """The network this run trains."""
        channels = 4 if self.input == "rgbd" else 3
        if self.model == "ssnet":
            return SSNetConfig(input_channels=channels, swin=self.swin, detector=self.detector, loss=self.loss)
        return MaskRCNNConfig(input_channels=channels, resnet=self.resnet, detector=self.detector, loss=self.loss)

    def rate(self, step: int) -> float:
        """The learning rate of step `step` (0-based): linear warm-up, then cosine to 0 at `steps`."""
        if step < self.warmup_steps:
            return self.learning_rate * (1e-3 + (1.0 - 1e-3) * step / self.warmup_steps)
        progress = min(step - self.warmup_steps, self.steps - self.warmup_steps) / (self.steps - self.warmup_steps)
        return 0.5 * self.learning_rate * (1.0 + math.cos(math.pi * progress))
