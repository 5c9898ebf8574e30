"""Grasp execution in the cell (ssargsim.control.executor): every outcome class, holding, determinism."""

from __future__ import annotations

import json
import math
from pathlib import Path
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from ssargsim.control.config import ExecutorConfig, IKConfig
from ssargsim.control.executor import ExecutionResult, Executor
from ssargsim.outcomes import Outcome
from ssargsim.sim.gripper import calibrate_gripper
from ssargsim.grasp import Grasp
from ssargsim.sim.cell import Cell, PlacedObject
from ssargsim.sim.robot import GRIPPER_PREFIX
from ssargsim.sim.config import CellConfig
from ssargsim.sim.objects import ObjectAsset
from boxes import IDENTITY, box_asset
from kernels import other_kernels_env

DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Top-down gripper frame: approach -z (base), closing along base x."""


@pytest.fixture(scope="module")
def assets(tmp_path_factory: pytest.TempPathFactory) -> dict[str, ObjectAsset]:
    folder = tmp_path_factory.mktemp("boxes")
    return {
        "cube": box_asset(folder, "cube", (0.05, 0.05, 0.05), 0.2),
        "heavy": box_asset(folder, "heavy", (0.06, 0.06, 0.10), 0.5),
        "slab": box_asset(folder, "slab", (0.03, 0.05, 0.05), 0.1),
    }


def _grasp(x: float, y: float, z: float, width: float) -> Grasp:
    return Grasp.from_pose(np.array([x, y, z]), DOWN, width)


def _cube_cell(assets: dict[str, ObjectAsset]) -> Cell:
    """The 5 cm cube at the workspace centre and a second one 10 cm away (a bystander)."""
    return Cell(CellConfig(), [
        PlacedObject(assets["cube"], (0.5, 0.0, 0.025), IDENTITY),
        PlacedObject(assets["cube"], (0.5, 0.1, 0.025), IDENTITY),
    ])


CUBE_GRASP = _grasp(0.5, 0.0, 0.035, 0.05)


def test_gripper_calibration_matches_the_measured_2f85() -> None:
    calibration = calibrate_gripper(CellConfig())
    for ctrl, gap in [(0.0, 0.085), (100.0, 0.0535), (200.0, 0.0177), (255.0, 0.0)]:
        assert calibration.ctrl_for_width(gap) == pytest.approx(ctrl, abs=4.0)
    assert calibration.ctrl_for_width(0.2) == 0.0
    # The fingertips sweep forward as the fingers close.
    assert 0.009 < calibration.tip_depth_for_width(0.085) < calibration.tip_depth_for_width(0.02) < 0.025


def test_cube_grasp_succeeds_and_ends_in_the_bin(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    flags = cell.model.opt.enableflags
    frames: list[float] = []
    phases: list[str] = []

    def callback(data, phase=None):
        (phases.append(phase) if phase else frames.append(data.time))

    result = Executor(cell).execute(CUBE_GRASP, 1, frame_callback=callback)
    assert result.outcome is Outcome.SUCCESS, result
    assert result.lifted == (1,) and result.released == (1,) and result.in_bin == (1,)
    assert result.collisions == 0 and not result.table_contact and result.lost == ()
    assert set(result.displacement_m) == {2} and result.disturbance_m < 1e-3
    # Both fingers pinch it across the jaws, 5 cm apart; the open fingers cleared it on the way down.
    assert (result.touched_before_close, result.fingers_on_target, result.fingers_pinching) == (False, 2, 2)
    assert result.closed_gap_m == pytest.approx(0.05, abs=0.002)
    assert result.error is None
    (bx, by), (hx, hy, _) = cell.config.bin_center, cell.config.bin_half_extents
    cube = cell.data.xipos[cell.object_body_ids[0]]
    assert abs(cube[0] - bx) < hx and abs(cube[1] - by) < hy and cube[2] < 0.05
    # Back at home, and the callback ran at ~30 Hz of simulated time.
    assert np.abs(cell.data.qpos[cell.arm_qpos_adr] - np.array(cell.config.home_qpos)).max() < 0.01
    assert len(frames) == pytest.approx(result.sim_time_s * 30.0, abs=3)
    assert phases == ["grasp", "lift"]
    record = result.to_dict()
    assert json.loads(json.dumps(record)) == record
    assert record["lifted"] == [1] and record["displacement_m"] == {"2": result.displacement_m[2]}
    assert type(record["outcome"]) is str and record["outcome"] == "success"
    assert 0.0 < record["ik_time_s"] < record["execution_time_s"]
    assert cell.model.opt.enableflags == flags  # sleeping was enabled for the attempt only


def test_gripper_holds_a_half_kilo_box_for_two_seconds(assets: dict[str, ObjectAsset]) -> None:
    """0.5 kg, 6 x 6 x 10 cm, lifted 0.3 m and held 2 s: it moves < 5 mm relative to the TCP."""
    cell = Cell(CellConfig(), [PlacedObject(assets["heavy"], (0.5, 0.0, 0.05), IDENTITY)])
    grasp = _grasp(0.5, 0.0, 0.08, 0.06)
    samples: list[tuple[np.ndarray, np.ndarray]] = []

    def record(data: mujoco.MjData, phase: str | None = None) -> None:
        tcp, rot = data.site_xpos[cell.tcp_site_id], data.site_xmat[cell.tcp_site_id].reshape(3, 3)
        samples.append((tcp.copy(), rot.T @ (data.xipos[cell.object_body_ids[0]] - tcp)))

    result = Executor(cell, ExecutorConfig(lift_height=0.3, hold_time=2.0)).execute(grasp, 1, record)
    assert result.outcome == "success", result
    top = grasp.position[2] + 0.3
    held = [rel for tcp, rel in samples if tcp[2] > top - 0.01 and np.hypot(tcp[0] - 0.5, tcp[1]) < 0.005]
    assert len(held) >= 55  # ~2 s at 30 Hz
    assert max(np.linalg.norm(rel - held[0]) for rel in held) < 0.005


def test_grasp_in_empty_air_is_missed(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    result = Executor(cell).execute(_grasp(0.4, -0.12, 0.04, 0.05), 1)
    assert result.outcome == "missed", result
    assert result.lifted == () and result.in_bin == () and result.collisions == 0
    assert result.disturbance_m < 1e-3
    assert (result.touched_before_close, result.fingers_on_target, result.fingers_pinching) == (False, 0, 0)
    assert result.closed_gap_m < 1e-3  # closed on nothing


@pytest.mark.parametrize(("z", "width", "touched"), [(0.035, 0.03, True), (0.085, 0.05, False)])
def test_how_the_fingers_missed_is_recorded(assets: dict[str, ObjectAsset], z: float, width: float, touched: bool) -> None:
    """Opened narrower than the 5 cm cube the fingers come down on its top (they touch it, but
    press along the approach, not across the jaws); 6 cm above its top they close on nothing."""
    result = Executor(_cube_cell(assets)).execute(_grasp(0.5, 0.0, z, width), 1)
    assert result.outcome is Outcome.MISSED, result
    assert result.touched_before_close is touched and result.fingers_pinching == 0
    assert result.fingers_on_target == (2 if touched else 0)


def test_grasp_at_bare_table_without_target_is_missed(assets: dict[str, ObjectAsset]) -> None:
    """No object under the grasp (target None): executed and scored, never an error."""
    cell = _cube_cell(assets)
    result = Executor(cell).execute(_grasp(0.4, -0.12, 0.04, 0.05), None)
    assert result.outcome is Outcome.MISSED and result.target is None and result.error is None, result
    assert result.lifted == () and result.collisions == 0 and result.sim_time_s > 1.0
    assert set(result.displacement_m) == {1, 2} and result.disturbance_m < 1e-3
    assert result.to_dict()["target"] is None


def test_lone_object_lifted_without_target_is_missed_and_every_touch_counts(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    result = Executor(cell).execute(_grasp(0.5, 0.1, 0.035, 0.05), None)
    assert result.outcome is Outcome.MISSED, result
    assert result.lifted == (2,) and result.collided == (2,) and result.collisions == 1


def test_target_that_is_not_an_object_id_is_refused(assets: dict[str, ObjectAsset]) -> None:
    executor = Executor(_cube_cell(assets))
    for target in (0, 3):
        with pytest.raises(ValueError, match="1..2 or None"):
            executor.execute(CUBE_GRASP, target)


def test_non_target_lifted_alone_is_a_miss_listing_it(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    result = Executor(cell).execute(_grasp(0.5, 0.1, 0.035, 0.05), 1)
    assert result.outcome == "missed", result
    assert result.lifted == (2,) and result.in_bin == (2,)
    assert result.collisions == 1 and result.collided == (2,)


def test_two_slabs_grasped_together_are_a_multi_pick(assets: dict[str, ObjectAsset]) -> None:
    """Two 3 cm slabs side by side along the closing axis, grasped as one 6 cm object."""
    cell = Cell(CellConfig(), [
        PlacedObject(assets["slab"], (0.485, 0.0, 0.025), IDENTITY),
        PlacedObject(assets["slab"], (0.515, 0.0, 0.025), IDENTITY),
    ])
    result = Executor(cell).execute(_grasp(0.5, 0.0, 0.035, 0.06), 1)
    assert result.outcome == "multi_pick", result
    assert result.lifted == (1, 2)
    assert result.collisions == 1 and result.collided == (2,)


def test_object_sliding_out_during_the_carry_has_slipped(assets: dict[str, ObjectAsset]) -> None:
    """Once the cube is carried 15 cm high the pads turn slippery (friction 0.01): it slides out."""
    cell = _cube_cell(assets)
    body = cell.object_body_ids[0]
    pads = [cell.model.geom(f"{GRIPPER_PREFIX}{side}_pad{k}").id for side in ("left", "right") for k in (1, 2)]

    def lubricate(data: mujoco.MjData, phase: str | None = None) -> None:
        if data.xipos[body, 2] > 0.15:
            cell.model.geom_friction[pads, 0] = 0.01

    result = Executor(cell).execute(CUBE_GRASP, 1, frame_callback=lubricate)
    assert result.outcome == "slipped", result
    assert result.lifted == (1,) and result.released == () and result.in_bin == ()


def test_unreachable_grasp_executes_nothing(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    qpos, time_before = cell.data.qpos.copy(), cell.data.time
    result = Executor(cell).execute(_grasp(1.5, 0.0, 0.1, 0.05), 1)
    assert result.outcome == "unreachable"
    assert "unreachable" in result.error and result.sim_time_s == 0.0
    assert np.array_equal(cell.data.qpos, qpos) and cell.data.time == time_before
    assert result.displacement_m == {2: 0.0}


@pytest.mark.parametrize("config, segment", [
    (ExecutorConfig(lift_height=1.5), "lift pose"),  # the lift would end 1.5 m above the table
    (ExecutorConfig(carry_height=1.2), "carry (drop) pose"),  # the drop pose 1.2 m over the bin
])
def test_lift_or_carry_out_of_reach_is_unreachable(
    assets: dict[str, ObjectAsset], config: ExecutorConfig, segment: str
) -> None:
    cell = _cube_cell(assets)
    qpos = cell.data.qpos.copy()
    result = Executor(cell, config).execute(CUBE_GRASP, 1)
    assert result.outcome is Outcome.UNREACHABLE, result
    assert result.error.startswith(segment) and "IK error" in result.error
    assert result.sim_time_s == 0.0 and np.array_equal(cell.data.qpos, qpos)


def test_arm_behind_the_lift_is_a_transport_failure(assets: dict[str, ObjectAsset]) -> None:
    """A 0.1 mm tracking tolerance: the lift of a normal grasp ends ~2 mm off, beyond it; the
    cube is still lifted (and binned) but the attempt is a transport failure, not a success."""
    cell = _cube_cell(assets)
    result = Executor(cell, ExecutorConfig(transport_position_tol=1e-4)).execute(CUBE_GRASP, 1)
    assert result.outcome is Outcome.TRANSPORT_FAILED, result
    assert "did not follow the lift" in result.error and "transport_position_tol" in result.error
    assert result.lifted == (1,)


def test_arm_pushed_down_during_the_carry_is_a_transport_failure(assets: dict[str, ObjectAsset]) -> None:
    """A 150 N downward push on the gripper from the top of the lift: the arm sags ~4 cm behind
    the carry (the default 2 cm tolerance), so the attempt is not a success even if the cube
    still ends in the bin."""
    cell = _cube_cell(assets)
    gripper = cell.model.body(f"{GRIPPER_PREFIX}base").id

    def push(data: mujoco.MjData, phase: str | None = None) -> None:
        if phase == "lift":
            data.xfrc_applied[gripper, 2] = -150.0

    result = Executor(cell).execute(CUBE_GRASP, 1, frame_callback=push)
    assert result.outcome is Outcome.TRANSPORT_FAILED, result
    assert "did not follow the carry" in result.error
    assert result.lifted == (1,)


def test_avoiding_objects_keeps_the_gripper_out_of_non_targets(assets: dict[str, ObjectAsset]) -> None:
    """With avoid_objects the bystander cube is an obstacle: a grasp inside it is unreachable
    unless it is the target (whose hulls the IK ignores)."""
    cell = _cube_cell(assets)
    executor = Executor(cell, ExecutorConfig(avoid_objects=True))
    on_bystander = _grasp(0.5, 0.1, 0.035, 0.05)
    blocked = executor.execute(on_bystander, 1)
    assert blocked.outcome is Outcome.UNREACHABLE and blocked.error.startswith("grasp pose"), blocked
    assert blocked.sim_time_s == 0.0
    assert executor.execute(on_bystander, 2).outcome is Outcome.SUCCESS


def test_grasp_below_the_table_is_unreachable(assets: dict[str, ObjectAsset]) -> None:
    """The finger-table clearance keeps the TCP > 1 cm above a target 2 cm under the table top."""
    cell = _cube_cell(assets)
    result = Executor(cell).execute(_grasp(0.4, -0.12, -0.02, 0.05), 1)
    assert result.outcome == "unreachable" and "grasp pose" in result.error


def test_table_contact_is_reported(assets: dict[str, ObjectAsset]) -> None:
    """Without finger clearance the IK lets the fingertips press 5 mm into the table."""
    cell = _cube_cell(assets)
    config = ExecutorConfig(ik=IKConfig(finger_table_clearance=-0.005))
    grasp = _grasp(0.4, -0.12, 0.015, 0.05)
    result = Executor(cell, config).execute(grasp, 1)
    assert result.table_contact
    assert result.outcome == "missed"


def test_physics_error_is_caught_and_recoverable(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    executor = Executor(cell)

    def inject(data: mujoco.MjData, phase: str | None = None) -> None:
        if data.time > 0.5:
            data.qvel[0] = math.nan

    result = executor.execute(CUBE_GRASP, 1, frame_callback=inject)
    assert result.outcome == "physics_error"
    assert "recover" in result.error and result.disturbance_m is None
    json.dumps(result.to_dict())
    executor.recover()
    assert np.all(np.isfinite(cell.data.qpos)) and np.all(cell.data.qvel == 0.0)
    assert np.allclose(cell.data.qpos[cell.arm_qpos_adr], cell.config.home_qpos)
    assert executor.execute(CUBE_GRASP, 1).outcome == "success"


def test_recovery_puts_an_object_whose_pose_is_not_finite_back_at_its_initial_pose(
    assets: dict[str, ObjectAsset],
) -> None:
    cell = _cube_cell(assets)
    executor = Executor(cell)
    adr = cell.object_qpos_adr[1]
    cell.data.qpos[adr : adr + 3] = (0.3, 0.2, math.nan)
    cell.data.qpos[cell.object_qpos_adr[0]] = 0.45  # finite: left where it is
    executor.recover()
    np.testing.assert_array_equal(cell.object_poses()[1], [0.5, 0.1, 0.025, 1.0, 0.0, 0.0, 0.0])
    assert cell.object_poses()[0][0] == 0.45


def test_execution_is_deterministic(assets: dict[str, ObjectAsset]) -> None:
    cell = _cube_cell(assets)
    executor = Executor(cell)
    runs: list[tuple[ExecutionResult, np.ndarray]] = []
    for _ in range(2):
        cell.reset_home()
        result = executor.execute(CUBE_GRASP, 1)
        runs.append((result, cell.data.qpos.copy()))
    (first, qpos_first), (second, qpos_second) = runs
    assert first == second
    assert qpos_first.tobytes() == qpos_second.tobytes()


_TILTED_GRASP_IN_A_SUBPROCESS = """
import json, sys
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from test_executor import _tilted_grasp_run
print(json.dumps(_tilted_grasp_run(Path(sys.argv[2]))))
"""


def _tilted_grasp_run(folder: Path) -> dict:
    """A cube grasped 12 degrees off vertical, with a width of many digits: the final object poses."""
    cube = box_asset(folder, "cube", (0.05, 0.05, 0.05), 0.2)
    cell = Cell(CellConfig(), [PlacedObject(cube, (0.5, 0.0, 0.025), IDENTITY),
                               PlacedObject(cube, (0.5, 0.1, 0.025), IDENTITY)])
    tilt = np.array([[1.0, 0.0, 0.0], [0.0, math.cos(0.21), -math.sin(0.21)], [0.0, math.sin(0.21), math.cos(0.21)]])
    grasp = Grasp.from_pose(np.array([0.5012345678901, 0.0023456789012, 0.0351234567]), tilt @ DOWN, 0.0512345678)
    result = Executor(cell).execute(grasp, 1)
    return {"outcome": result.outcome.value, "qpos": cell.data.qpos.tolist()}


def test_an_attempt_is_the_same_under_other_numeric_kernels(tmp_path: Path) -> None:
    """The IK's last bits come from the host's BLAS; the commands sent to the physics are snapped,
    so another host's kernels (emulated: OpenBLAS's SSE kernels, glibc's non-FMA maths) give the same
    attempt, bit for bit."""
    here = _tilted_grasp_run(tmp_path)
    env = other_kernels_env()
    done = subprocess.run(
        [sys.executable, "-c", _TILTED_GRASP_IN_A_SUBPROCESS, str(Path(__file__).parent), str(tmp_path)],
        env=env, capture_output=True, text=True, check=True,
    )
    there = json.loads(done.stdout.strip().splitlines()[-1])
    assert here["outcome"] == there["outcome"] == "success"
    assert here["qpos"] == there["qpos"]
