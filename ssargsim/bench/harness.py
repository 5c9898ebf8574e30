"""The closed-loop clearing harness: capture -> plan -> execute -> settle -> score, until the
table is clear.

A run writes, in its output folder, as it happens:
    attempts.jsonl   one `AttemptRecord` per line (flushed and fsynced at once)
    rounds.jsonl     one `RoundRecord` per finished round
    summary.json/.md the metrics (ssargsim.bench.metrics) over the finished rounds
    objects.md       per object: rounds, successes, failed attempts aimed at it, lost, left
    run.json         config (cell, camera, executor, generation), planner, its privileges and
                     the digests of its weights files, seeds, every commit the run ran under,
                     versions
Re-running the same command on the same folder resumes: finished rounds are kept, the round in
flight when a run died is redone from scratch. Each round depends only on (scenario, round,
seed), never on the worker that ran it. A folder is resumed only with the configuration and
the weights it was started with (a run recorded before weights were recorded is not checked for
them).

What a planner gets is decided here: the observation holds the images, K and T_base_camera;
ground truth and simulator rollouts only for the privileges the planner declares
(`ssargsim.planning.observation`). The target of every executed grasp is resolved here from
ground truth, in the same way for every planner; a planner's own `Grasp.target` is ignored.
"""

from __future__ import annotations

import json
import multiprocessing
import os
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
from tqdm import tqdm

from ssargsim.bench import metrics
from ssargsim.bench.candidates import Candidates
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.distributed import ray_rounds
from ssargsim.bench.episode import ClearingEpisode, resolve_target
from ssargsim.provenance import file_digest, provenance
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.control.executor import Executor
from ssargsim.errors import SsargsimError
from ssargsim.grasp import Grasp
from ssargsim.outcomes import Outcome
from ssargsim.parallel import check_executor, start_worker_process
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Feedback, GroundTruth, Observation, Privilege
from ssargsim.planning.registry import make_planner, planner_factory, privileges, weights_files
from ssargsim.sim.camera import Capture
from ssargsim.sim.cell import Cell
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario


@dataclass(frozen=True)
class RoundResult:
    attempts: list[AttemptRecord]
    record: RoundRecord


def planner_context(config: HarnessConfig) -> PlannerContext:
    """The context planners are built with: the run's cell, camera and executor settings."""
    return PlannerContext(
        cell=config.cell, opening_margin=config.executor.width_margin,
        pregrasp_distance=config.executor.pregrasp_distance, precision=config.precision,
        grasp_weights=config.grasp_weights,
    )


class Rollouts:
    """Privilege.SIMULATOR: a candidate grasp rolled out on a copy of the current state.

    The cell is restored bit for bit afterwards, so the real attempt that follows is unaffected.
    """

    def __init__(self, cell: Cell, executor: Executor, capture: Capture, remaining: set[int]) -> None:
        self._cell, self._executor, self._capture, self._remaining = cell, executor, capture, remaining
        self._saved = mujoco.MjData(cell.model)
        self.count = 0

    def try_grasp(self, grasp: Grasp) -> str:
        """The outcome value the grasp would have now."""
        m, d = self._cell.model, self._cell.data
        mujoco.mj_copyData(self._saved, m, d)
        try:
            target = resolve_target(grasp, self._capture, self._remaining)
            outcome = self._executor.execute(grasp, target).outcome
        finally:
            mujoco.mj_copyData(d, m, self._saved)
        self.count += 1
        return Outcome(outcome).value


def make_observation(
    capture: Capture, cell: Cell, remaining: Iterable[int], granted: frozenset[Privilege],
    simulator: Rollouts | None = None,
) -> Observation:
    """What a planner sees of a capture: the sensors, and the ground truth / simulator it is granted."""
    truth = None
    if Privilege.GROUND_TRUTH in granted:
        poses = cell.object_poses()
        ids = tuple(sorted(remaining))
        truth = GroundTruth(
            segmentation=capture.segmentation,
            object_ids=ids,
            object_names={k: cell.objects[k - 1].asset.name for k in ids},
            object_poses={k: poses[k - 1].copy() for k in ids},
        )
    return Observation(
        rgb=capture.rgb, depth=capture.depth, K=capture.K, T_base_camera=capture.T_base_camera,
        workspace_center=cell.config.workspace_center, workspace_half_extents=cell.config.workspace_half_extents,
        privileged_ground_truth=truth,
        privileged_simulator=simulator if Privilege.SIMULATOR in granted else None,
    )


def run_round(
    scenario: Scenario,
    round_index: int,
    seed: int,
    planner_name: str,
    config: HarnessConfig = HarnessConfig(),
    library: ObjectLibrary | None = None,
    on_attempt: Callable[[AttemptRecord], None] | None = None,
    video_dir: Path | None = None,
) -> RoundResult:
    """Generates round `round_index`, clears it with the planner, and returns its records."""
    planner = make_planner(planner_name, planner_context(config))
    granted = privileges(planner)
    privileged = bool(granted)
    with ClearingEpisode(scenario, round_index, seed, config, library, video_dir) as episode:
        while (end_reason := episode.end_reason()) is None:
            capture, capture_time = episode.capture()
            simulator = (Rollouts(episode.cell, episode.executor, capture, episode.remaining)
                         if Privilege.SIMULATOR in granted else None)
            observation = make_observation(capture, episode.cell, episode.remaining, granted, simulator)
            candidates = Candidates.plan(planner, observation)
            record = episode.attempt(candidates, capture, planner=planner_name, privileged=privileged,
                                     capture_time_s=capture_time)
            if hasattr(planner, "feedback"):
                planner.feedback(Feedback(
                    attempt=record.attempt, grasp=candidates.drawn[record.candidates_tried - 1] if record.executed else None,
                    success=record.outcome is Outcome.SUCCESS,
                    record=json.loads(record.to_json()) if Privilege.GROUND_TRUTH in granted else None,
                ))
            if on_attempt:
                on_attempt(record)
        return RoundResult(episode.attempts, episode.round_record(planner_name, privileged, end_reason))


def _round_job(args: tuple) -> RoundResult:
    scenario, round_index, seed, planner_name, config, video_dir = args
    return run_round(scenario, round_index, seed, planner_name, config, video_dir=video_dir)


class RunFolder:
    """The files of one run; appends are flushed and fsynced so a kill loses at most a round."""

    def __init__(self, out: Path):
        self.out = Path(out)
        if self.out.exists() and not self.out.is_dir():
            raise SsargsimError(f"--out {self.out} is a file; give a folder path")
        self.out.mkdir(parents=True, exist_ok=True)
        self.attempts_path = self.out / "attempts.jsonl"
        self.rounds_path = self.out / "rounds.jsonl"

    @staticmethod
    def _lines(path: Path) -> list[str]:
        if not path.exists():
            return []
        lines = []
        for line in path.read_text().splitlines():
            try:
                json.loads(line)
            except json.JSONDecodeError:
                break  # a line cut by a kill: everything after it is from the round in flight
            lines.append(line)
        return lines

    def finished_rounds(self) -> list[RoundRecord]:
        return [RoundRecord.from_json(line) for line in self._lines(self.rounds_path)]

    def attempts(self) -> list[AttemptRecord]:
        return [AttemptRecord.from_json(line) for line in self._lines(self.attempts_path)]

    def drop_unfinished(self) -> None:
        """Keeps only the attempt lines of finished rounds (the round in flight is redone)."""
        rounds = self.finished_rounds()
        done = {r.key for r in rounds}
        keep = [a for a in self.attempts() if (a.scenario, a.round) in done]
        for path, records in ((self.attempts_path, keep), (self.rounds_path, rounds)):
            tmp = path.with_suffix(".tmp")
            tmp.write_text("".join(r.to_json() + "\n" for r in records))
            os.replace(tmp, path)

    @staticmethod
    def _append(path: Path, line: str) -> None:
        with path.open("a") as handle:
            handle.write(line + "\n")
            handle.flush()
            os.fsync(handle.fileno())

    def append_attempt(self, record: AttemptRecord) -> None:
        self._append(self.attempts_path, record.to_json())

    def append_round(self, record: RoundRecord) -> None:
        self._append(self.rounds_path, record.to_json())

    def write_summary(self, planner: str | None = None) -> dict:
        """summary.json and summary.md over the finished rounds (attempts of unfinished ones are left out)."""
        rounds = sorted(self.finished_rounds(), key=lambda r: r.key)
        done = {r.key for r in rounds}
        attempts = sorted(
            (a for a in self.attempts() if (a.scenario, a.round) in done), key=lambda a: (a.scenario, a.round, a.attempt)
        )
        summary = metrics.summarize(attempts, rounds)
        summary["planner"] = planner
        summary["note"] = metrics.HEADLINE_NOTE
        summary["by_scenario"] = metrics.summarize_by_scenario(attempts, rounds)
        summary["table"] = metrics.markdown_table(summary["by_scenario"], planner)
        summary["by_object"] = metrics.summarize_by_object(attempts, rounds)
        (self.out / "objects.md").write_text(metrics.object_table(summary["by_object"]))
        tmp = self.out / "summary.json.tmp"
        tmp.write_text(json.dumps(summary, indent=1))
        os.replace(tmp, self.out / "summary.json")
        (self.out / "summary.md").write_text(summary["table"])
        return summary


def _config_dict(config: HarnessConfig) -> dict:
    return json.loads(json.dumps(asdict(config), default=str))


_SCENARIO_DEFAULTS = Scenario(name="", source="", arrangement="", counts=(), rounds=0, seed=0).to_dict()


def _with_defaults(defaults: dict, recorded: dict) -> dict:
    """`recorded` with the keys of `defaults` it lacks, at any depth of nested settings."""
    return {**defaults, **{k: _with_defaults(defaults[k], v) if isinstance(v, dict) and isinstance(defaults.get(k), dict)
                           else v for k, v in recorded.items()}}


def _recorded_config(run_config: dict) -> dict:
    """A run.json's `config`, with the harness settings (at any depth, e.g. a generation setting)
    and scenario keys added since it was written at their defaults (a run recorded before a
    setting existed ran as its default)."""
    harness = _with_defaults(_config_dict(HarnessConfig()), run_config.get("harness", {}))
    scenarios = [{**_SCENARIO_DEFAULTS, **s} for s in run_config.get("scenarios", [])]
    return {**run_config, "harness": harness, "scenarios": scenarios}


def weights_record(planner: object) -> dict[str, dict[str, str]]:
    """The weights files a planner runs, by role: file name and SHA-256 of its bytes."""
    return {role: {"file": path.name, "sha256": file_digest(path)}
            for role, path in sorted(weights_files(planner).items())}


def run_benchmark(
    scenarios: list[Scenario],
    planner_name: str,
    out: Path,
    rounds: int | None = None,
    seed: int | None = None,
    workers: int = 1,
    config: HarnessConfig = HarnessConfig(),
    progress: bool = True,
    executor: str = "local",
    ray_address: str | None = None,
) -> dict:
    """Runs (or resumes) every round of the scenarios with one planner; returns the summary.

    `executor`: `local` (this process, or a pool of `workers` processes) or `ray` (Ray tasks on a
    local instance of `workers` CPUs, or on the cluster at `ray_address`; `ssargsim.bench.distributed`).
    """
    if workers < 1:
        raise SsargsimError(f"workers must be >= 1, got {workers}")
    check_executor(executor)  # fails before any file is written
    if rounds is not None and rounds < 1:
        raise SsargsimError(f"rounds must be >= 1, got {rounds}")
    if seed is not None and seed < 0:
        raise SsargsimError(f"seed must be >= 0, got {seed}")
    planner_factory(planner_name)  # fail early on an unknown planner, before any file is written
    planner = make_planner(planner_name, planner_context(config))
    granted = sorted(p.value for p in privileges(planner))
    folder = RunFolder(out)
    jobs = []
    for scenario in scenarios:
        n_rounds = scenario.rounds if rounds is None else rounds
        round_seed = scenario.seed if seed is None else seed
        jobs += [(scenario, k, round_seed) for k in range(n_rounds)]
    run_config = {
        "planner": planner_name,
        "privileged": bool(granted),
        "privileges": granted,
        "scenarios": [s.to_dict() for s in scenarios],
        "rounds": rounds,
        "seed": seed,
        "round_seeds": [{"scenario": s.name, "round": k, "seed": sd} for s, k, sd in jobs],
        "harness": _config_dict(config),
        "weights": weights_record(planner),
    }
    run_path = folder.out / "run.json"
    now = provenance()
    commits = []
    if run_path.exists():
        previous = json.loads(run_path.read_text())
        recorded = _recorded_config(previous.get("config") or {})
        if recorded.get("weights", run_config["weights"]) != run_config["weights"]:
            raise SsargsimError(
                f"{folder.out} holds a run of {planner_name} with other weights (recorded "
                f"{recorded['weights']}, now {run_config['weights']}); finish it with the recorded "
                "weights (SSARGSIM_WEIGHTS_DIR), or choose another --out"
            )
        if {**recorded, "weights": run_config["weights"]} != run_config:
            raise SsargsimError(
                f"{folder.out} holds a run with a different configuration; resume it with the same "
                "command, or choose another --out"
            )
        commits = previous.get("commits", [])
    folder.drop_unfinished()
    done = {r.key for r in folder.finished_rounds()}
    pending = [job for job in jobs if (job[0].name, job[1]) not in done]
    if pending or not run_path.exists():  # a finished run keeps the provenance of the code that ran it
        if now["git"] not in commits:
            commits.append(now["git"])
        run_path.write_text(json.dumps({"config": run_config, "commits": commits, **now, "workers": workers,
                                           "executor": executor, "ray_address": ray_address}, indent=1))
    video_dir = folder.out / "videos" if config.video else None
    bar = tqdm(total=len(jobs), initial=len(jobs) - len(pending), unit="round", disable=not progress,
               desc=planner_name, dynamic_ncols=True)
    n_attempts = len(folder.attempts())

    def finish(result: RoundResult, stream_attempts: bool) -> None:
        if not stream_attempts:
            for record in result.attempts:
                folder.append_attempt(record)
        folder.append_round(result.record)
        folder.write_summary(planner_name)
        bar.update(1)

    def on_attempt(record: AttemptRecord) -> None:
        nonlocal n_attempts
        folder.append_attempt(record)
        n_attempts += 1
        bar.set_postfix(attempts=n_attempts, last=record.outcome.value)

    try:
        if executor == "ray":
            from ssargsim.perception.weights_file import weights_dir  # torch: only for the bundle's folder

            args = [(s, k, sd, planner_name, config, video_dir) for s, k, sd in pending]
            for result in ray_rounds(args, workers, ray_address, weights_dir()):
                n_attempts += len(result.attempts)
                bar.set_postfix(attempts=n_attempts)
                finish(result, stream_attempts=False)
        elif workers <= 1:
            for scenario, k, round_seed in pending:
                bar.set_description(f"{planner_name} {scenario.name} r{k}")
                finish(run_round(scenario, k, round_seed, planner_name, config, on_attempt=on_attempt,
                                 video_dir=video_dir), stream_attempts=True)
        else:
            context = multiprocessing.get_context("spawn")
            with context.Pool(workers, initializer=start_worker_process, initargs=(workers,)) as pool:
                args = [(s, k, sd, planner_name, config, video_dir) for s, k, sd in pending]
                for result in pool.imap_unordered(_round_job, args):
                    n_attempts += len(result.attempts)
                    bar.set_postfix(attempts=n_attempts)
                    finish(result, stream_attempts=False)
    finally:
        bar.close()
    return folder.write_summary(planner_name)
