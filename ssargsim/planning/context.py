"""The run's configuration a planner is built with (never ground truth)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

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
    grasp_weights: str | None = None
    """The grasp network a planner runs (a shipped name, e.g. `argnet_tools5k`, or a weights file)
    in place of its own; None: the planner's own. `registry.make_planner` refuses a planner that
    does not run it."""

    def __post_init__(self) -> None:
        check_precision(self.precision)
        if not 0.0 <= self.opening_margin < 0.085:
            raise ConfigError(f"opening_margin must be in [0, 0.085) m, got {self.opening_margin}")
        if not self.pregrasp_distance > 0.0:
            raise ConfigError(f"pregrasp_distance must be > 0 m, got {self.pregrasp_distance}")
        if self.grasp_weights is not None and not str(self.grasp_weights).strip():
            raise ConfigError("grasp_weights must name shipped weights or a file, or be None for the planner's own")

    def chosen_grasp_weights(self, own: str | Path) -> str:
        """The grasp weights to load: the run's `grasp_weights` when it names them, else the planner's `own`."""
        return str(own if self.grasp_weights is None else self.grasp_weights)
