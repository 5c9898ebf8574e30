"""The work cell: UR5e + Robotiq 2F-85 on a table, a drop bin, a fixed D435i, and the objects.

The model is composed with MjSpec: the menagerie UR5e and 2F-85 (resolved by mujoco-menagerie
through MENAGERIE_ROOT), the cell's own MJCF (`assets/ur5e_robotiq/cell.xml`: table, bin,
lights), and one free body per scene object. The world frame is the robot base frame.
"""

from __future__ import annotations

from collections.abc import Sequence
import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from ssargsim.paths import CELL_ASSETS_DIR, ensure_menagerie_root
from ssargsim.sim.camera import camera_frame_mujoco
from ssargsim.sim.config import CellConfig
from ssargsim.sim.objects import ObjectAsset
from ssargsim.sim.portable import snap_inertia, snap_mass, snap_position, snap_quaternion
from ssargsim.sim.robot import (
    ARM_JOINTS, ARM_PREFIX, CAMERA_NAME, GRIPPER_ACTUATOR, GRIPPER_PREFIX, OBJECT_PREFIX, OVERVIEW_CAMERA, TABLE_GEOM,
    TCP_OFFSET, TCP_SITE,
)

@dataclass(frozen=True)
class PlacedObject:
    """An object instance of a scene: its asset and its initial pose in the base frame."""

    asset: ObjectAsset
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    """Orientation (w, x, y, z) of the object frame in the base frame."""


def _load_menagerie_spec(robot: str, entry: str) -> mujoco.MjSpec:
    ensure_menagerie_root()
    import mujoco_menagerie

    return mujoco.MjSpec.from_file(str(mujoco_menagerie.get(robot).xml(entry)))


def _add_object(spec: mujoco.MjSpec, index: int, placed: PlacedObject, config: CellConfig) -> None:
    """Adds one free object body `object_<index>` with a textured visual mesh and convex hulls;
    their sliding friction is the asset's material friction times `config.object_friction_scale`."""
    asset = placed.asset
    tag = f"{OBJECT_PREFIX}{index}"
    spec.add_mesh(name=f"{tag}_visual", file=str(asset.visual_mesh))
    material = spec.add_material(name=f"{tag}_material", rgba=list(asset.rgba), specular=0.2)
    if asset.texture is not None:
        spec.add_texture(name=f"{tag}_texture", type=mujoco.mjtTexture.mjTEXTURE_2D, file=str(asset.texture))
        material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = f"{tag}_texture"
        material.rgba = [1.0, 1.0, 1.0, 1.0]
    body = spec.worldbody.add_body(
        name=tag, pos=snap_position(placed.position), quat=snap_quaternion(placed.quaternion)
    )
    body.add_freejoint(name=f"{tag}_joint")
    body.mass = snap_mass(asset.mass)
    body.ipos = snap_position(asset.com)
    body.fullinertia = snap_inertia(asset.inertia)
    body.explicitinertial = True
    body.add_geom(
        name=f"{tag}_visual",
        type=mujoco.mjtGeom.mjGEOM_MESH,
        meshname=f"{tag}_visual",
        material=f"{tag}_material",
        contype=0,
        conaffinity=0,
        group=2,
        density=0.0,
    )
    sliding = asset.friction * config.object_friction_scale
    friction = [sliding, config.object_friction_torsional, config.object_friction_rolling]
    for k, hull in enumerate(asset.hull_meshes):
        spec.add_mesh(name=f"{tag}_hull{k}", file=str(hull))
        body.add_geom(
            name=f"{tag}_hull{k}",
            type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=f"{tag}_hull{k}",
            group=3,
            density=0.0,
            friction=friction,
            condim=3,  # torsional friction comes from the pads (condim 4) where it matters
            rgba=[0.8, 0.3, 0.3, 0.5],
        )


def _look_at_quat(position: Sequence[float], target: Sequence[float], up: Sequence[float]) -> np.ndarray:
    """MuJoCo camera orientation (w, x, y, z): -z toward `target`, +y toward `up`."""
    rotation = camera_frame_mujoco(np.asarray(position), np.asarray(target), np.asarray(up))
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, rotation.reshape(-1))
    return quat


def build_spec(config: CellConfig, objects: Sequence[PlacedObject] = ()) -> mujoco.MjSpec:
    """Composes the cell and the given objects into one MjSpec (not yet compiled)."""
    spec = mujoco.MjSpec.from_file(str(CELL_ASSETS_DIR / "cell.xml"))
    arm = _load_menagerie_spec("universal_robots_ur5e", "ur5e")
    gripper = _load_menagerie_spec("robotiq_2f85", "2f85")
    for key in list(arm.keys):
        arm.delete(key)
    for geom in gripper.geoms:
        if geom.name.endswith(("pad1", "pad2")):
            geom.friction = [config.pad_friction * config.object_friction_scale, geom.friction[1], geom.friction[2]]
            geom.condim = config.pad_condim
    # An attach keeps the parent's solver options (the gripper's impratio=10 would be dropped
    # with a warning); align them here and set the cell's own options on the root below.
    gripper.option.impratio = arm.option.impratio = spec.option.impratio
    arm.attach(gripper, site=arm.site("attachment_site"), prefix=GRIPPER_PREFIX[len(ARM_PREFIX) :])
    spec.attach(arm, frame=spec.worldbody.add_frame(), prefix=ARM_PREFIX)
    spec.option.timestep = config.timestep
    spec.option.impratio = config.impratio
    spec.option.cone = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}[
        config.cone
    ]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    cam = config.camera
    spec.visual.global_.offwidth = max(cam.width, 1280)
    spec.visual.global_.offheight = max(cam.height, 960)
    spec.visual.quality.offsamples = config.render_samples
    spec.visual.map.znear = cam.znear / spec.stat.extent if spec.stat.extent > 0 else 0.01

    gripper_base = spec.body(f"{GRIPPER_PREFIX}base")
    # TCP: midway between the finger pads (mid-stroke); z = approach, x = closing direction.
    gripper_base.add_site(
        name=TCP_SITE, pos=[0.0, 0.0, TCP_OFFSET], quat=[np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5)],
        size=[0.004], rgba=[1, 0, 1, 1], group=5,
    )

    (tx, ty), (hx, hy, hz) = config.table_center_xy, config.table_half_extents
    spec.worldbody.add_geom(
        name=TABLE_GEOM, type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz], pos=[tx, ty, -hz],
        material="table", friction=[config.table_friction * config.object_friction_scale, 0.005, 0.0001], condim=3,
    )
    _add_bin(spec, config)
    position = np.asarray(cam.position, dtype=float)
    camera = spec.worldbody.add_camera(
        name=CAMERA_NAME, pos=snap_position(position),
        quat=snap_quaternion(_look_at_quat(position, cam.look_at, cam.up_hint)),
    )
    camera.resolution = [cam.width, cam.height]
    camera.sensor_size = [cam.width * 1e-6, cam.height * 1e-6]  # 1 µm pixels: lengths = pixels × 1e-6
    camera.focal_pixel = [cam.fx, cam.fy]
    camera.principal_pixel = [cam.cx - cam.width / 2.0, cam.cy - cam.height / 2.0]
    overview = np.asarray(config.overview_camera_pos, dtype=float)
    spec.worldbody.add_camera(
        name=OVERVIEW_CAMERA, pos=snap_position(overview),
        quat=snap_quaternion(_look_at_quat(overview, config.overview_look_at, (0.0, 0.0, 1.0))), fovy=45.0,
    )
    for index, placed in enumerate(objects, start=1):
        _add_object(spec, index, placed, config)
    spec.add_key(name="home", qpos=list(config.home_qpos) + [0.0] * 8, ctrl=list(config.home_qpos) + [0.0])
    return spec


def _add_bin(spec: mujoco.MjSpec, config: CellConfig) -> None:
    """A open box of five thin walls on the table, outside the camera's view."""
    (bx, by), (hx, hy, hz) = config.bin_center, config.bin_half_extents
    wall = 0.005
    floor = 0.025  # sunk into the table below its 5 mm top: dropped objects cannot tunnel through it
    body = spec.worldbody.add_body(name="bin", pos=[bx, by, 0.0])
    parts = {
        "bin_floor": ([hx + wall, hy + wall, floor / 2], [0, 0, wall - floor / 2]),
        "bin_wall_px": ([wall / 2, hy + wall, hz], [hx + wall / 2, 0, hz]),
        "bin_wall_nx": ([wall / 2, hy + wall, hz], [-hx - wall / 2, 0, hz]),
        "bin_wall_py": ([hx, wall / 2, hz], [0, hy + wall / 2, hz]),
        "bin_wall_ny": ([hx, wall / 2, hz], [0, -hy - wall / 2, hz]),
    }
    for name, (size, pos) in parts.items():
        body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos, material="bin")


class Cell:
    """A compiled cell: model, data and the ids every other module needs.

    Object `k` (1-based, its id in segmentation images) is the body `object_<k>`.
    """

    def __init__(self, config: CellConfig, objects: Sequence[PlacedObject] = ()) -> None:
        self.config = config
        self.objects = tuple(objects)
        self.spec = build_spec(config, objects)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.arm_joint_ids = np.array([m.joint(n).id for n in ARM_JOINTS])
        self.arm_qpos_adr = m.jnt_qposadr[self.arm_joint_ids]
        self.arm_dof_adr = m.jnt_dofadr[self.arm_joint_ids]
        self.arm_actuator_ids = np.array([m.actuator(n).id for n in ARM_JOINTS])
        self.gripper_actuator_id = m.actuator(GRIPPER_ACTUATOR).id
        self.tcp_site_id = m.site(TCP_SITE).id
        self.camera_id = m.camera(CAMERA_NAME).id
        self.table_geom_id = m.geom(TABLE_GEOM).id
        self.object_body_ids = np.array([m.body(f"{OBJECT_PREFIX}{k}").id for k in range(1, len(self.objects) + 1)])
        self.object_qpos_adr = np.array(
            [m.jnt_qposadr[m.body_jntadr[b]] for b in self.object_body_ids], dtype=int
        )
        self.object_dof_adr = np.array([m.jnt_dofadr[m.body_jntadr[b]] for b in self.object_body_ids], dtype=int)
        # Geom id -> object id (1..N), 0 for everything else (segmentation ground truth).
        self.geom_object_id = np.zeros(m.ngeom, dtype=np.int32)
        body_to_object = {int(b): k for k, b in enumerate(self.object_body_ids, start=1)}
        for g in range(m.ngeom):
            self.geom_object_id[g] = body_to_object.get(int(m.geom_bodyid[g]), 0)
        gripper_root = m.body(f"{GRIPPER_PREFIX}base_mount").id
        arm_root = m.body(ARM_PREFIX + "base").id
        self.robot_body_ids = np.array(
            [b for b in range(m.nbody) if has_ancestor(m, b, arm_root) or has_ancestor(m, b, gripper_root)]
        )
        self.reset_home()

    def reset_home(self) -> None:
        """Arm at the home keyframe, gripper open, objects at their initial poses."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        mujoco.mj_forward(self.model, self.data)

    def object_poses(self) -> np.ndarray:
        """(N, 7) object poses [x, y, z, qw, qx, qy, qz] in the base frame."""
        adr = self.object_qpos_adr[:, None] + np.arange(7)[None, :]
        return self.data.qpos[adr].copy() if len(self.objects) else np.zeros((0, 7))

    def in_workspace(self, position: np.ndarray, margin: float = 0.05) -> bool:
        """True if a base-frame point lies over the table region of the workspace (+ margin, m)."""
        (cx, cy), (hx, hy) = self.config.workspace_center, self.config.workspace_half_extents
        return bool(abs(position[0] - cx) <= hx + margin and abs(position[1] - cy) <= hy + margin)


def has_ancestor(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    """True if `ancestor` is `body` or one of its parents in the kinematic tree."""
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False


@functools.lru_cache(maxsize=4)
def kinematic_model(cell_config: CellConfig) -> mujoco.MjModel:
    """The robot-only model of the IK (compiled once per cell configuration; do not modify)."""
    return kinematic_spec(cell_config).compile()


def kinematic_spec(cell_config: CellConfig) -> mujoco.MjSpec:
    """The cell without objects, bin or cameras, the table replaced by the plane of its top (z = 0):
    the IK's model, not yet compiled."""
    spec = build_spec(cell_config, ())
    for body in list(spec.worldbody.bodies):
        if not body.name.startswith(ARM_PREFIX):
            spec.delete(body)
    for camera in list(spec.cameras):
        spec.delete(camera)
    table = spec.geom(TABLE_GEOM)
    table.type = mujoco.mjtGeom.mjGEOM_PLANE
    table.pos = [table.pos[0], table.pos[1], 0.0]
    table.size = [table.size[0], table.size[1], 0.01]
    return spec


def robot_collision_geoms(model: mujoco.MjModel) -> tuple[list[int], list[int]]:
    """Colliding geoms of the arm and gripper body, and of the fingers (links below the gripper
    base). Bodies that cannot move away from the table (arm base, shoulder) are left out."""
    gripper_root = model.body(GRIPPER_PREFIX + "base").id
    static = {model.body(ARM_PREFIX + "base").id, model.body(ARM_PREFIX + "shoulder_link").id}
    body_geoms, finger_geoms = [], []
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if not (model.geom_contype[g] or model.geom_conaffinity[g]) or body in static:
            continue
        if not model.body(body).name.startswith(ARM_PREFIX):
            continue
        is_finger = body != gripper_root and has_ancestor(model, body, gripper_root)
        (finger_geoms if is_finger else body_geoms).append(g)
    return body_geoms, finger_geoms
