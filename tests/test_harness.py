"""The clearing harness: records, resume, workers, what planners see, honest failure accounting."""

import hashlib
import json
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.episode import height_ranks
from ssargsim.bench.harness import Rollouts, RunFolder, make_observation, resolve_target, run_benchmark, run_round
from ssargsim.control.config import ExecutorConfig
from ssargsim.control.executor import Executor
from ssargsim.errors import PrivilegeError, SsargsimError, UnknownPlannerError
from ssargsim.geometry import backproject, transform_points
from ssargsim.grasp import Grasp
from ssargsim.outcomes import Outcome
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Privilege
from ssargsim.planning.registry import available_planners, make_planner, register_planner, weights_files
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import load_scenario_file
from ssargsim.sim.scenes import build_cell, generate_scene

SCENARIO = """
[groups.tiny-adjacent]
objects = ["gelatin_box", "tomato_soup_can", "a_lego_duplo", "rubiks_cube", "plum"]
arrangement = "adjacent"
counts = [2, 3]
rounds = 2
seed = 11
"""

DOWN = np.diag([1.0, -1.0, -1.0])
"""Gripper frame pointing straight down (z = approach)."""


def _strip(record):
    """A record as a dict without its wall-clock timings (they differ from run to run)."""
    data = json.loads(record.to_json()) if hasattr(record, "to_json") else record
    return {k: v for k, v in data.items() if not k.endswith("time_s") or k in ("sim_time_s", "settle_time_s")}


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes") / "tiny.toml"
    path.write_text(SCENARIO)
    return load_scenario_file(path)["tiny-adjacent"]


@pytest.fixture(scope="module")
def reference(scenario, tmp_path_factory):
    out = tmp_path_factory.mktemp("ref")
    summary = run_benchmark([scenario], "oracle", out, progress=False)
    return out, summary


@register_planner("test-nothing")
class Nothing:
    def plan(self, observation):
        return []


@register_planner("test-raises")
class Raises:
    def plan(self, observation):
        raise RuntimeError("my planner has a bug")


@register_planner("test-weighted")
class Weighted:
    """Plans nothing, with a network file (`WEIGHTS`, set by the test)."""

    WEIGHTS = None

    @property
    def weights(self):
        return {"grasp": Weighted.WEIGHTS}

    def plan(self, observation):
        return []


@register_planner("test-chooses-weights")
class ChoosesWeights:
    """Plans nothing, with the run's grasp weights (a file) in place of its own (`Weighted.WEIGHTS`)."""

    def __init__(self, context: PlannerContext):
        self.path = Path(context.chosen_grasp_weights(Weighted.WEIGHTS))

    @property
    def weights(self):
        return {"grasp": self.path}

    def plan(self, observation):
        return []


@register_planner("test-bare-table")
class BareTable:
    """Aims at an empty corner of the work area, and claims object 1 as its target."""

    def __init__(self, context: PlannerContext):
        self.context = context
        self.feedback_seen = []

    def plan(self, observation):
        (cx, cy), (hx, hy) = observation.workspace_center, observation.workspace_half_extents
        return [Grasp.from_pose(np.array([cx - hx + 0.03, cy + hy - 0.03, 0.02]), DOWN, 0.04, target=1)]

    def feedback(self, feedback):
        assert feedback.record is None  # not privileged: no ids, no displacement
        self.feedback_seen.append(feedback)


@register_planner("test-lazy")
class Lazy:
    """A lazy plan: an unreachable grasp, then BareTable's, then a bug the executor never reaches."""

    def __init__(self, context: PlannerContext):
        self.bare = BareTable(context)

    def plan(self, observation):
        yield Grasp.from_pose(np.array([3.0, 3.0, 0.5]), DOWN, 0.04, info={"timing": {"response": 0.1}})
        (grasp,) = self.bare.plan(observation)
        yield Grasp(grasp.position, grasp.rotvec, grasp.width, info={"timing": {"response": 0.2}})
        raise RuntimeError("drawn too far")

    def feedback(self, feedback):
        assert feedback.grasp.info["timing"] == {"response": 0.2}  # the grasp executed


@register_planner("test-lazy-breaks")
class LazyBreaks:
    def plan(self, observation):
        yield Grasp.from_pose(np.array([3.0, 3.0, 0.5]), DOWN, 0.04)
        raise RuntimeError("the second grasp failed")


@register_planner("test-peeks")
class Peeks:
    def plan(self, observation):
        return [] if observation.segmentation is None else []


def test_run_writes_every_file(reference):
    out, summary = reference
    for name in ("attempts.jsonl", "rounds.jsonl", "summary.json", "summary.md", "run.json"):
        assert (out / name).is_file(), name
    attempts, rounds = RunFolder(out).attempts(), RunFolder(out).finished_rounds()
    assert len(rounds) == 2 and summary["n_objects"] == 5
    assert len({r.scene["pile"] for r in rounds}) == 2  # each round records its own pile's digest
    assert summary["attempts"] == len(attempts) == summary["successes"] + summary["failures"]
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["planner"] == "oracle" and run["config"]["privileged"] is True
    assert run["config"]["privileges"] == ["ground_truth", "simulator"]
    assert set(run["config"]["harness"]) >= {"cell", "executor", "generation"}
    assert "camera" in run["config"]["harness"]["cell"]
    assert run["commits"] and run["commits"][-1]["commit"] and run["versions"]["mujoco"]
    assert summary["privileged"] is True and "PRIVILEGED" in (out / "summary.md").read_text()
    assert all(a.privileged for a in attempts) and all(a.settled for a in attempts)


def test_oracle_clears_the_tiny_rounds(reference):
    _, summary = reference
    assert summary["declutter_rate"] == 1.0 and summary["completion_rate"] >= 0.8


def test_resume_after_a_kill_gives_the_same_summary(scenario, reference, tmp_path):
    ref_out, ref_summary = reference
    folder = RunFolder(tmp_path)
    ref_attempts, ref_rounds = RunFolder(ref_out).attempts(), RunFolder(ref_out).finished_rounds()
    folder.append_round(ref_rounds[0])
    for a in ref_attempts:
        if a.round == 0:
            folder.append_attempt(a)
    folder.append_attempt(next(a for a in ref_attempts if a.round == 1))
    with folder.attempts_path.open("a") as handle:
        handle.write('{"scenario": "tiny-adj')  # the line being written when SIGKILL came
    (tmp_path / "run.json").write_text((ref_out / "run.json").read_text())
    summary = run_benchmark([scenario], "oracle", tmp_path, progress=False)
    drop = ("mean_planning_time_s", "median_planning_time_s", "mean_execution_time_s", "cycle_time_median_s",
            "capture_time_median_s", "execution_time_median_s", "by_scenario", "table")
    assert {k: v for k, v in summary.items() if k not in drop} == {k: v for k, v in ref_summary.items() if k not in drop}
    assert [_strip(a) for a in RunFolder(tmp_path).attempts()] == [_strip(a) for a in ref_attempts]


def test_finished_run_is_not_redone_and_keeps_its_provenance(scenario, reference):
    out, _ = reference
    before = (out / "attempts.jsonl").read_text()
    run = json.loads((out / "run.json").read_text())
    run["commits"].insert(0, {"commit": "0" * 40, "dirty": False})  # as if run under another commit
    run["workers"] = 7
    (out / "run.json").write_text(json.dumps(run))
    run_benchmark([scenario], "oracle", out, progress=False)
    assert (out / "attempts.jsonl").read_text() == before
    assert json.loads((out / "run.json").read_text()) == run  # nothing ran: commits and workers as they were


def test_results_do_not_depend_on_workers(scenario, reference, tmp_path):
    ref_out, _ = reference
    run_benchmark([scenario], "oracle", tmp_path, workers=2, progress=False)
    key = lambda a: (a["round"], a["attempt"])  # noqa: E731
    mine = sorted((_strip(a) for a in RunFolder(tmp_path).attempts()), key=key)
    ref = sorted((_strip(a) for a in RunFolder(ref_out).attempts()), key=key)
    assert mine == ref


def test_a_run_recorded_before_a_setting_existed_resumes_at_its_default(scenario, reference):
    out, _ = reference
    before = (out / "attempts.jsonl").read_text()
    run = json.loads((out / "run.json").read_text())
    del run["config"]["harness"]["precision"]  # as a run.json written before `precision` existed
    del run["config"]["scenarios"][0]["stacking"]  # ... and before the scenario key `stacking`
    del run["config"]["harness"]["generation"]["heap_support"]  # ... and a nested generation setting
    (out / "run.json").write_text(json.dumps(run))
    run_benchmark([scenario], "oracle", out, progress=False)
    assert (out / "attempts.jsonl").read_text() == before
    with pytest.raises(SsargsimError, match="different configuration"):
        run_benchmark([scenario], "oracle", out, progress=False, config=HarnessConfig(precision="bfloat16"))
    with pytest.raises(SsargsimError, match="different configuration"):
        run_benchmark([replace(scenario, stacking="heap")], "oracle", out, progress=False)
    other = HarnessConfig(generation=replace(HarnessConfig().generation, heap_support=0.5))
    with pytest.raises(SsargsimError, match="different configuration"):
        run_benchmark([scenario], "oracle", out, progress=False, config=other)


def test_a_different_run_in_the_same_folder_is_refused(scenario, reference):
    out, _ = reference
    with pytest.raises(SsargsimError, match="different configuration"):
        run_benchmark([replace(scenario, seed=12)], "oracle", out, progress=False)


def test_a_run_records_its_weights_and_refuses_to_resume_with_others(scenario, tmp_path, monkeypatch):
    weights = tmp_path / "net.pt"
    weights.write_bytes(b"one")
    monkeypatch.setattr(Weighted, "WEIGHTS", weights)
    out, short = tmp_path / "run", replace(scenario, consecutive_failure_limit=1)
    run_benchmark([short], "test-weighted", out, rounds=1, progress=False)
    run = json.loads((out / "run.json").read_text())
    assert run["config"]["weights"] == {"grasp": {"file": "net.pt", "sha256": hashlib.sha256(b"one").hexdigest()}}
    weights.write_bytes(b"two")
    with pytest.raises(SsargsimError, match="other weights"):
        run_benchmark([short], "test-weighted", out, rounds=1, progress=False)
    del run["config"]["weights"]  # as a run.json written before weights were recorded: not checked
    (out / "run.json").write_text(json.dumps(run))
    before = (out / "attempts.jsonl").read_text()
    run_benchmark([short], "test-weighted", out, rounds=1, progress=False)
    assert (out / "attempts.jsonl").read_text() == before


def test_the_runs_grasp_weights_reach_the_planner_and_are_recorded(scenario, tmp_path, monkeypatch):
    own, chosen = tmp_path / "own.pt", tmp_path / "chosen.pt"
    own.write_bytes(b"own")
    chosen.write_bytes(b"chosen")
    monkeypatch.setattr(Weighted, "WEIGHTS", own)
    out, short = tmp_path / "run", replace(scenario, consecutive_failure_limit=1)
    config = HarnessConfig(grasp_weights=str(chosen))
    run_benchmark([short], "test-chooses-weights", out, rounds=1, config=config, progress=False)
    run = json.loads((out / "run.json").read_text())["config"]
    assert run["harness"]["grasp_weights"] == str(chosen)
    assert run["weights"] == {"grasp": {"file": "chosen.pt", "sha256": hashlib.sha256(b"chosen").hexdigest()}}
    with pytest.raises(SsargsimError, match="other weights"):  # resumed without them: the planner's own
        run_benchmark([short], "test-chooses-weights", out, rounds=1, progress=False)
    with pytest.raises(UnknownPlannerError, match="does not run the grasp weights"):
        run_benchmark([short], "test-weighted", tmp_path / "ignores", rounds=1, config=config, progress=False)
    with pytest.raises(UnknownPlannerError, match="runs no grasp network"):
        run_benchmark([short], "test-nothing", tmp_path / "none", rounds=1, config=config, progress=False)
    assert not (tmp_path / "ignores").exists() and not (tmp_path / "none").exists()


def test_a_planner_without_weights_records_none_and_bad_weights_fail(reference):
    out, _ = reference
    assert json.loads((out / "run.json").read_text())["config"]["weights"] == {}
    bad = type("Bad", (), {"weights": ["a.pt"]})()
    with pytest.raises(UnknownPlannerError, match="mapping of role"):
        weights_files(bad)


def test_bad_arguments_fail_before_writing(scenario, tmp_path):
    for kwargs in ({"workers": 0}, {"rounds": 0}, {"seed": -1}):
        with pytest.raises(SsargsimError):
            run_benchmark([scenario], "oracle", tmp_path / "x", progress=False, **kwargs)
    with pytest.raises(UnknownPlannerError):
        run_benchmark([scenario], "no-such-planner", tmp_path / "x", progress=False)
    assert not (tmp_path / "x").exists()


def test_registry_builds_planners_with_the_run_context():
    assert {"oracle", "oracle-geometric"} <= set(available_planners())
    context = PlannerContext(opening_margin=0.02)
    assert make_planner("test-bare-table", context).context is context
    assert isinstance(make_planner("test-nothing", context), Nothing)
    with pytest.raises(UnknownPlannerError, match="oracle"):
        make_planner("no-such-planner")
    with pytest.raises(UnknownPlannerError, match="cannot import"):
        make_planner("no_such_module:Planner")


def test_an_empty_plan_is_a_failed_attempt_every_cycle(scenario):
    result = run_round(scenario, 0, scenario.seed, "test-nothing")
    assert len(result.attempts) == 3 * 2  # the budget: 3 attempts per object
    assert {a.outcome for a in result.attempts} == {Outcome.NO_GRASP}
    assert all(a.candidates == 0 and a.grasp is None and not a.executed for a in result.attempts)
    assert result.record.end_reason == "budget" and result.record.remaining == (1, 2)
    assert result.record.successes == 0 and not result.record.cleared


def test_a_raising_planner_is_a_failed_attempt_with_its_error(scenario):
    result = run_round(replace(scenario, consecutive_failure_limit=2), 0, scenario.seed, "test-raises")
    assert [a.outcome for a in result.attempts] == [Outcome.NO_GRASP, Outcome.NO_GRASP]
    assert "RuntimeError: my planner has a bug" in result.attempts[0].planner_error
    assert result.record.end_reason == "consecutive_failures"


def test_a_grasp_at_bare_table_is_executed_and_missed(scenario):
    result = run_round(replace(scenario, consecutive_failure_limit=1), 0, scenario.seed, "test-bare-table")
    (only,) = result.attempts
    assert only.outcome is Outcome.MISSED and only.executed
    assert only.target is None  # the planner's claimed target 1 is ignored: nothing is there
    assert only.privileged is False and only.collisions == 0


def test_a_lazy_plan_is_drawn_until_a_grasp_is_reachable(scenario):
    result = run_round(replace(scenario, consecutive_failure_limit=1), 0, scenario.seed, "test-lazy")
    (only,) = result.attempts
    assert only.outcome is Outcome.MISSED and only.planner_error is None  # the bug past it never ran
    assert (only.candidates, only.candidates_tried, only.candidates_skipped) == (2, 2, 1)
    assert only.response_timing_s == {"response": 0.2}  # the grasp executed, not the first offered
    broken = run_round(replace(scenario, consecutive_failure_limit=1), 0, scenario.seed, "test-lazy-breaks")
    (first,) = broken.attempts
    assert first.outcome is Outcome.UNREACHABLE and "the second grasp failed" in first.planner_error


def test_reading_ground_truth_without_declaring_it_fails_clearly(scenario, tmp_path):
    with pytest.raises(PrivilegeError, match="privileges = frozenset"):
        run_round(scenario, 0, scenario.seed, "test-peeks")


def test_a_real_physics_error_reaches_a_finished_summary(scenario, tmp_path):
    # An absurd speed limit makes the executor's own divergence check fire on the first lift.
    config = HarnessConfig(executor=ExecutorConfig(max_speed=0.05))
    summary = run_benchmark([replace(scenario, rounds=1)], "oracle-geometric", tmp_path, config=config, progress=False)
    (first, *_) = RunFolder(tmp_path).attempts()
    assert first.outcome is Outcome.PHYSICS_ERROR and "m/s" in first.error and first.disturbance_m is None
    assert summary["physics_errors"] == 1 and summary["rounds"] == 1
    assert RunFolder(tmp_path).finished_rounds()[0].end_reason == "physics_error"
    assert (tmp_path / "summary.md").is_file()


@pytest.fixture(scope="module")
def stacked_cell():
    library = ObjectLibrary.load()
    scenario = replace(load_scenario_file(__import__("ssargsim").paths.SCENES_DIR / "table3.toml")["similar-stacked"],
                       counts=(6,))
    scene = generate_scene(scenario, 1, library)
    cell = build_cell(scene, library)
    rig = CameraRig(cell.model, cell.camera_id, cell.config.camera, cell.geom_object_id)
    capture = rig.capture(cell.data, np.random.default_rng(0))
    rig.close()
    return scene, cell, capture


def test_non_privileged_observations_hold_no_ground_truth(stacked_cell):
    scene, cell, capture = stacked_cell
    observation = make_observation(capture, cell, {o.id for o in scene.objects}, frozenset())
    assert observation.rgb.shape == (720, 1280, 3) and observation.depth.shape == (720, 1280)
    for name in ("segmentation", "ground_truth", "simulator"):
        with pytest.raises(PrivilegeError):
            getattr(observation, name)


def _tops(capture, depth, ids, min_pixels=1):
    """Hand-computed height (base-frame z, m) of each object id: the 95th percentile of its pixels'
    back-projected points, for the ids with at least `min_pixels` pixels."""
    tops = {}
    for k in ids:
        rows, cols = np.nonzero(capture.segmentation == k)
        if len(rows) >= min_pixels:
            points = transform_points(capture.T_base_camera, backproject(np.stack([cols, rows], 1), depth[rows, cols], capture.K))
            tops[k] = np.percentile(points[:, 2], 95)
    return tops


def test_oracle_targets_the_highest_object_and_fits_the_stroke(stacked_cell):
    scene, cell, capture = stacked_cell
    ids = {o.id for o in scene.objects}
    observation = make_observation(capture, cell, ids, frozenset({Privilege.GROUND_TRUTH}))
    grasps = make_planner("oracle-geometric").plan(observation)
    best = grasps[0]
    assert 0.0 < best.width <= 0.085
    assert best.approach[2] < -np.cos(np.deg2rad(31))  # within 30 degrees of straight down
    tops = _tops(capture, capture.depth, ids, min_pixels=51)
    assert tops[best.target] >= max(tops.values()) - 0.01
    assert resolve_target(replace(best, target=None), capture, ids) == best.target


def test_height_ranks_order_the_visible_objects_by_their_true_top(stacked_cell):
    scene, cell, capture = stacked_cell
    ids = {o.id for o in scene.objects}
    ranks = height_ranks(capture, ids, stride=1)
    assert sorted(ranks.values()) == list(range(len(ranks))) and set(ranks) <= ids
    tops = _tops(capture, capture.depth_true, ranks)
    assert sorted(ranks, key=ranks.get) == sorted(tops, key=lambda k: -tops[k])
    assert height_ranks(capture, set()) == {}


def test_attempts_record_the_targets_height_rank_and_load(reference):
    out, summary = reference
    executed = [a for a in RunFolder(out).attempts() if a.executed]
    assert executed and all(a.target_height_rank is not None for a in executed if a.target is not None)
    assert all(set(a.target_load) <= set(range(1, 6)) - {a.target} for a in executed)
    assert summary["ranked_attempts"] == sum(a.target_height_rank is not None for a in executed)
    assert 0.0 <= summary["highest_target_fraction"] <= 1.0


def test_a_rollout_leaves_the_cell_unchanged_and_predicts_the_attempt(stacked_cell):
    scene, cell, capture = stacked_cell
    ids = {o.id for o in scene.objects}
    executor = Executor(cell)
    grasp = make_planner("oracle-geometric").plan(make_observation(capture, cell, ids, frozenset({Privilege.GROUND_TRUTH})))[0]
    before = mujoco.MjData(cell.model)
    mujoco.mj_copyData(before, cell.model, cell.data)
    predicted = Rollouts(cell, executor, capture, ids).try_grasp(grasp)
    assert np.array_equal(cell.data.qpos, before.qpos) and cell.data.time == before.time
    actual = executor.execute(grasp, resolve_target(grasp, capture, ids))
    assert actual.outcome == predicted


def test_oracle_config_is_validated():
    from ssargsim.errors import ConfigError
    from ssargsim.planning.config import OracleConfig

    with pytest.raises(ConfigError, match="rollouts"):
        OracleConfig(rollouts=0)
    with pytest.raises(ConfigError, match="max_width"):
        OracleConfig(max_width=0.2)
    with pytest.raises(ConfigError, match="opening_margin"):
        PlannerContext(opening_margin=-0.01)


def test_a_run_records_the_cpu_and_package_versions(reference):
    out, _ = reference
    recorded = json.loads((out / "run.json").read_text())
    assert "cpu" in recorded["machine"]  # outputs of networks differ in the last bits between CPUs
    assert "vector_extensions" in recorded["machine"]  # and between CPUs of one model name
    assert recorded["versions"]["mujoco"]  # and settled poses between physics versions
