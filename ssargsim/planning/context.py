"""The run's configuration a planner is built with (never ground truth)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.errors import ConfigError
from ssargsim.perception.precision import check_precision
from ssargsim.sim.config import CellConfig


@dataclass(frozen=True)
class PlannerContext:
    """What the harness passes to a planner's constructor as `context=` (metres).

    Built from the run's HarnessConfig, so a planner plans for the cell, camera and executor
    that will run its grasps, not for defaults.
    """

    cell: CellConfig = field(default_factory=CellConfig)
    """The cell, its camera (intrinsics, pose) and the gripper's pad friction."""
    opening_margin: float = 0.015
    """How much wider than `Grasp.width` the executor opens the fingers (m)."""
    pregrasp_distance: float = 0.10
    """Stand-off of the pre-grasp pose back along the approach axis (m)."""
    precision: str = "float32"
    """Inference precision of a planner's networks: float32, or bfloat16 (CPU autocast; faster on
    CPUs with AVX-512 BF16 or AMX): `ssargsim.perception.precision`."""

    def __post_init__(self) -> None:
        check_precision(self.precision)
        if not 0.0 <= self.opening_margin < 0.085:
            raise ConfigError(f"opening_margin must be in [0, 0.085) m, got {self.opening_margin}")
        if not self.pregrasp_distance > 0.0:
            raise ConfigError(f"pregrasp_distance must be > 0 m, got {self.pregrasp_distance}")
