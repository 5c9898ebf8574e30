"""Differential IK of the cell (ssargsim.control.ik): reach, unreachability, line tracking."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ssargsim.control.config import IKConfig
from ssargsim.control.ik import ArmIK, trapezoid_profile
from ssargsim.geometry import axis_angle_to_matrix, rotation_angle
from ssargsim.sim.config import CellConfig

DOWN = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
"""Gripper pointing down (approach -z), closing along base y."""


@pytest.fixture(scope="module")
def ik() -> ArmIK:
    return ArmIK(CellConfig())


def _sample_pose(rng: np.random.Generator, config: CellConfig) -> tuple[np.ndarray, np.ndarray]:
    """A TCP pose over the workspace, pointing down within 30 degrees, any yaw."""
    (cx, cy), (hx, hy) = config.workspace_center, config.workspace_half_extents
    pos = np.array([rng.uniform(cx - hx, cx + hx), rng.uniform(cy - hy, cy + hy), rng.uniform(0.06, 0.30)])
    tilt_axis = np.array([*rng.normal(size=2), 0.0])
    tilt = tilt_axis / np.linalg.norm(tilt_axis) * math.radians(rng.uniform(0.0, 30.0))
    yaw = axis_angle_to_matrix(np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)]))
    return pos, axis_angle_to_matrix(tilt) @ DOWN @ yaw


def test_reaches_sampled_workspace_poses(ik: ArmIK) -> None:
    rng = np.random.default_rng(7)
    for _ in range(10):
        pos, rot = _sample_pose(rng, CellConfig())
        result = ik.solve_pose(ik.home_q, pos, rot)
        assert result.converged
        assert result.pos_error_m < 0.002
        assert result.rot_error_rad < math.radians(1.0)
        fk_pos, fk_rot = ik.forward(result.q)
        assert np.linalg.norm(fk_pos - pos) == pytest.approx(result.pos_error_m, abs=1e-9)
        assert rotation_angle(fk_rot, rot) < math.radians(1.0)


def test_far_pose_is_unreachable(ik: ArmIK) -> None:
    result = ik.solve_pose(ik.home_q, np.array([1.5, 0.0, 0.2]), DOWN)
    assert not result.converged
    assert result.pos_error_m > 0.4


def test_table_clearance_stops_the_fingers_above_the_table(ik: ArmIK) -> None:
    """A TCP target below the table top is not reached: the fingers keep their clearance."""
    result = ik.solve_pose(ik.home_q, np.array([0.5, 0.0, -0.01]), DOWN)
    assert not result.converged
    pos, _ = ik.forward(result.q)
    assert pos[2] > 0.01


def test_track_line_is_straight_smooth_and_within_speed_limits(ik: ArmIK) -> None:
    config = IKConfig()
    start_pos, start_rot = ik.forward(ik.home_q)
    target_pos = np.array([0.5, 0.1, 0.15])
    target_rot = DOWN @ axis_angle_to_matrix(np.array([0.0, 0.0, 0.6]))
    traj = ik.track_line(ik.home_q, target_pos, target_rot, speed=0.5, accel=2.0, angular_speed=2.0, angular_accel=6.0)
    assert traj.converged and traj.pos_error_m < 0.001
    assert traj.dt == pytest.approx(1.0 / config.control_rate)
    steps = np.abs(np.diff(np.vstack([ik.home_q, traj.q]), axis=0))
    assert steps.max() <= config.joint_speed_limit * traj.dt + 1e-6
    direction = (target_pos - start_pos) / np.linalg.norm(target_pos - start_pos)
    for q in traj.q:
        pos, _ = ik.forward(q)
        offset = pos - start_pos
        assert np.linalg.norm(offset - (offset @ direction) * direction) < 0.003
    # 0.5 m/s peak with 2 m/s^2 ramps over ~0.6 m: about 1.45 s.
    assert 1.0 < traj.duration < 2.0


def test_joint_line_reaches_the_goal(ik: ArmIK) -> None:
    goal = ik.home_q + np.array([0.5, -0.2, 0.3, 0.0, 0.1, -1.0])
    traj = ik.joint_line(ik.home_q, goal, speed=2.0, accel=8.0)
    assert np.array_equal(traj.final, goal)
    assert np.abs(traj.qd).max() <= 2.0 + 1e-9


@pytest.mark.parametrize("rate, accel", [(0.5, 2.0), (5.0, 4.0)])
def test_trapezoid_profile(rate: float, accel: float) -> None:
    dt = 0.02
    s = trapezoid_profile(rate, accel, dt)
    assert s[-1] == 1.0 and s[0] > 0.0
    assert np.all(np.diff(s) > 0.0)
    assert np.diff(s).max() <= rate * dt + 1e-9
