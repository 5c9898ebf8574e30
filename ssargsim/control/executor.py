"""Closed-loop execution of one grasp in the cell: approach, close, lift, carry to the bin, home.

Sequence: home -> pre-grasp (`pregrasp_distance` back along the approach axis, fingers opened to
width + `width_margin`) -> straight approach to the grasp -> close until the fingers stall ->
lift `lift_height` straight up (base z) -> carry to above the bin -> release -> home.

Every motion is planned before the arm moves, by the differential IK of `ssargsim.control.ik`
on the cell's kinematic model: straight TCP lines (position linear, rotation slerp) at the
control rate, and a joint-space line back to the home keyframe. If a line (to the pre-grasp, the
approach to the grasp, the lift or the carry to the drop pose) does not end within the IK reach
tolerances the attempt is `unreachable` and nothing runs. With `avoid_objects` the transit and
the approach also keep `IKConfig.object_clearance` from the other objects' hulls as they lie
when the attempt starts. The plan is then tracked by the UR5e's position actuators while
`mj_step` runs the physics. Each actuator target is the planned joint angle (ramped linearly
over the physics steps of a tick) plus the velocity and gravity feed-forward that a UR
controller applies internally: ctrl = q + (kv qd + bias) / kp. Nothing is teleported: no qpos is written during an attempt.
At the end of the lift and of the carry the real TCP is compared with the planned end pose (the
forward kinematics of the last joint targets); if it is further than `transport_position_tol` or
`transport_rotation_tol` the arm did not follow, and the attempt goes on as planned.

Outcomes (ExecutionResult.outcome, an `ssargsim.outcomes.Outcome`), in this order of precedence.
An object is *lifted* if its centre of mass rose more than `lift_detect_height` above its start
during the lift or the carry; it is *in the bin* if its centre of mass ends over the bin's inner
footprint and it was not there before the attempt. `unreachable`: see above.
`physics_error`: the simulation diverged (see `Executor.recover`). `multi_pick`: more than one
object was lifted. `transport_failed`: the arm fell behind the lift or the carry (whatever was
lifted; never `slipped`). `success`: the target, and only it, was lifted, and it ended in the
bin. `slipped`: the target alone was lifted and did not end in the bin. `missed`: nothing was
lifted, or one non-target object alone (`lifted` then names it); with no target (None: no object
was under the grasp) every lone lift is `missed`.
When the close ends, the grip is recorded beside the outcome: whether the robot touched the target
before the fingers closed, how many fingers touch it and how many press on it across the jaws, and
the pads' gap (`ExecutionResult.touched_before_close` ... `closed_gap_m`).
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, replace

import mujoco
import numpy as np

from ssargsim.control.config import ExecutorConfig
from ssargsim.control.ik import ArmIK, IKError, JointTrajectory
from ssargsim.errors import InputError, PhysicsError
from ssargsim.geometry import axis_angle_to_matrix, rotation_angle, rotation_between
from ssargsim.grasp import Grasp
from ssargsim.outcomes import Outcome
from ssargsim.sim.cell import Cell
from ssargsim.sim.gripper import FINGER_DRIVER_JOINT, PAD_GEOMS, calibrate_gripper, finger_sides, pad_gap
from ssargsim.sim.portable import GRASP_ANGLE_STEP_RAD, GRASP_POSITION_STEP_M, snap
from ssargsim.sim.robot import GRIPPER_CLOSED_CTRL, GRIPPER_MAX_WIDTH, GRIPPER_OPEN_CTRL

FrameCallback = Callable[..., None]
"""Called as callback(data) for video frames and callback(data, phase) at key phases."""

_PINCH_COSINE = math.cos(math.radians(45.0))
"""A finger's contact pinches when its normal is within 45 degrees of the closing axis."""
_FLIP_Z = axis_angle_to_matrix(np.array([0.0, 0.0, math.pi]))
"""A parallel gripper turned by pi about its approach axis makes the same grasp."""
_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC, mujoco.mjtWarning.mjWARN_BADQVEL, mujoco.mjtWarning.mjWARN_BADQPOS,
)
_RECOVER_HINT = "call Executor.recover() or Cell.reset_home() before the next attempt"


@dataclass(frozen=True)
class ExecutionResult:
    """What happened in one attempt; `to_dict` gives a JSON-serialisable dict.

    Ids are object ids (1..N); positions are centres of mass in the base frame (m). The three
    wall-clock times are excluded from ==, so equal inputs give equal results. After a physics
    error only `collisions`, `collided`, `table_contact`, `sim_time_s`, the times and `error` are
    measured: the object fields are empty and `disturbance_m` is None.
    """

    outcome: Outcome
    """How the attempt ended (see the module docstring); a string value is converted."""
    target: int | None
    """The object aimed at, None if no object was under the grasp (then every object is a
    non-target object)."""
    lifted: tuple[int, ...] = ()
    """Objects lifted; for `missed` a lone non-target object."""
    released: tuple[int, ...] = ()
    """Objects still lifted when the fingers opened over the bin (one of these that is not in
    the bin bounced out)."""
    in_bin: tuple[int, ...] = ()
    """Objects that entered the bin during the attempt."""
    collisions: int = 0
    """Distinct non-target objects that touched a robot geom from home to the end of the close."""
    collided: tuple[int, ...] = ()
    """Their ids."""
    table_contact: bool = False
    """True if a robot geom touched the table during the attempt."""
    displacement_m: dict[int, float] = field(default_factory=dict)
    """Start-to-end displacement of every non-target object (m); all 0 if nothing was executed,
    empty after a physics error."""
    disturbance_m: float | None = 0.0
    """Mean displacement of the non-target objects still on the table (neither in the bin nor
    lost); 0 if there are none, None after a physics error."""
    lost: tuple[int, ...] = ()
    """Objects that started in the workspace and ended outside it (not in the bin) or fell."""
    sim_time_s: float = 0.0
    execution_time_s: float = field(default=0.0, compare=False)
    """Wall time of `execute` (s)."""
    ik_time_s: float = field(default=0.0, compare=False)
    """Wall time of the IK planning of every segment (s, part of execution_time_s)."""
    physics_time_s: float = field(default=0.0, compare=False)
    """Wall time of the physics stepping (s, part of execution_time_s)."""
    touched_before_close: bool = False
    """A robot geom touched the target before the fingers began to close (on the way down or
    while settling there: fingers landing on it, or brushing its sides)."""
    fingers_on_target: int = 0
    """How many fingers (0, 1 or 2; any link of the finger, pad or not) touched the target when
    the close ended: 0 after a close beside it or on nothing."""
    fingers_pinching: int = 0
    """Of those, how many pressed on it across the jaws (a contact normal within 45 degrees of the
    closing axis): 2 is a pinch; fingers resting on its top press along the approach instead."""
    closed_gap_m: float | None = None
    """The gap between the pads' inner faces when the close ended (m): about the target's width
    across the pads after a pinch, 0 after closing on nothing; None if the fingers never closed."""
    error: str | None = None
    """Why, for `physics_error` (the divergence), `unreachable` (the segment, its end pose and the
    IK residual) and `transport_failed` (the segment and the TCP's distance from its end pose;
    also kept for a `multi_pick` whose arm fell behind)."""

    def __post_init__(self) -> None:
        try:
            outcome = Outcome(self.outcome)
        except ValueError:
            raise InputError(f"outcome must be one of {[o.value for o in Outcome]}, got {self.outcome!r}") from None
        object.__setattr__(self, "outcome", outcome)

    def to_dict(self) -> dict:
        """Plain JSON types: the outcome's value, lists for tuples, string displacement keys."""
        out = {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}
        out["outcome"] = self.outcome.value
        out["displacement_m"] = {str(k): v for k, v in self.displacement_m.items()}
        return out


@dataclass(frozen=True, eq=False)
class _Plan:
    """Every joint trajectory of an attempt, planned before the arm moves."""

    open_ctrl: float
    to_pregrasp: JointTrajectory
    approach: JointTrajectory
    lift: JointTrajectory
    carry: JointTrajectory
    lift_end: tuple[np.ndarray, np.ndarray]
    """TCP position (m) and rotation of the last lift target (forward kinematics, base frame)."""
    carry_end: tuple[np.ndarray, np.ndarray]
    """The same for the carry (the drop pose as planned)."""
    home_after_lift: JointTrajectory
    """Used when nothing was lifted (the carry is skipped)."""
    home_after_carry: JointTrajectory


@dataclass
class _AttemptState:
    """Book-keeping of the attempt being executed."""

    target: int | None
    callback: FrameCallback | None
    next_frame: float
    q_cmd: np.ndarray
    """The last arm joint targets (rad)."""
    warnings: np.ndarray
    """MuJoCo's counts of the instability warnings when the attempt started."""
    steps: int = 0
    watch_objects: bool = True
    collided: set[int] = field(default_factory=set)
    table_contact: bool = False
    target_touched: bool = False
    """A robot geom has touched the target while objects were watched (until the close ended)."""
    transport_error: str | None = None
    """Why the arm did not follow the lift or the carry (the first segment it fell behind)."""


class Executor:
    """Runs grasp attempts in a cell: mutates `cell.data`, one attempt at a time."""

    def __init__(self, cell: Cell, config: ExecutorConfig = ExecutorConfig()) -> None:
        self.cell = cell
        self.config = config
        hulls = [placed.asset.hull_meshes for placed in cell.objects] if config.avoid_objects else ()
        self.ik = ArmIK(cell.config, config.ik, hulls)
        self.gripper = calibrate_gripper(cell.config)
        m = cell.model
        self._dt = 1.0 / config.ik.control_rate
        self._substeps = max(1, round(self._dt / m.opt.timestep))
        self._arm_act = _as_slice(cell.arm_actuator_ids)
        self._arm_qpos = _as_slice(cell.arm_qpos_adr)
        self._arm_dof = _as_slice(cell.arm_dof_adr)
        self._kp = m.actuator_gainprm[cell.arm_actuator_ids, 0].copy()
        self._kv = -m.actuator_biasprm[cell.arm_actuator_ids, 2].copy()
        self._driver_dof = int(m.jnt_dofadr[m.joint(FINGER_DRIVER_JOINT).id])
        # Geom classes for the contact book-keeping: -1 robot, -2 table, k > 0 object k, 0 other.
        code = cell.geom_object_id.astype(np.int64)
        code[np.isin(m.geom_bodyid, cell.robot_body_ids)] = -1
        code[cell.table_geom_id] = -2
        self._geom_code = code
        self._is_robot = code == -1
        self._finger_side = finger_sides(m)
        self._pads = (m.geom(PAD_GEOMS[0]).id, m.geom(PAD_GEOMS[1]).id)
        self._bodies = cell.object_body_ids.astype(int)  # an empty cell gives a float array
        self._linvel_dofs = cell.object_dof_adr[:, None] + np.arange(3)[None, :]
        self._robot_qpos = m.jnt_qposadr[np.flatnonzero(np.isin(m.jnt_bodyid, cell.robot_body_ids))]
        self._state: _AttemptState | None = None

    def execute(
        self, grasp: Grasp, target: int | None, frame_callback: FrameCallback | None = None
    ) -> ExecutionResult:
        """Attempts `grasp` for object `target` (1..N, or None if no object is under the grasp),
        starting from the arm's current state (home). `frame_callback(data, phase=None)` runs at
        `frame_rate` Hz of simulated time (video), and once with phase 'grasp' and 'lift' when
        those end (key frames). Raises ValueError for a target that is not an object id."""
        n = len(self.cell.objects)
        if target is not None and not (isinstance(target, (int, np.integer)) and 1 <= target <= n):
            raise InputError(f"target must be an object id in 1..{n} or None (no object under the grasp), got {target!r}")
        wall = time.perf_counter()
        grasp = replace(  # a planner's host-dependent last bits stay out of the physics
            grasp, position=tuple(snap(grasp.position, GRASP_POSITION_STEP_M)),
            rotvec=tuple(snap(grasp.rotvec, GRASP_ANGLE_STEP_RAD)), width=snap([grasp.width], GRASP_POSITION_STEP_M)[0],
        )
        plan = self._plan(grasp, target)
        ik_time = time.perf_counter() - wall
        if isinstance(plan, str):
            unmoved = {k: 0.0 for k in range(1, n + 1) if k != target}
            return ExecutionResult(
                Outcome.UNREACHABLE, target, displacement_m=unmoved, error=plan, ik_time_s=ik_time,
                execution_time_s=time.perf_counter() - wall,
            )
        d = self.cell.data
        state = self._state = _AttemptState(
            target, frame_callback, d.time, d.qpos[self._arm_qpos].copy(), self._warning_counts()
        )
        physics_start = time.perf_counter()
        try:
            with _sleeping(self.cell.model, self.config):
                fields = self._run(plan)
        except PhysicsError as error:
            fields = {
                "outcome": Outcome.PHYSICS_ERROR, "target": target, "collisions": len(state.collided),
                "collided": tuple(sorted(state.collided)), "table_contact": state.table_contact,
                "disturbance_m": None, "sim_time_s": state.steps * self.cell.model.opt.timestep, "error": str(error),
            }
        end = time.perf_counter()
        return ExecutionResult(
            **fields, ik_time_s=ik_time, physics_time_s=end - physics_start, execution_time_s=end - wall
        )

    def recover(self) -> None:
        """Makes the cell usable after a physics error: arm and gripper at home, objects whose
        pose is not finite back at their initial pose, velocities zero, warnings cleared."""
        cell, m, d = self.cell, self.cell.model, self.cell.data
        key = m.key("home").id
        d.qpos[self._robot_qpos] = m.key_qpos[key][self._robot_qpos]
        for adr in cell.object_qpos_adr:  # the home keyframe holds the initial poses as the physics took them
            if not np.all(np.isfinite(d.qpos[adr : adr + 7])):
                d.qpos[adr : adr + 7] = m.key_qpos[key][adr : adr + 7]
        d.qvel[:] = 0.0
        d.qacc_warmstart[:] = 0.0
        d.act[:] = 0.0
        d.ctrl[:] = m.key_ctrl[key]
        d.qfrc_applied[:] = 0.0
        d.xfrc_applied[:] = 0.0
        for warning in d.warning:
            warning.number = 0
        mujoco.mj_forward(m, d)

    # --- planning -------------------------------------------------------------------------

    def _plan(self, grasp: Grasp, target: int | None) -> _Plan | str:
        """The trajectories of every segment, or why the grasp is unreachable. With
        `avoid_objects` the transit and the approach keep clear of every object but `target`."""
        cfg, ik = self.config, self.ik
        q0 = self.cell.data.qpos[self._arm_qpos].copy()
        rot = _closest_symmetric(grasp.rotation, ik.forward(q0)[1])
        pos = np.asarray(grasp.position, dtype=float)
        pregrasp = pos - cfg.pregrasp_distance * rot[:, 2]
        lift_pos = pos + np.array([0.0, 0.0, cfg.lift_height])
        bx, by = self.cell.config.bin_center
        drop_pos = np.array([bx, by, max(cfg.carry_height, lift_pos[2])])
        drop_rot = _closest_symmetric(rotation_between(rot[:, 2], np.array([0.0, 0.0, -1.0])) @ rot, rot)
        # The IK sees the fingers closed on the grasp width: closing sweeps the fingertips
        # forward, so that is their deepest reach toward the table.
        ik.set_gripper_qpos(self.gripper.qpos_for_ctrl(self.gripper.ctrl_for_width(grasp.width)))
        if cfg.avoid_objects and len(self._bodies):
            d = self.cell.data
            ik.set_obstacles(np.hstack([d.xpos[self._bodies], d.xquat[self._bodies]]), exclude=target)
        try:
            ik.avoid_obstacles = cfg.avoid_objects
            to_pregrasp = self._line(q0, pregrasp, rot, cfg.transit_speed)
            if not to_pregrasp.converged:
                return _unreachable("pre-grasp", pregrasp, to_pregrasp)
            approach = self._line(to_pregrasp.final, pos, rot, cfg.approach_speed)
            if not approach.converged:
                return _unreachable("grasp", pos, approach)
            ik.avoid_obstacles = False
            lift = self._line(approach.final, lift_pos, rot, cfg.lift_speed)
            if not lift.converged:
                return _unreachable("lift", lift_pos, lift)
            carry = self._line(lift.final, drop_pos, drop_rot, cfg.carry_speed)
            if not carry.converged:
                return _unreachable("carry (drop)", drop_pos, carry)
        except IKError as error:
            return f"IK failed while planning: {error}"
        finally:
            ik.avoid_obstacles = False
        return _Plan(
            open_ctrl=self.gripper.ctrl_for_width(min(grasp.width + cfg.width_margin, GRIPPER_MAX_WIDTH)),
            to_pregrasp=to_pregrasp, approach=approach, lift=lift, carry=carry,
            lift_end=ik.forward(lift.final), carry_end=ik.forward(carry.final),
            home_after_lift=self._home_from(lift.final), home_after_carry=self._home_from(carry.final),
        )

    def _line(self, q_start: np.ndarray, pos: np.ndarray, rot: np.ndarray, speed: float) -> JointTrajectory:
        cfg = self.config
        return self.ik.track_line(q_start, pos, rot, speed, cfg.linear_accel, cfg.angular_speed, cfg.angular_accel)

    def _home_from(self, q: np.ndarray) -> JointTrajectory:
        return self.ik.joint_line(q, self.ik.home_q, self.config.home_joint_speed, self.config.home_joint_accel)

    # --- execution ------------------------------------------------------------------------

    def _run(self, plan: _Plan) -> dict:
        cfg, state, d = self.config, self._state, self.cell.data
        start = d.xipos[self._bodies].copy()
        self._emit_frame()
        # Until the fingers have closed, touching a non-target object counts as a collision.
        self._follow(plan.to_pregrasp, plan.open_ctrl)
        self._follow(plan.approach, plan.open_ctrl)
        self._hold(plan.approach.final, plan.open_ctrl, cfg.settle_time)
        grip: dict = {"touched_before_close": state.target_touched}
        self._close(plan.approach.final)
        grip.update(self._grip())
        self._emit_phase("grasp")
        state.watch_objects = False

        max_rise = np.zeros(len(self._bodies))
        self._follow(plan.lift, GRIPPER_CLOSED_CTRL, start, max_rise)
        self._check_tracking("lift", plan.lift_end)
        self._hold(plan.lift.final, GRIPPER_CLOSED_CTRL, cfg.hold_time)
        self._emit_phase("lift")
        released = np.zeros(len(self._bodies), dtype=bool)
        if self._raised(start).any():
            self._follow(plan.carry, GRIPPER_CLOSED_CTRL, start, max_rise)
            self._check_tracking("carry", plan.carry_end)
            released = self._raised(start)
            self._hold(plan.carry.final, GRIPPER_OPEN_CTRL, cfg.release_time)
            self._follow(plan.home_after_carry, GRIPPER_OPEN_CTRL)
        else:
            self._follow(plan.home_after_lift, GRIPPER_OPEN_CTRL)
        self._emit_frame()
        return {**self._evaluate(start, max_rise, released), **grip}

    def _follow(
        self, traj: JointTrajectory, gripper_ctrl: float, start: np.ndarray | None = None,
        max_rise: np.ndarray | None = None,
    ) -> None:
        """Tracks a trajectory; with `start`, records each object's largest COM rise in max_rise."""
        for q, qd in zip(traj.q, traj.qd):
            self._tick(q, qd, gripper_ctrl)
            if max_rise is not None:
                np.maximum(max_rise, self.cell.data.xipos[self._bodies, 2] - start[:, 2], out=max_rise)

    def _check_tracking(self, segment: str, planned: tuple[np.ndarray, np.ndarray]) -> None:
        """Records a transport failure if the real TCP is beyond the transport tolerances of the
        planned end pose of `segment` (the first such segment is kept)."""
        cfg, d, state = self.config, self.cell.data, self._state
        site = self.cell.tcp_site_id
        pos_error = float(np.linalg.norm(d.site_xpos[site] - planned[0]))
        rot_error = rotation_angle(d.site_xmat[site].reshape(3, 3), planned[1])
        if state.transport_error is None and (
            pos_error > cfg.transport_position_tol or rot_error > cfg.transport_rotation_tol
        ):
            state.transport_error = (
                f"the arm did not follow the {segment}: the TCP ended {1000 * pos_error:.1f} mm / "
                f"{math.degrees(rot_error):.1f} deg from the planned end pose (tolerance "
                f"ExecutorConfig.transport_position_tol = {1000 * cfg.transport_position_tol:.1f} mm / "
                f"transport_rotation_tol = {math.degrees(cfg.transport_rotation_tol):.1f} deg)"
            )

    def _hold(self, q: np.ndarray, gripper_ctrl: float, duration: float) -> None:
        for _ in range(round(duration / self._dt)):
            self._tick(q, np.zeros(6), gripper_ctrl)

    def _close(self, q: np.ndarray) -> None:
        """Closes the fingers until they stall (or `close_timeout`), holding the arm at q."""
        cfg, d = self.config, self.cell.data
        stalled = 0
        for tick in range(1, round(cfg.close_timeout / self._dt) + 1):
            self._tick(q, np.zeros(6), GRIPPER_CLOSED_CTRL)
            slow = abs(d.qvel[self._driver_dof]) < cfg.stall_velocity and tick * self._dt >= cfg.close_min_time
            stalled = stalled + 1 if slow else 0
            if stalled >= cfg.stall_ticks:
                return

    def _grip(self) -> dict:
        """How the fingers hold the target now (after the close): `fingers_on_target`,
        `fingers_pinching`, `closed_gap_m`."""
        d, target, tcp = self.cell.data, self._state.target, self.cell.tcp_site_id
        touching: set[int] = set()
        pinching: set[int] = set()
        if target is not None and d.ncon:
            geom = d.contact.geom
            across = np.abs(d.contact.frame[:, :3] @ d.site_xmat[tcp].reshape(3, 3)[:, 0]) > _PINCH_COSINE
            for mine, theirs in ((0, 1), (1, 0)):
                side = self._finger_side[geom[:, mine]]
                on_target = (self._geom_code[geom[:, theirs]] == target) & (side > 0)
                touching.update(int(k) for k in side[on_target])
                pinching.update(int(k) for k in side[on_target & across])
        return {"fingers_on_target": len(touching), "fingers_pinching": len(pinching),
                "closed_gap_m": pad_gap(self.cell.model, d, self._pads, tcp)}

    def _tick(self, q_target: np.ndarray, qd_target: np.ndarray, gripper_ctrl: float) -> None:
        """One control period: the arm targets ramp from the previous targets to q_target."""
        m, d, state = self.cell.model, self.cell.data, self._state
        d.ctrl[self.cell.gripper_actuator_id] = gripper_ctrl
        feedforward = (self._kv * qd_target + d.qfrc_bias[self._arm_dof]) / self._kp
        previous, delta, n = state.q_cmd, q_target - state.q_cmd, self._substeps
        ramp = previous + (np.arange(1, n + 1)[:, None] / n) * delta + feedforward  # row j - 1: substep j
        for targets in ramp:
            d.ctrl[self._arm_act] = targets
            mujoco.mj_step(m, d)
            if d.ncon:
                self._record_contacts()
            if state.callback is not None and d.time >= state.next_frame - 1e-9:
                self._emit_frame()
        state.q_cmd = q_target
        state.steps += n
        self._check_physics()

    def _emit_frame(self) -> None:
        state = self._state
        if state.callback is not None:
            state.callback(self.cell.data)
            state.next_frame += 1.0 / self.config.frame_rate

    def _emit_phase(self, phase: str) -> None:
        """Tells the callback a phase ended ('grasp': fingers closed, 'lift': object raised)."""
        if self._state.callback is not None:
            self._state.callback(self.cell.data, phase)

    def _record_contacts(self) -> None:
        geom = self.cell.data.contact.geom
        if not self._is_robot[geom].any():  # most steps: the robot touches nothing
            return
        state, pairs = self._state, self._geom_code[geom]
        robot = pairs == -1
        other = np.where(robot[:, 0], pairs[:, 1], pairs[:, 0])[robot[:, 0] | robot[:, 1]]
        if (other == -2).any():
            state.table_contact = True
        if state.watch_objects:  # with no target (None) every object touched counts
            state.collided.update(int(k) for k in other[other > 0] if k != state.target)
            state.target_touched |= state.target is not None and bool((other == state.target).any())

    def _check_physics(self) -> None:
        """Raises PhysicsError on MuJoCo instability warnings, non-finite state or runaway speed."""
        d = self.cell.data
        new = self._warning_counts() > self._state.warnings
        warned = [w.name for w, n in zip(_INSTABILITY_WARNINGS, new) if n]
        if warned:
            raise PhysicsError(
                f"MuJoCo reported {', '.join(warned)} at t = {d.time:.3f} s (it may have reset the state); "
                + _RECOVER_HINT
            )
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise PhysicsError(f"non-finite qpos or qvel at t = {d.time:.3f} s; " + _RECOVER_HINT)
        # Objects that fell off the table fall freely (the floor does not collide): not an error.
        above = d.xipos[self._bodies, 2] > self.config.lost_height
        if above.any():
            speed = np.linalg.norm(d.qvel[self._linvel_dofs[above]], axis=1).max()
            if speed > self.config.max_speed:
                raise PhysicsError(
                    f"an object moves at {speed:.0f} m/s at t = {d.time:.3f} s (> {self.config.max_speed} m/s); "
                    + _RECOVER_HINT
                )

    def _warning_counts(self) -> np.ndarray:
        return np.array([self.cell.data.warning[w].number for w in _INSTABILITY_WARNINGS])

    # --- evaluation -----------------------------------------------------------------------

    def _raised(self, start: np.ndarray) -> np.ndarray:
        """Objects whose COM is now more than `lift_detect_height` above its start."""
        return self.cell.data.xipos[self._bodies, 2] - start[:, 2] > self.config.lift_detect_height

    def _in_bin(self, com: np.ndarray) -> np.ndarray:
        (bx, by), (hx, hy, hz) = self.cell.config.bin_center, self.cell.config.bin_half_extents
        return (
            (np.abs(com[:, 0] - bx) <= hx) & (np.abs(com[:, 1] - by) <= hy)
            & (com[:, 2] > 0.0) & (com[:, 2] <= 2.0 * hz + self.config.bin_height_margin)
        )

    def _in_workspace(self, com: np.ndarray) -> np.ndarray:
        return np.array([self.cell.in_workspace(p, self.config.workspace_margin) for p in com], dtype=bool)

    def _evaluate(self, start: np.ndarray, max_rise: np.ndarray, released: np.ndarray) -> dict:
        cfg, state = self.config, self._state
        end = self.cell.data.xipos[self._bodies].copy()
        ids = np.arange(1, len(self._bodies) + 1)
        was_in_bin = self._in_bin(start)
        lifted = ids[(max_rise > cfg.lift_detect_height) & ~was_in_bin]
        in_bin = self._in_bin(end) & ~was_in_bin
        lost = self._in_workspace(start) & ~in_bin & (~self._in_workspace(end) | (end[:, 2] < cfg.lost_height))
        if len(lifted) > 1:
            outcome = Outcome.MULTI_PICK
        elif state.transport_error is not None:
            outcome = Outcome.TRANSPORT_FAILED
        elif state.target is not None and list(lifted) == [state.target]:
            outcome = Outcome.SUCCESS if in_bin[state.target - 1] else Outcome.SLIPPED
        else:
            outcome = Outcome.MISSED
        moved = np.linalg.norm(end - start, axis=1)
        others = ids != (0 if state.target is None else state.target)
        on_table = others & ~in_bin & ~lost & ~was_in_bin
        return {
            "outcome": outcome, "target": state.target, "lifted": tuple(int(k) for k in lifted),
            "released": tuple(int(k) for k in ids[released]), "in_bin": tuple(int(k) for k in ids[in_bin]),
            "collisions": len(state.collided), "collided": tuple(sorted(state.collided)),
            "table_contact": state.table_contact,
            "displacement_m": {int(k): float(moved[k - 1]) for k in ids[others]},
            "disturbance_m": float(moved[on_table].mean()) if on_table.any() else 0.0,
            "lost": tuple(int(k) for k in ids[lost]), "sim_time_s": state.steps * self.cell.model.opt.timestep,
            "error": state.transport_error,
        }


@contextlib.contextmanager
def _sleeping(model: mujoco.MjModel, config: ExecutorConfig) -> Iterator[None]:
    """Enables island sleeping (if configured) and restores the model's options afterwards."""
    options = model.opt
    flags, tolerance = options.enableflags, options.sleep_tolerance
    if config.sleep:
        options.enableflags = flags | int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        options.sleep_tolerance = config.sleep_tolerance
    try:
        yield
    finally:
        options.enableflags, options.sleep_tolerance = flags, tolerance


def _closest_symmetric(rot: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """rot, or rot turned by pi about its z axis (the same parallel-jaw grasp): the closer to
    `reference`, which saves wrist rotation."""
    flipped = rot @ _FLIP_Z
    return flipped if rotation_angle(flipped, reference) < rotation_angle(rot, reference) else rot


def _unreachable(name: str, pos: np.ndarray, traj: JointTrajectory) -> str:
    """Why the line of segment `name` to `pos` (m) is unreachable: its IK residual."""
    return (
        f"{name} pose at {np.round(pos, 4).tolist()} m is unreachable: IK error {1000 * traj.pos_error_m:.1f} mm / "
        f"{math.degrees(traj.rot_error_rad):.1f} deg (tolerance in IKConfig.reach_position_tol / reach_rotation_tol)"
    )


def _as_slice(indices: np.ndarray) -> slice:
    """A contiguous index array as a slice (faster MjData access)."""
    first = int(indices[0])
    if not np.array_equal(indices, np.arange(first, first + len(indices))):
        raise InputError(f"expected contiguous indices, got {indices.tolist()}")
    return slice(first, first + len(indices))
