"""The typed records of a run, and the only code that writes and reads them (JSON lines).

An `AttemptRecord` is one planning cycle that started while objects remained: capture, plan,
(maybe) execute, settle. A `RoundRecord` is one scene cleared (or given up). Both are frozen
dataclasses; `to_json` / `from_json` are exact inverses, and `from_json` rejects a malformed
line with a message naming the field.

Ids are the scene's object ids (1..N, their values in segmentation images). Lengths in metres,
times in seconds. Wall-clock times differ from run to run and are left out of ==;
`sim_time_s` and `settle_time_s` are simulated time.
"""

from __future__ import annotations

import json
import math
from dataclasses import MISSING, asdict, dataclass, field, fields
from typing import Any

from ssargsim.errors import MetricInputError
from ssargsim.outcomes import Outcome


@dataclass(frozen=True)
class AttemptRecord:
    """One planning cycle. See `ssargsim.outcomes.Outcome` for how each can end."""

    scenario: str
    round: int
    seed: int
    attempt: int
    """0-based index within the round."""
    planner: str
    privileged: bool
    """True if the planner declared any privilege (ground truth, simulator)."""
    outcome: Outcome
    target: int | None
    """The object the executed grasp was aimed at, resolved by the harness from ground truth in
    the same way for every planner (None: no object under the grasp, or nothing executed)."""
    target_name: str | None
    grasp: dict | None
    """The grasp executed, or for `unreachable` the last one tried (`Grasp.to_dict`); None for
    `no_grasp`."""
    candidates: int
    """Grasps the plan returned (a lazy plan, `ssargsim.bench.candidates`: the ones drawn)."""
    candidates_tried: int
    """Grasps handed to the executor, best first, until one was reachable."""
    candidates_skipped: int
    """Of those, the ones skipped as unreachable before one ran (all of them for `unreachable`)."""
    planner_error: str | None
    """Why the cycle is `no_grasp` when the planner raised or returned something else."""
    error: str | None
    """The executor's reason for `unreachable`, `transport_failed` or `physics_error`."""
    lifted: tuple[int, ...]
    binned: tuple[int, ...]
    """Objects that entered the bin during this attempt."""
    lost: tuple[int, ...]
    """Objects in play before the attempt that ended out of the work area or off the table."""
    collisions: int
    """Distinct non-target objects the robot touched before the fingers closed."""
    collided: tuple[int, ...]
    table_contact: bool
    displacement_m: dict[int, float]
    """Start-to-end displacement of every other object still in play after the attempt."""
    disturbance_m: float | None
    """Mean of `displacement_m` (0 if empty); None after a physics error."""
    remaining: int
    """Objects still in play after the attempt."""
    settled: bool
    """The pile came to rest before the next capture (False: flagged, see `settle_time_s`)."""
    settle_time_s: float
    """Simulated time the pile was given to come to rest after the attempt."""
    sim_time_s: float
    """Simulated time of the execution."""
    target_height_rank: int | None = None
    """Ground truth, recorded only: the target's place among the visible remaining objects by
    height at the capture (0 = the highest, as the collision-free strategy measures height); None
    when nothing was executed, the grasp met no object, or the target was hidden."""
    target_load: tuple[int, ...] = ()
    """Ground truth, recorded only: the remaining objects resting on the target at the capture."""
    touched_before_close: bool | None = None
    """The executor's record of the grip (`ExecutionResult`): the robot touched the target before
    the fingers closed. None when the fingers never closed (nothing executed, a physics error) and
    in runs written before the grip was recorded."""
    fingers_on_target: int | None = None
    """Fingers (0, 1, 2) touching the target when the close ended; None as above."""
    fingers_pinching: int | None = None
    """Of those, the ones pressing on it across the jaws (2: a pinch); None as above."""
    closed_gap_m: float | None = None
    """The pads' gap when the close ended (m); None as above."""
    capture_time_s: float = field(default=0.0, compare=False)
    """Wall time of the sensor's part of the capture: the RGB-D render and Eq. 1 over its frames
    (the ground-truth segmentation the harness renders beside it is not counted)."""
    planning_time_s: float = field(default=0.0, compare=False)
    """Wall time of `planner.plan` and of drawing the candidates tried from a lazy plan (including
    any privileged rollouts)."""
    ik_time_s: float = field(default=0.0, compare=False)
    execution_time_s: float = field(default=0.0, compare=False)
    """Wall time of the executor for the candidates tried (IK planning and physics)."""
    response_timing_s: dict[str, float] = field(default_factory=dict, compare=False)
    """The planner's own stage times (s) of this cycle, from `Grasp.info["timing"]` of the grasp
    executed (or the last tried) when it reports them (the cascade: segmentation, strategy,
    separation, grasp, pose and `response`, their sum: the paper's response time, from the frames
    to that grasp); empty otherwise."""

    @property
    def executed(self) -> bool:
        """True if the robot moved (every outcome but `no_grasp` and `unreachable`)."""
        return self.outcome not in (Outcome.NO_GRASP, Outcome.UNREACHABLE)

    def to_json(self) -> str:
        data = asdict(self)
        data["outcome"] = self.outcome.value
        data["displacement_m"] = {str(k): v for k, v in self.displacement_m.items()}
        return json.dumps(data)

    @staticmethod
    def from_json(line: str | dict) -> "AttemptRecord":
        data = _load(line, "attempt record")
        try:
            data["outcome"] = Outcome(data["outcome"])
        except (KeyError, ValueError):
            raise MetricInputError(
                f"attempt record has outcome {data.get('outcome')!r}; use one of {[o.value for o in Outcome]}"
            ) from None
        data["displacement_m"] = {int(k): float(v) for k, v in data.get("displacement_m", {}).items()}
        for key in ("lifted", "binned", "lost", "collided", "target_load"):
            data[key] = tuple(int(v) for v in data.get(key, ()))
        return _build(AttemptRecord, data, "attempt record")


@dataclass(frozen=True)
class RoundRecord:
    """One round: a scene and the attempts that cleared it (or not)."""

    scenario: str
    round: int
    seed: int
    planner: str
    privileged: bool
    arrangement: str
    n_objects: int
    """N_O: objects in the scene."""
    objects: tuple[str, ...]
    """Their names, by id (objects[k - 1] is id k)."""
    attempts: int
    """SG + FG of the round."""
    successes: int
    binned: tuple[int, ...]
    """Objects in the bin at the end (by a success or not)."""
    lost: tuple[int, ...]
    """Objects pushed out of the work area or off the table."""
    remaining: tuple[int, ...]
    """Objects left on the table when the round ended."""
    cleared: bool
    """Every object ended in the bin."""
    end_reason: str
    """`cleared`, `no_objects_in_play` (the rest were lost), `budget`, `consecutive_failures`
    or `physics_error`."""
    unsettled_attempts: int
    """Attempts after which the pile had not come to rest before the next capture."""
    scene_tries: int
    scene: dict
    """The scene's generation options and statistics (friction scale, graspable poses, ...) and
    `pile`, the digest of the settled pile (`Scene.digest`; absent in runs recorded before it)."""
    generation_time_s: float = field(default=0.0, compare=False)
    wall_time_s: float = field(default=0.0, compare=False)
    torch_threads: int | None = field(default=None, compare=False)
    """torch's thread count in the process that ran the round (the networks' share of the cores,
    which their times depend on); None when torch was not loaded there, or in runs written before it."""

    @property
    def key(self) -> tuple[str, int]:
        return self.scenario, self.round

    @property
    def scene_key(self) -> tuple[str, int, int]:
        """(group, round, seed): the scene the round ran on, the same in every run that ran it."""
        return self.scenario, self.round, self.seed

    def scene_mismatch(self, other: "RoundRecord") -> str | None:
        """Why `other`, a round on the same (group, round, seed), did not run on this round's scene
        (other objects, or another pile where both recorded one); None if it did, or cannot tell."""
        if other.objects != self.objects:
            return "other objects (another object library or scenario file)"
        mine, theirs = self.scene.get("pile"), other.scene.get("pile")
        if mine is not None and theirs is not None and mine != theirs:
            return f"another pile (digest {mine} against {theirs}: another scene generator or host)"
        return None

    def to_json(self) -> str:
        return json.dumps(asdict(self))

    @staticmethod
    def from_json(line: str | dict) -> "RoundRecord":
        data = _load(line, "round record")
        data["objects"] = tuple(data.get("objects", ()))
        for key in ("binned", "lost", "remaining"):
            data[key] = tuple(int(v) for v in data.get(key, ()))
        return _build(RoundRecord, data, "round record")


def _load(line: str | dict, what: str) -> dict[str, Any]:
    if isinstance(line, dict):
        return dict(line)
    try:
        data = json.loads(line)
    except json.JSONDecodeError as error:
        raise MetricInputError(f"{what} is not valid JSON ({error}): {line[:80]!r}") from None
    if not isinstance(data, dict):
        raise MetricInputError(f"{what} must be a JSON object, got {line[:80]!r}")
    return data


def _build(cls: type, data: dict[str, Any], what: str) -> Any:
    names = {f.name for f in fields(cls)}
    missing = [f.name for f in fields(cls) if f.name not in data and f.default is MISSING and f.default_factory is MISSING]
    unknown = sorted(set(data) - names)
    if missing or unknown:
        raise MetricInputError(
            f"{what} {data.get('scenario')!r} round {data.get('round')!r}: missing fields {missing}, "
            f"unknown fields {unknown}; was it written by another version of ssargsim?"
        )
    for f in fields(cls):
        value = data[f.name] if f.name in data else None
        if f.type in ("int",) and (isinstance(value, bool) or not isinstance(value, int) or value < 0):
            raise MetricInputError(f"{what} has {f.name}={value!r}; record a whole number >= 0")
        if f.type == "float" and value is not None and (
            isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0
        ):
            raise MetricInputError(f"{what} has {f.name}={value!r}; record a finite number >= 0")
    return cls(**data)

