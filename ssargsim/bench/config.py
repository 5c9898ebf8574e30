"""Configuration of a benchmark run (frozen)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.control.config import ExecutorConfig
from ssargsim.errors import ConfigError
from ssargsim.perception.precision import check_precision
from ssargsim.sim.config import CellConfig, GenerationConfig, SettleConfig


@dataclass(frozen=True)
class HarnessConfig:
    """How rounds are run and recorded (seconds of simulated time for the settling)."""

    cell: CellConfig = field(default_factory=CellConfig)
    generation: GenerationConfig = field(default_factory=GenerationConfig)
    executor: ExecutorConfig = field(default_factory=ExecutorConfig)
    max_candidates: int = 5
    """Grasps of a plan tried, best first, until one is reachable (the others are skipped)."""
    settle: SettleConfig = field(default_factory=SettleConfig)
    """After an executed attempt the objects still in play are stepped, without island sleeping,
    until at rest; a pile still moving at `max_time` is flagged (`settled` = False)."""
    precision: str = "float32"
    """Inference precision of the planners' networks (`PlannerContext.precision`): float32 or bfloat16."""
    grasp_weights: str | None = None
    """The grasp network the planners run in place of their own (`PlannerContext.grasp_weights`:
    a shipped name or a weights file); None: each planner's own."""
    video: bool = False
    video_size: tuple[int, int] = (480, 360)
    """Overview video frame (px); rendering on the CPU is nearly all of a video's cost."""
    video_fps: int = 10

    def __post_init__(self) -> None:
        check_precision(self.precision)
        if self.max_candidates < 1:
            raise ConfigError(f"max_candidates must be >= 1, got {self.max_candidates}")
        if min(self.video_size) < 16 or self.video_fps < 1:
            raise ConfigError(f"video_size must be >= 16 px and video_fps >= 1, got {self.video_size}, {self.video_fps}")
