"""Differential inverse kinematics of the UR5e TCP with mink, and Cartesian straight-line tracking.

The IK runs on its own kinematic model of the cell: the same `build_spec` without objects, bin
or cameras, and with the table replaced by the plane of its top (z = 0), which makes the
table-clearance distances cheap. Only the six arm joints are IK variables; the gripper joints
are frozen (an equality constraint of the QP) at angles the caller sets with
`ArmIK.set_gripper_qpos`, so the table-clearance limit sees the fingers as they will be (the
executor uses the fingers closed on the grasp width, their deepest reach). All poses are TCP
poses in the robot base frame (metres, 3x3 rotations whose columns are the gripper axes:
z = approach, x = closing).

Optionally the IK model also holds the scene objects' collision hulls as static (mocap) bodies,
posed by `ArmIK.set_obstacles` before each plan; while `avoid_obstacles` is on, an extra
clearance limit keeps the arm and gripper from them.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mink
import mujoco
import numpy as np

from ssargsim.control.config import IKConfig
from ssargsim.errors import InputError, SsargsimError
from ssargsim.geometry import axis_angle_to_matrix, matrix_to_axis_angle, rotation_angle
from ssargsim.sim.cell import kinematic_model, kinematic_spec, robot_collision_geoms
from ssargsim.sim.portable import JOINT_STEP_RAD, snap_array
from ssargsim.sim.robot import ARM_JOINTS, GRIPPER_PREFIX, TABLE_GEOM, TCP_SITE
from ssargsim.sim.config import CellConfig


class IKError(SsargsimError):
    """The IK quadratic program had no solution."""


@dataclass(frozen=True, eq=False)
class IKResult:
    """A solved pose: arm joint angles (rad, ARM_JOINTS order) and the residual TCP errors."""

    q: np.ndarray
    pos_error_m: float
    rot_error_rad: float
    converged: bool
    """True if the errors are within the reach tolerances of the IKConfig."""


@dataclass(frozen=True, eq=False)
class JointTrajectory:
    """Arm joint targets sampled at the control rate; sample k is the target at time (k + 1) dt."""

    q: np.ndarray
    """(T, 6) joint angles (rad), on `ssargsim.sim.portable.JOINT_STEP_RAD`'s grid."""
    qd: np.ndarray
    """(T, 6) joint velocities (rad/s), backward differences (the first from the start pose)."""
    dt: float
    pos_error_m: float
    """TCP position error (m) at the last sample (0 for joint-space moves)."""
    rot_error_rad: float
    """TCP rotation error (rad) at the last sample (0 for joint-space moves)."""
    converged: bool
    """True if the last sample is within the reach tolerances."""

    @property
    def duration(self) -> float:
        """Duration (s)."""
        return len(self.q) * self.dt

    @property
    def final(self) -> np.ndarray:
        """The last joint target (rad)."""
        return self.q[-1]


def trapezoid_profile(peak_rate: float, accel: float, dt: float) -> np.ndarray:
    """Samples s(k dt), k = 1..N, of a trapezoidal velocity profile taking s from 0 to 1.

    peak_rate (1/s) and accel (1/s^2) bound ds/dt and d2s/dt2; N dt is the shortest duration
    that is a whole number of steps (the profile is stretched to it).
    """
    if peak_rate <= 0 or accel <= 0:
        raise InputError(f"peak_rate and accel must be > 0 (got {peak_rate}, {accel})")
    if peak_rate * peak_rate / accel >= 1.0:  # triangular: never reaches the peak rate
        peak_rate = math.sqrt(accel)
    t_ramp = peak_rate / accel
    duration = 1.0 / peak_rate + t_ramp
    steps = max(1, math.ceil(duration / dt - 1e-9))
    t = np.arange(1, steps + 1) * (duration / steps)
    ramp_s = 0.5 * accel * t_ramp * t_ramp
    s = np.where(
        t < t_ramp,
        0.5 * accel * t * t,
        np.where(
            t <= duration - t_ramp,
            ramp_s + peak_rate * (t - t_ramp),
            1.0 - 0.5 * accel * (duration - t) ** 2,
        ),
    )
    s[-1] = 1.0
    return s


class ArmIK:
    """Differential IK of the TCP site over the six UR5e joints, with mink and daqp.

    Tasks: a FrameTask on the TCP and a PostureTask toward home. Limits: joint ranges
    (ConfigurationLimit), joint speeds (VelocityLimit) and table clearance
    (CollisionAvoidanceLimit, arm/gripper body and fingers separately). With `obstacle_hulls`
    (the hull mesh files of objects 1..N) the model gets one mocap body per object and a third
    clearance limit (`object_clearance`) between the arm and gripper geoms and those hulls,
    active while `avoid_obstacles` is True. Not thread-safe: it owns one mink.Configuration.
    """

    def __init__(
        self, cell_config: CellConfig, config: IKConfig = IKConfig(), obstacle_hulls: Sequence[Sequence[Path]] = ()
    ) -> None:
        self.config = config
        self.model = _obstacle_model(cell_config, obstacle_hulls) if obstacle_hulls else kinematic_model(cell_config)
        m = self.model
        arm_ids = [m.joint(name).id for name in ARM_JOINTS]
        self.arm_qpos_adr = m.jnt_qposadr[arm_ids]
        self.arm_dof_adr = m.jnt_dofadr[arm_ids]
        gripper_ids = [j for j in range(m.njnt) if m.joint(j).name.startswith(GRIPPER_PREFIX)]
        self.gripper_qpos_adr = m.jnt_qposadr[gripper_ids]
        self._gripper_range = m.jnt_range[gripper_ids]
        self.tcp_site_id = m.site(TCP_SITE).id
        self.home_q = m.key("home").qpos[self.arm_qpos_adr].copy()
        self.configuration = mink.Configuration(m, m.key("home").qpos.copy())

        self.frame_task = mink.FrameTask(
            TCP_SITE, "site", position_cost=config.position_cost, orientation_cost=config.orientation_cost,
            lm_damping=config.lm_damping,
        )
        posture_cost = np.zeros(m.nv)
        posture_cost[self.arm_dof_adr] = config.posture_cost
        self.posture_task = mink.PostureTask(m, cost=posture_cost)
        self.posture_task.set_target(m.key("home").qpos.copy())
        self.tasks = [self.frame_task, self.posture_task]
        self.constraints = [mink.DofFreezingTask(m, dof_indices=[int(m.jnt_dofadr[j]) for j in gripper_ids])]

        table = m.geom(TABLE_GEOM).id
        body_geoms, finger_geoms = robot_collision_geoms(m)
        self.limits = [
            mink.ConfigurationLimit(m),
            mink.VelocityLimit(m, {name: config.joint_speed_limit for name in ARM_JOINTS}),
            mink.CollisionAvoidanceLimit(
                m, [(body_geoms, [table])], minimum_distance_from_collisions=config.table_clearance,
                collision_detection_distance=config.collision_detection_distance,
            ),
            mink.CollisionAvoidanceLimit(
                m, [(finger_geoms, [table])], minimum_distance_from_collisions=config.finger_table_clearance,
                collision_detection_distance=config.collision_detection_distance,
            ),
        ]
        self.obstacle_mocap = np.array(
            [m.body_mocapid[m.body(f"{_OBSTACLE_PREFIX}{k}").id] for k in range(1, len(obstacle_hulls) + 1)], dtype=int
        )
        obstacle_geoms = [g for g in range(m.ngeom) if m.body(int(m.geom_bodyid[g])).name.startswith(_OBSTACLE_PREFIX)]
        self._obstacle_limit = mink.CollisionAvoidanceLimit(
            m, [(body_geoms + finger_geoms, obstacle_geoms)], minimum_distance_from_collisions=config.object_clearance,
            collision_detection_distance=config.collision_detection_distance,
        ) if obstacle_geoms else None
        self.avoid_obstacles = False
        """Whether `solve_pose` and `track_line` keep `object_clearance` from the obstacles."""

    def set_gripper_qpos(self, qpos: np.ndarray) -> None:
        """Freezes the eight gripper joints at these angles (rad, model joint order; clipped to
        their ranges, which the frozen joints could not otherwise leave)."""
        lower, upper = self._gripper_range.T
        self.configuration.data.qpos[self.gripper_qpos_adr] = np.clip(qpos, lower, upper)
        self.configuration.update()

    def set_obstacles(self, poses: np.ndarray, exclude: int | None = None) -> None:
        """Poses the obstacle bodies: `poses` (N, 7) are the objects' body poses [x, y, z, qw, qx,
        qy, qz] in the base frame (MjData xpos, xquat); object `exclude` (1..N, the target) is
        parked 10 m below the table, out of the IK's reach."""
        if self._obstacle_limit is None:
            raise InputError("this ArmIK has no obstacles: build it with obstacle_hulls")
        poses = np.asarray(poses, dtype=float)
        if poses.shape != (len(self.obstacle_mocap), 7):
            raise InputError(f"expected ({len(self.obstacle_mocap)}, 7) obstacle poses, got {poses.shape}")
        data = self.configuration.data
        data.mocap_pos[self.obstacle_mocap] = poses[:, :3]
        data.mocap_quat[self.obstacle_mocap] = poses[:, 3:]
        if exclude is not None:
            data.mocap_pos[self.obstacle_mocap[exclude - 1]] = (0.0, 0.0, -10.0)
        self.configuration.update()

    def forward(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TCP position (m) and rotation (3x3) in the base frame for arm joints q (rad)."""
        self._set_arm(q)
        return self._tcp()

    def solve_pose(self, q_start: np.ndarray, target_pos: np.ndarray, target_rot: np.ndarray) -> IKResult:
        """Iterates the differential IK from q_start (rad) toward a fixed TCP pose.

        Stops when both errors fall below the stop thresholds, when they stop decreasing, or
        after `max_iterations`. `converged` applies the reach tolerances.
        """
        cfg = self.config
        self._set_arm(q_start)
        self._set_target(target_pos, target_rot)
        pos_err, rot_err = self._errors(target_pos, target_rot)
        best = (pos_err + rot_err, self._arm_q(), pos_err, rot_err)
        stalled = 0
        for _ in range(cfg.max_iterations):
            if pos_err < cfg.stop_position_error and rot_err < cfg.stop_rotation_error:
                break
            self._step(cfg.iteration_dt)
            pos_err, rot_err = self._errors(target_pos, target_rot)
            if pos_err + rot_err < best[0] - 1e-7:
                best, stalled = (pos_err + rot_err, self._arm_q(), pos_err, rot_err), 0
            else:
                stalled += 1
                if stalled >= 10:
                    break
        _, q, pos_err, rot_err = best
        return IKResult(q, pos_err, rot_err, self._within_reach(pos_err, rot_err))

    def track_line(
        self,
        q_start: np.ndarray,
        target_pos: np.ndarray,
        target_rot: np.ndarray,
        speed: float,
        accel: float,
        angular_speed: float,
        angular_accel: float,
    ) -> JointTrajectory:
        """Joint targets tracking a straight TCP line from FK(q_start) to the target pose.

        Position moves linearly and rotation by slerp along one trapezoidal profile bounded by
        speed (m/s), accel (m/s^2), angular_speed (rad/s) and angular_accel (rad/s^2); one IK
        iteration per control tick (warm-started from the previous tick), then up to
        `max_settle_ticks` holding the final target until the stop thresholds are met.
        """
        cfg = self.config
        dt = 1.0 / cfg.control_rate
        start_pos, start_rot = self.forward(q_start)
        target_pos = np.asarray(target_pos, dtype=float)
        rel = matrix_to_axis_angle(start_rot.T @ target_rot)
        length, angle = float(np.linalg.norm(target_pos - start_pos)), float(np.linalg.norm(rel))
        rate = min(speed / max(length, 1e-9), angular_speed / max(angle, 1e-9))
        acc = min(accel / max(length, 1e-9), angular_accel / max(angle, 1e-9))
        qs = []
        for s in trapezoid_profile(rate, acc, dt):
            self._set_target(start_pos + s * (target_pos - start_pos), start_rot @ axis_angle_to_matrix(s * rel))
            self._step(dt)
            qs.append(self._arm_q())
        self._set_target(target_pos, target_rot)
        pos_err, rot_err = self._errors(target_pos, target_rot)
        for _ in range(cfg.max_settle_ticks):
            if pos_err < cfg.stop_position_error and rot_err < cfg.stop_rotation_error:
                break
            self._step(dt)
            qs.append(self._arm_q())
            pos_err, rot_err = self._errors(target_pos, target_rot)
        return _trajectory(q_start, np.array(qs), dt, pos_err, rot_err, self._within_reach(pos_err, rot_err))

    def joint_line(self, q_start: np.ndarray, q_goal: np.ndarray, speed: float, accel: float) -> JointTrajectory:
        """Joint-space straight line (synchronised trapezoid; speed rad/s, accel rad/s^2)."""
        dt = 1.0 / self.config.control_rate
        q_start, q_goal = np.asarray(q_start, dtype=float), np.asarray(q_goal, dtype=float)
        span = float(np.max(np.abs(q_goal - q_start)))
        s = trapezoid_profile(speed / max(span, 1e-9), accel / max(span, 1e-9), dt)
        qs = q_start[None, :] + s[:, None] * (q_goal - q_start)[None, :]
        return _trajectory(q_start, qs, dt, 0.0, 0.0, True)

    def _within_reach(self, pos_err: float, rot_err: float) -> bool:
        return pos_err <= self.config.reach_position_tol and rot_err <= self.config.reach_rotation_tol

    def _set_arm(self, q: np.ndarray) -> None:
        self.configuration.data.qpos[self.arm_qpos_adr] = q
        self.configuration.update()

    def _arm_q(self) -> np.ndarray:
        return self.configuration.data.qpos[self.arm_qpos_adr].copy()

    def _tcp(self) -> tuple[np.ndarray, np.ndarray]:
        data = self.configuration.data
        return data.site_xpos[self.tcp_site_id].copy(), data.site_xmat[self.tcp_site_id].reshape(3, 3).copy()

    def _errors(self, target_pos: np.ndarray, target_rot: np.ndarray) -> tuple[float, float]:
        pos, rot = self._tcp()
        return float(np.linalg.norm(pos - target_pos)), rotation_angle(rot, target_rot)

    def _set_target(self, pos: np.ndarray, rot: np.ndarray) -> None:
        self.frame_task.set_target(
            mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(np.asarray(rot, dtype=float)), pos)
        )

    def _step(self, dt: float) -> None:
        try:
            avoid = self.avoid_obstacles and self._obstacle_limit is not None
            limits = self.limits + [self._obstacle_limit] if avoid else self.limits
            velocity = mink.solve_ik(
                self.configuration, self.tasks, dt, self.config.solver, damping=1e-9,
                limits=limits, constraints=self.constraints,
            )
        except mink.NoSolutionFound as exc:
            raise IKError(
                f"the IK QP has no solution ({exc}); the arm is probably already closer to the table "
                "(or, avoiding obstacles, to an object) than IKConfig.table_clearance (object_clearance) "
                "allows, move it away or lower the clearance"
            ) from exc
        self.configuration.integrate_inplace(velocity, dt)


_OBSTACLE_PREFIX = "obstacle_"


def _obstacle_model(cell_config: CellConfig, obstacle_hulls: Sequence[Sequence[Path]]) -> mujoco.MjModel:
    """The kinematic model (as `kinematic_model`: arm and table-top plane only) plus one mocap
    body `obstacle_<k>` per object holding its hull meshes, in the same body frame as the cell's
    object bodies; the hulls collide with nothing in simulation (the IK only measures distances)."""
    spec = kinematic_spec(cell_config)
    for k, hulls in enumerate(obstacle_hulls, start=1):
        body = spec.worldbody.add_body(name=f"{_OBSTACLE_PREFIX}{k}", pos=[0.0, 0.0, -10.0], mocap=True)
        for h, hull in enumerate(hulls):
            spec.add_mesh(name=f"{_OBSTACLE_PREFIX}{k}_hull{h}", file=str(hull))
            body.add_geom(
                name=f"{_OBSTACLE_PREFIX}{k}_hull{h}", type=mujoco.mjtGeom.mjGEOM_MESH,
                meshname=f"{_OBSTACLE_PREFIX}{k}_hull{h}", density=0.0,
            )
    return spec.compile()


def _trajectory(
    q_start: np.ndarray, qs: np.ndarray, dt: float, pos_err: float, rot_err: float, converged: bool
) -> JointTrajectory:
    """The trajectory through `qs`, snapped to the `JOINT_STEP_RAD` grid (the IK's BLAS-computed last
    bits stay out of the physics, so an attempt runs the same on every host); velocities from it."""
    qs = snap_array(qs, JOINT_STEP_RAD)
    qd = np.diff(np.vstack([snap_array(q_start, JOINT_STEP_RAD)[None, :], qs]), axis=0) / dt
    return JointTrajectory(qs, qd, dt, pos_err, rot_err, converged)

