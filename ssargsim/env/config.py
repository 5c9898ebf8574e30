"""Configuration of the clearing task (`ssargsim.env.task`; frozen, validated)."""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.bench.config import HarnessConfig
from ssargsim.errors import ConfigError


@dataclass(frozen=True)
class TaskConfig:
    """The clearing task as an environment: which scenes, what the agent sees."""

    scenario: str = "similar-stacked"
    """A group of `scenes/*.toml` by name, or `file.toml:group`; `reset(scenario=...)` overrides it."""
    ground_truth: bool = False
    """Add the ground-truth instance segmentation (`segmentation`, object ids) to the observation:
    privileged, for diagnostics and imitation only."""
    harness: HarnessConfig = field(default_factory=HarnessConfig)
    """The cell, camera, executor and settling: the benchmark's own, so the scenes match it."""

    def __post_init__(self) -> None:
        if not isinstance(self.scenario, str) or not self.scenario:
            raise ConfigError(f"TaskConfig.scenario = {self.scenario!r}; name a scenario group (e.g. similar-stacked)")
        if not isinstance(self.ground_truth, bool):
            raise ConfigError(f"TaskConfig.ground_truth = {self.ground_truth!r}; it must be True or False")
