"""The clearing task as a `dm_env.Environment`, for closed-loop policies in the benchmark's cell.

After dm-control's conventions: `observation_spec()` / `action_spec()` describe dicts and arrays,
`reset()` and `step()` return `TimeStep`s. An episode is one round of a scenario group, exactly as
the benchmark runs it (`ssargsim.bench.episode.ClearingEpisode`: the same seeded pile, captures,
executor and settling).

Observation (dict):
  rgb            (H, W, 3) uint8, the D435i colour image (1280 x 720 by default)
  depth          (H, W) float32, the robust depth (Eq. 1), metres along the optical axis, 0 = none
  K              (3, 3) float64, intrinsics (pixels)
  T_base_camera  (4, 4) float64, the camera pose in the robot base frame (metres)
  segmentation   (H, W) int32 object ids, 0 = none: only with `TaskConfig.ground_truth`
Action: (7,) float64, the paper's 7-DoF grasp (x, y, z, Rx, Ry, Rz, w) in the base frame: TCP
  position (m), axis-angle of the gripper frame (rad; z = approach, x = closing), opening (m).
Reward: 1 for a successful grasp (the object reaches the bin), else 0. Discount 1, and 0 on the
  last step of an episode that terminated (table cleared, nothing left in play, physics error);
  an episode cut by the attempt budget or the failure limit is a truncation (discount 1).
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_env import specs

from ssargsim.bench.episode import ClearingEpisode
from ssargsim.bench.records import AttemptRecord
from ssargsim.env.config import TaskConfig
from ssargsim.errors import ConfigError, InputError
from ssargsim.grasp import Grasp
from ssargsim.outcomes import Outcome
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.robot import GRIPPER_MAX_WIDTH
from ssargsim.sim.scenario import Scenario, load_scenario

TERMINAL = ("cleared", "no_objects_in_play", "physics_error")
"""End reasons that terminate an episode; the others (budget, consecutive_failures) truncate it."""
POSITION_BOUND_M = 2.0
"""|x|, |y|, |z| of an action's TCP (m): far beyond the UR5e's reach, only to catch nonsense."""


class ClearingTask(dm_env.Environment):
    """Clear the table, one 7-DoF grasp per step. `reset(scenario=, round_index=, seed=)` picks the
    scene (default: the scenario's next round, its own seed); `last_record` is the last attempt's
    benchmark record (outcome, collisions, disturbance, ...)."""

    def __init__(self, config: TaskConfig = TaskConfig(), library: ObjectLibrary | None = None) -> None:
        self.config = config
        self._library = library or ObjectLibrary.load()
        self._scenario = load_scenario(config.scenario)
        self._next_round = 0
        self._episode: ClearingEpisode | None = None
        self._capture = None
        self._done = True
        self.last_record: AttemptRecord | None = None
        camera = config.harness.cell.camera
        self._shape = (camera.height, camera.width)

    @property
    def episode(self) -> ClearingEpisode | None:
        """The round in play (its cell, remaining objects and records), None before the first reset."""
        return self._episode

    def reset(self, scenario: str | Scenario | None = None, round_index: int | None = None,
              seed: int | None = None) -> dm_env.TimeStep:
        """A new episode: round `round_index` (default: the next) of `scenario` (default: the
        config's, or the last reset's) with `seed` (default: the scenario's)."""
        if scenario is not None:
            self._scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
            self._next_round = 0
        if round_index is not None:
            if isinstance(round_index, bool) or not isinstance(round_index, int) or round_index < 0:
                raise ConfigError(f"reset(round_index={round_index!r}): give an integer >= 0")
            self._next_round = round_index
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int) or seed < 0):
            raise ConfigError(f"reset(seed={seed!r}): give an integer >= 0")
        self.close()
        self._episode = ClearingEpisode(self._scenario, self._next_round, self._scenario.seed if seed is None else seed,
                                        self.config.harness, self._library)
        self._next_round += 1
        self._done = False
        self.last_record = None
        return dm_env.restart(self._observe())

    def step(self, action: np.ndarray) -> dm_env.TimeStep:
        """Executes the grasp `action` (see the module doc); a step after the last one resets."""
        if self._done:
            return self.reset()
        grasp = action_to_grasp(action)
        self.last_record = self._episode.attempt([grasp], self._capture, planner="agent", privileged=False)
        reward = float(self.last_record.outcome is Outcome.SUCCESS)
        end = self._episode.end_reason()
        if end is None:
            return dm_env.transition(reward, self._observe())
        self._done = True
        observation = self._observe()
        return dm_env.termination(reward, observation) if end in TERMINAL else dm_env.truncation(reward, observation)

    def _observe(self) -> dict[str, np.ndarray]:
        self._capture, _ = self._episode.capture()
        capture = self._capture
        observation = {"rgb": capture.rgb, "depth": capture.depth.astype(np.float32), "K": np.asarray(capture.K, float),
                       "T_base_camera": np.asarray(capture.T_base_camera, float)}
        if self.config.ground_truth:
            remaining = np.isin(capture.segmentation, list(self._episode.remaining))
            observation["segmentation"] = np.where(remaining, capture.segmentation, 0).astype(np.int32)
        return observation

    def observation_spec(self) -> dict[str, specs.Array]:
        h, w = self._shape
        spec = {
            "rgb": specs.Array((h, w, 3), np.uint8, "rgb"),
            "depth": specs.Array((h, w), np.float32, "depth"),
            "K": specs.Array((3, 3), np.float64, "K"),
            "T_base_camera": specs.Array((4, 4), np.float64, "T_base_camera"),
        }
        if self.config.ground_truth:
            spec["segmentation"] = specs.Array((h, w), np.int32, "segmentation")
        return spec

    def action_spec(self) -> specs.BoundedArray:
        b, pi = POSITION_BOUND_M, np.pi
        return specs.BoundedArray((7,), np.float64, minimum=[-b, -b, -b, -pi, -pi, -pi, 0.0],
                                  maximum=[b, b, b, pi, pi, pi, GRIPPER_MAX_WIDTH], name="grasp_7dof")

    def close(self) -> None:
        if self._episode is not None:
            self._episode.close()
            self._episode = None


def action_to_grasp(action: Any) -> Grasp:
    """The 7-vector (x, y, z, Rx, Ry, Rz, w) as a `Grasp`; InputError if it is not one."""
    vector = np.asarray(action, dtype=float)
    if vector.shape != (7,) or not np.all(np.isfinite(vector)):
        raise InputError(f"an action is a finite (7,) vector (x, y, z, Rx, Ry, Rz, w); got shape {vector.shape}")
    if not 0.0 <= vector[6] <= GRIPPER_MAX_WIDTH:
        raise InputError(f"action width {vector[6]:.4f} m is outside [0, {GRIPPER_MAX_WIDTH}] m (the 2F-85's stroke)")
    if np.abs(vector[:3]).max() > POSITION_BOUND_M:
        raise InputError(f"action position {vector[:3].round(3).tolist()} m is beyond {POSITION_BOUND_M} m of the base")
    return Grasp(tuple(vector[:3]), tuple(vector[3:6]), float(vector[6]), quality=1.0)
