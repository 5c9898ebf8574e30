"""The Robotiq 2F-85 opening against its control, calibrated in simulation (metres)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from ssargsim.sim.cell import kinematic_model, robot_collision_geoms
from ssargsim.sim.config import CellConfig
from ssargsim.sim.robot import (
    GRIPPER_ACTUATOR, GRIPPER_CLOSED_CTRL, GRIPPER_OPEN_CTRL, GRIPPER_PREFIX, TABLE_GEOM, TCP_SITE,
)

FINGER_DRIVER_JOINT = GRIPPER_PREFIX + "right_driver_joint"
PAD_GEOMS = (GRIPPER_PREFIX + "right_pad1", GRIPPER_PREFIX + "left_pad1")
_FINGER_SIDES = (GRIPPER_PREFIX + "right_", GRIPPER_PREFIX + "left_")


def finger_sides(model: mujoco.MjModel) -> np.ndarray:
    """(ngeom,) int8: 1 for the colliding geoms of the right finger's links, 2 for the left's,
    0 for every other geom."""
    side = np.zeros(model.ngeom, dtype=np.int8)
    for g in robot_collision_geoms(model)[1]:
        name = model.body(int(model.geom_bodyid[g])).name
        for index, prefix in enumerate(_FINGER_SIDES, start=1):
            if name.startswith(prefix):
                side[g] = index
    return side


def pad_gap(model: mujoco.MjModel, data: mujoco.MjData, pads: tuple[int, int], tcp: int) -> float:
    """Distance (m) between the inner faces of the two pad geoms `pads` along the TCP site
    `tcp`'s closing axis (x), in the current state of `data`; 0 when they meet."""
    closing = data.site_xmat[tcp].reshape(3, 3)[:, 0]
    x = [closing @ (data.geom_xpos[g] - data.site_xpos[tcp]) for g in pads]
    half = [np.abs(closing @ data.geom_xmat[g].reshape(3, 3)) @ model.geom_size[g] for g in pads]
    return float(max(0.0, abs(x[0] - x[1]) - half[0] - half[1]))


@dataclass(frozen=True, eq=False)
class GripperCalibration:
    """Opening of the 2F-85 against its control, measured in simulation (`calibrate_gripper`).

    ctrl: (K,) increasing controls (0 = open .. 255 = closed). gap_m: (K,) distance between the
    inner faces of the pads (m), decreasing. tip_depth_m: (K,) how far the fingertips reach
    beyond the TCP along the approach axis (m): the fingers sweep forward as they close, from
    11 mm open to 23 mm closed. joint_qpos: (K, 8) gripper joint angles (rad).
    """

    ctrl: np.ndarray
    gap_m: np.ndarray
    tip_depth_m: np.ndarray
    joint_qpos: np.ndarray

    def ctrl_for_width(self, width: float) -> float:
        """The control that opens the pads to `width` (m), clipped to the stroke."""
        return float(np.interp(width, self.gap_m[::-1], self.ctrl[::-1]))

    def tip_depth_for_width(self, width: float) -> float:
        """Fingertip reach (m) beyond the TCP once the pads have closed on `width` (m).

        A top-down grasp of an object on the table needs a TCP at least this plus
        IKConfig.finger_table_clearance high (up to the 5 mm reach tolerance), or it is
        unreachable.
        """
        return float(np.interp(self.ctrl_for_width(width), self.ctrl, self.tip_depth_m))

    def qpos_for_ctrl(self, ctrl: float) -> np.ndarray:
        """Gripper joint angles (rad) at rest under `ctrl` with nothing between the fingers."""
        return np.array([np.interp(ctrl, self.ctrl, column) for column in self.joint_qpos.T])


@functools.lru_cache(maxsize=4)
def calibrate_gripper(cell_config: CellConfig, levels: int = 18) -> GripperCalibration:
    """Simulates the free gripper (arm held at home, pointing down) at `levels` controls and
    measures the pad gap and the fingertip reach; once per cell configuration (cached, ~1 s).

    On the menagerie 2F-85: ctrl 0 -> 85 mm, 100 -> 53 mm, 200 -> 17 mm, 255 -> 0 mm.
    """
    model = kinematic_model(cell_config)
    data = mujoco.MjData(model)
    home = model.key("home").id
    driver_dof = model.jnt_dofadr[model.joint(FINGER_DRIVER_JOINT).id]
    gripper_joints = [j for j in range(model.njnt) if model.joint(j).name.startswith(GRIPPER_PREFIX)]
    qpos_adr = model.jnt_qposadr[gripper_joints]
    actuator = model.actuator(GRIPPER_ACTUATOR).id
    tcp = model.site(TCP_SITE).id
    pads = (model.geom(PAD_GEOMS[0]).id, model.geom(PAD_GEOMS[1]).id)
    _, fingers = robot_collision_geoms(model)
    table = model.geom(TABLE_GEOM).id  # the plane z = 0 in the kinematic model
    fromto = np.zeros(6)
    ctrls = np.linspace(GRIPPER_OPEN_CTRL, GRIPPER_CLOSED_CTRL, levels)
    gaps, depths, joint_qpos = [], [], []
    for ctrl in ctrls:
        mujoco.mj_resetDataKeyframe(model, data, home)
        data.ctrl[actuator] = ctrl
        for step in range(1000):
            mujoco.mj_step(model, data)
            if step > 50 and abs(data.qvel[driver_dof]) < 2e-3:
                break
        gaps.append(pad_gap(model, data, pads, tcp))
        clearance = min(mujoco.mj_geomDistance(model, data, g, table, 1.0, fromto) for g in fingers)
        depths.append(data.site_xpos[tcp][2] - clearance)
        joint_qpos.append(data.qpos[qpos_adr].copy())
    return GripperCalibration(ctrls, np.array(gaps), np.array(depths), np.array(joint_qpos))
