"""Configuration of a benchmark run (frozen)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.control.config import ExecutorConfig
from ssargsim.sim.config import CellConfig, GenerationConfig


@dataclass(frozen=True)
class HarnessConfig:
    """How rounds are run and recorded."""

    cell: CellConfig = field(default_factory=CellConfig)
    generation: GenerationConfig = field(default_factory=GenerationConfig)
    executor: ExecutorConfig = field(default_factory=ExecutorConfig)
    max_candidates: int = 5
    """Grasps of a plan tried, best first, until one is reachable."""
    video: bool = False
    video_size: tuple[int, int] = (640, 480)
    video_fps: int = 15
