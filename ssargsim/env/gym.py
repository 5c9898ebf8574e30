"""A Gymnasium view of the clearing task (`pip install 'ssargsim[gym]'`), for agents on that API.

A thin adapter over `ClearingTask`: the same observations (a `Dict` space of its arrays), the same
7-DoF grasp action (a `Box`), the same rewards and episode ends. `reset(seed=S, options=...)` takes
the scene's seed as `seed` (round 0 unless the options name another) and `{"scenario": ...,
"round_index": ...}` as options, so an agent sees
exactly the benchmark's scenes; `terminated` is the dm_env termination (table cleared, nothing in
play, physics error) and `truncated` the attempt budget or failure limit.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np

from ssargsim.env.config import TaskConfig
from ssargsim.env.task import ClearingTask
from ssargsim.errors import ConfigError
from ssargsim.sim.objects import ObjectLibrary

try:
    import gymnasium
    from gymnasium import spaces
except ImportError as error:  # pragma: no cover - exercised only without the extra
    raise ImportError("the Gymnasium adapter needs gymnasium: pip install 'ssargsim[gym]'") from error

OPTIONS = ("scenario", "round_index")
"""The keys `reset(options=...)` takes."""


def _space(spec: Any) -> spaces.Space:
    """The Gymnasium space of a dm_env array spec."""
    if isinstance(spec, dm_env.specs.BoundedArray):
        return spaces.Box(np.broadcast_to(spec.minimum, spec.shape).astype(spec.dtype),
                          np.broadcast_to(spec.maximum, spec.shape).astype(spec.dtype), spec.shape, spec.dtype)
    if np.issubdtype(spec.dtype, np.integer):
        info = np.iinfo(spec.dtype)
        low, high = (0, 255) if spec.dtype == np.uint8 else (info.min, info.max)
        return spaces.Box(low, high, spec.shape, spec.dtype)
    return spaces.Box(-np.inf, np.inf, spec.shape, spec.dtype)


class GymClearingEnv(gymnasium.Env):
    """`ClearingTask` as a `gymnasium.Env`; `task` is the dm_env task underneath (its
    `last_record` holds the last attempt's benchmark record)."""

    metadata = {"render_modes": []}

    def __init__(self, config: TaskConfig = TaskConfig(), library: ObjectLibrary | None = None) -> None:
        self.task = ClearingTask(config, library)
        self.observation_space = spaces.Dict({k: _space(s) for k, s in self.task.observation_spec().items()})
        self.action_space = _space(self.task.action_spec())

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """A new episode: the scene of `options["scenario"]` (default: the last), round
        `options["round_index"]`, seeded by `seed`. A seed names one scene: round 0 unless the options
        say another; without a seed, the next round with the scenario's own seed."""
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(OPTIONS))
        if unknown:
            raise ConfigError(f"reset(options=...) keys {unknown} are not known; use {list(OPTIONS)}")
        round_index = options.get("round_index", 0 if seed is not None else None)
        step = self.task.reset(scenario=options.get("scenario"), round_index=round_index, seed=seed)
        return step.observation, {}

    def step(self, action: np.ndarray) -> tuple[dict[str, np.ndarray], float, bool, bool, dict[str, Any]]:
        """Executes the 7-DoF grasp `action`; info["outcome"] is the attempt's outcome."""
        step = self.task.step(action)
        record = self.task.last_record
        terminated = step.last() and step.discount == 0.0
        truncated = step.last() and not terminated
        info = {"outcome": record.outcome.value if record else None}
        return step.observation, float(step.reward), terminated, truncated, info

    def close(self) -> None:
        self.task.close()
