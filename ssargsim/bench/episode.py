"""One round of the clearing task, attempt by attempt: the cell, its camera and executor, and the
bookkeeping of what is left, binned and lost.

`run_round` (the harness) and the dm_env task (`ssargsim.env`) both drive a round through this
class, so an agent stepping the task meets exactly the benchmark's scenes, captures, execution,
settling and records: capture -> (the caller plans) -> attempt -> ... until `end_reason()` says why
the round is over.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from ssargsim import seeding
from ssargsim.bench.candidates import Candidates
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.bench.video import RoundRecorder
from ssargsim.control.executor import ExecutionResult, Executor
from ssargsim.geometry import transform_points
from ssargsim.grasp import Grasp
from ssargsim.outcomes import Outcome
from ssargsim.planning.pointcloud import depth_to_points
from ssargsim.planning.strategy import object_heights
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig, Capture
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario
from ssargsim.sim.scenes import build_cell, contact_graph, generate_scene
from ssargsim.sim.settle import settle


def resolve_target(grasp: Grasp, capture: Capture, remaining: Iterable[int], window: int = 15) -> int | None:
    """The object a grasp is aimed at, from ground truth: the most frequent remaining object id
    in a `window`-pixel square of the segmentation around the TCP's projection; None if none.

    Used for every planner; `grasp.target` is ignored.
    """
    remaining = set(remaining)
    T_camera_base = np.linalg.inv(capture.T_base_camera)
    p = transform_points(T_camera_base, np.asarray(grasp.position, dtype=float)[None, :])[0]
    if p[2] <= 0:
        return None
    u = int(round(capture.K[0, 0] * p[0] / p[2] + capture.K[0, 2]))
    v = int(round(capture.K[1, 1] * p[1] / p[2] + capture.K[1, 2]))
    h, w = capture.segmentation.shape
    patch = capture.segmentation[max(0, v - window) : min(h, v + window + 1), max(0, u - window) : min(w, u + window + 1)]
    ids, counts = np.unique(patch, return_counts=True)
    keep = [(int(c), int(i)) for i, c in zip(ids, counts) if int(i) in remaining]
    return max(keep)[1] if keep else None


def height_ranks(capture: Capture, remaining: Iterable[int], stride: int = 2) -> dict[int, int]:
    """Ground truth: each visible remaining object's place by height (0 = the highest), from the
    noise-free depth and the segmentation, heights as the collision-free strategy measures them
    (`strategy.object_heights`, base frame, m). Objects with no visible pixel are left out."""
    labels = capture.segmentation[::stride, ::stride]
    points = depth_to_points(capture.depth_true, capture.K, capture.T_base_camera, stride,
                             where=np.isin(capture.segmentation, list(remaining)))
    heights = object_heights(points, labels, remaining)
    order = sorted(heights, key=lambda k: -heights[k])
    return {object_id: rank for rank, object_id in enumerate(order)}


_GRIP_FIELDS = ("touched_before_close", "fingers_on_target", "fingers_pinching", "closed_gap_m")


def _grip(result: ExecutionResult | None) -> dict[str, object]:
    """The record's grip fields from an executed attempt whose fingers closed (None: unmeasured)."""
    if result is None:
        return dict.fromkeys(_GRIP_FIELDS)
    return {name: getattr(result, name) for name in _GRIP_FIELDS}


class ClearingEpisode:
    """Round `round_index` of a scenario (objects in metres, the base frame), built and settled.

    `attempt` executes a planner's grasps (the first reachable one of the first
    `config.max_candidates`), settles the pile and returns the attempt's record; the caller adds
    the planning fields it measured. Close it (or use it as a context manager) to free the renderer.
    """

    def __init__(self, scenario: Scenario, round_index: int, seed: int, config: HarnessConfig = HarnessConfig(),
                 library: ObjectLibrary | None = None, video_dir: Path | None = None) -> None:
        start = time.perf_counter()
        self.scenario, self.round_index, self.seed, self.config = scenario, round_index, seed, config
        library = library or ObjectLibrary.load(extra_roots=[Path(p) for p in scenario.extra_objects])
        self.scene = generate_scene(scenario, round_index, library, seed=seed, cell_config=config.cell,
                                    config=config.generation)
        self.generation_time_s = time.perf_counter() - start
        self.cell = build_cell(self.scene, library, config.cell)
        self.rig = CameraRig(self.cell.model, self.cell.camera_id, config.cell.camera, self.cell.geom_object_id)
        self.executor = Executor(self.cell, config.executor)
        self.recorder = (RoundRecorder(self.cell, video_dir, f"{scenario.name}_r{round_index:02d}", config)
                         if video_dir else None)
        self.names = {o.id: o.name for o in self.scene.objects}
        self.remaining = set(self.names)
        self.lost: set[int] = set()
        self.binned: set[int] = set()
        self.attempts: list[AttemptRecord] = []
        self.budget = scenario.attempt_budget_factor * len(self.names)
        self._consecutive_failures = 0
        self._physics_error = False
        self._start = start

    def __enter__(self) -> ClearingEpisode:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self.rig.close()
        if self.recorder:
            self.recorder.close()

    def end_reason(self) -> str | None:
        """Why the round is over (`cleared`, `no_objects_in_play`, `budget`, `consecutive_failures`,
        `physics_error`), or None while it goes on."""
        if self._physics_error:
            return "physics_error"
        if not self.remaining:
            return "cleared" if not self.lost else "no_objects_in_play"
        if len(self.attempts) >= self.budget:
            return "budget"
        limit = self.scenario.consecutive_failure_limit
        if limit and self._consecutive_failures >= limit:
            return "consecutive_failures"
        return None

    def capture(self) -> tuple[Capture, float]:
        """The D435i capture of the next attempt (seeded by scenario seed, round and attempt) and the
        wall time (s) of its sensor part (`CameraRig.capture_timed`)."""
        index = len(self.attempts)
        rng = seeding.rng(Stream.CAPTURE, self.seed, self.round_index, index)
        capture, capture_time = self.rig.capture_timed(self.cell.data, rng)
        if self.recorder:
            self.recorder.key_frame(self.cell.data, index, "before")
        return capture, capture_time

    def attempt(self, grasps: Candidates | Sequence[Grasp], capture: Capture, **measured: object) -> AttemptRecord:
        """Executes the first reachable of the grasps, drawn best first, settles, and records the attempt.

        `grasps`: a planner's `Candidates` (their planner error, planning time and the stage times
        of the grasp executed go into the record) or a list. `measured`: the caller's fields of the
        record (planner, privileged, capture_time_s, ...).
        """
        candidates = grasps if isinstance(grasps, Candidates) else Candidates(grasps)
        index = len(self.attempts)
        cell, config = self.cell, self.config
        result: ExecutionResult | None = None
        grasp: Grasp | None = None
        target: int | None = None
        tried = skipped = 0
        execution_time = ik_time = 0.0
        callback = self.recorder.frame_callback(index) if self.recorder else None
        in_play = set(self.remaining)
        ranks = height_ranks(capture, in_play)
        _, below, _ = contact_graph(cell)
        for grasp in candidates.draw(config.max_candidates):
            tried += 1
            target = resolve_target(grasp, capture, self.remaining)
            result = self.executor.execute(grasp, target, frame_callback=callback)
            execution_time += result.execution_time_s
            ik_time += result.ik_time_s
            if result.outcome != Outcome.UNREACHABLE:
                break
            skipped += 1
        outcome = Outcome.NO_GRASP if result is None else Outcome(result.outcome)
        executed = outcome not in (Outcome.NO_GRASP, Outcome.UNREACHABLE)
        new_bin = set(result.in_bin) & self.remaining if executed else set()
        new_lost = set(result.lost) & self.remaining if executed else set()
        settled, settle_time = True, 0.0
        if outcome is Outcome.PHYSICS_ERROR:
            self.executor.recover()
        elif executed:
            settling = settle(cell, config.settle, objects=self.remaining - new_bin - new_lost)
            settle_time, settled = settling.sim_time_s, settling.settled
            new_lost |= self._lost_now(self.remaining - new_bin - new_lost)
        self.remaining -= new_bin | new_lost
        self.lost |= new_lost
        self.binned |= new_bin
        displacement = {}
        if executed and result.displacement_m:
            displacement = {k: v for k, v in result.displacement_m.items() if k in self.remaining and k != target}
        disturbance = None if outcome is Outcome.PHYSICS_ERROR else (
            float(np.mean(list(displacement.values()))) if displacement else 0.0
        )
        record = AttemptRecord(
            scenario=self.scenario.name, round=self.round_index, seed=self.seed, attempt=index, outcome=outcome,
            target=target if executed else None, target_name=self.names.get(target) if executed else None,
            target_height_rank=ranks.get(target) if executed else None,
            target_load=tuple(sorted(k for k in in_play if target in below[k])) if executed else (),
            grasp=grasp.to_dict() if grasp is not None else None,
            candidates=candidates.offered, candidates_tried=tried, candidates_skipped=skipped,
            planner_error=candidates.error, planning_time_s=candidates.seconds,
            response_timing_s=candidates.timing(tried - 1),
            error=result.error if result is not None else None,
            lifted=tuple(result.lifted) if executed else (), binned=tuple(sorted(new_bin)),
            lost=tuple(sorted(new_lost)),
            collisions=result.collisions if executed else 0,
            collided=tuple(result.collided) if executed else (),
            table_contact=bool(result.table_contact) if executed else False,
            **_grip(result if executed and outcome is not Outcome.PHYSICS_ERROR else None),
            displacement_m=displacement, disturbance_m=disturbance, remaining=len(self.remaining),
            settled=settled, settle_time_s=settle_time, sim_time_s=result.sim_time_s if executed else 0.0,
            ik_time_s=ik_time, execution_time_s=execution_time, **measured,
        )
        self.attempts.append(record)
        self._consecutive_failures = 0 if outcome is Outcome.SUCCESS else self._consecutive_failures + 1
        self._physics_error = outcome is Outcome.PHYSICS_ERROR
        return record

    def _lost_now(self, ids: set[int]) -> set[int]:
        """Objects among `ids` now outside the work area (+ margin) or fallen off the table."""
        com = self.cell.data.xipos[self.cell.object_body_ids]
        cfg = self.config.executor
        return {k for k in ids
                if com[k - 1, 2] < cfg.lost_height or not self.cell.in_workspace(com[k - 1], cfg.workspace_margin)}

    def round_record(self, planner: str, privileged: bool, end_reason: str) -> RoundRecord:
        """The finished round's record."""
        names = self.names
        return RoundRecord(
            scenario=self.scenario.name, round=self.round_index, seed=self.seed, planner=planner, privileged=privileged,
            arrangement=self.scenario.arrangement, n_objects=len(names), objects=tuple(names[k] for k in sorted(names)),
            attempts=len(self.attempts), successes=sum(a.outcome is Outcome.SUCCESS for a in self.attempts),
            binned=tuple(sorted(self.binned)), lost=tuple(sorted(self.lost)), remaining=tuple(sorted(self.remaining)),
            cleared=len(self.binned) == len(names), end_reason=end_reason,
            unsettled_attempts=sum(not a.settled for a in self.attempts), scene_tries=self.scene.tries,
            scene={"pile": self.scene.digest, "stats": self.scene.stats, "graspable_poses": self.scene.graspable_poses,
                   "friction_scale": self.scene.friction_scale, "stacking": self.scene.stacking},
            generation_time_s=self.generation_time_s, wall_time_s=time.perf_counter() - self._start,
            torch_threads=sys.modules["torch"].get_num_threads() if "torch" in sys.modules else None,
        )

