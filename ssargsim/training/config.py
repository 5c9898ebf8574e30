"""Configuration of a grasp-network training run (frozen; used by `ssargsim.training.argnet`)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ssargsim.errors import ConfigError
from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.precision import check_precision

MODELS = ("argnet", "baseline", "grconvnet")
RESUMABLE_CHANGES = ("max_minutes", "threads")
"""Fields a resumed piece may change: they set how long and on how many threads a piece runs,
not what it learns."""


@dataclass(frozen=True)
class TrainConfig:
    """One training run (steps of `batch_size` images; seconds of wall time as a second limit)."""

    model: str = "argnet"
    channels: int = 32
    size: int = 240
    depth: str = "stereo"
    """Which depth of the samples to learn from: `stereo` (D435i noise) or `perfect`."""
    batch_size: int = 8
    learning_rate: float = 1e-3
    lr_schedule: str = "cosine"
    """`cosine`: the rate falls from `learning_rate` to 0 over `steps` (a function of the step, so a
    resumed run follows the same curve); `constant`: it stays."""
    positive_weight: float = 1.0
    """LossConfig.positive_weight: the weight of grasp pixels in Eq. 8's means (1 = plain mean)."""
    steps: int = 4000
    max_minutes: float = 85.0
    checkpoint_every: int = 100
    validate_every: int = 500
    augment: bool = True
    """Random flips and transposes (the 8 symmetries of the square) of image and rectangles."""
    seed: int = 0
    threads: int = 2
    precision: str = "float32"
    """`float32`, or `bfloat16`: the forward pass of each step under CPU autocast (mixed precision:
    float32 weights, optimiser and loss; 2-3 times faster on a CPU with AMX or AVX-512 BF16).
    Validation runs in float32."""
    mask_input: bool = False
    """False: the paper's input, the single-target depth map alone. True: the target's mask as a
    second channel (`ssargsim.perception.grasping.inputs`; not the paper's)."""
    ema_decay: float = 0.0
    """0: the network is the last weights of the run. In (0, 1): it is an exponential moving average
    of the weights over the steps (w_avg <- decay * w_avg + (1 - decay) * w after every step, about
    1 / (1 - decay) steps long); validation and the exported file use the average."""

    def __post_init__(self) -> None:
        check_precision(self.precision)
        if self.model not in MODELS:
            raise ConfigError(f"model {self.model!r}: use one of {MODELS}")
        if self.lr_schedule not in ("cosine", "constant"):
            raise ConfigError(f"lr_schedule {self.lr_schedule!r}: use 'cosine' or 'constant'")
        if self.depth not in ("stereo", "perfect"):
            raise ConfigError(f"depth {self.depth!r}: use 'stereo' or 'perfect'")
        for name in ("channels", "size", "batch_size", "steps", "checkpoint_every", "validate_every", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ConfigError(f"TrainConfig.{name} = {value!r}; it must be an integer >= 1")
        if self.size % 8:
            raise ConfigError(f"TrainConfig.size = {self.size}; it must be a multiple of 8")
        if not 0.0 <= self.ema_decay < 1.0:
            raise ConfigError(f"TrainConfig.ema_decay = {self.ema_decay!r}; it must be in [0, 1) (0: no average)")
        if not (self.learning_rate > 0 and self.max_minutes > 0 and self.positive_weight > 0) or self.seed < 0:
            raise ConfigError(f"learning_rate, max_minutes and positive_weight must be > 0 and seed >= 0; got {self}")

    def network(self) -> ArgNetConfig | GRConvNetConfig:
        """The network this run trains."""
        channels = 2 if self.mask_input else 1
        if self.model == "grconvnet":
            return GRConvNetConfig(input_channels=channels, channels=self.channels)
        return ArgNetConfig(input_channels=channels, channels=self.channels, attention=self.model == "argnet")

    def rate(self, step: int) -> float:
        """The learning rate of step `step` (0-based)."""
        if self.lr_schedule == "constant":
            return self.learning_rate
        return 0.5 * self.learning_rate * (1.0 + math.cos(math.pi * min(step, self.steps) / self.steps))
