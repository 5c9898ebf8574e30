"""Configuration of the simulated work cell: geometry, solver, camera (all frozen dataclasses).

Frames: the world frame of the MuJoCo model *is* the robot base frame (UR5e base at the origin,
z up, the table top at z = 0). Lengths are metres, angles radians unless a name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.sim.depth import DepthNoiseConfig


@dataclass(frozen=True)
class CameraConfig:
    """A RealSense D435i colour stream, depth registered to it (OpenCV pinhole model, pixels)."""

    width: int = 1280
    height: int = 720
    fx: float = 910.0
    fy: float = 910.0
    cx: float = 640.0
    cy: float = 360.0
    position: tuple[float, float, float] = (0.50, 0.0, 0.78)
    """Optical centre in the base frame (m): over the workspace, > 0.5 m above the objects."""
    look_at: tuple[float, float, float] = (0.50, 0.0, 0.0)
    """A point on the optical axis (base frame, m)."""
    up_hint: tuple[float, float, float] = (-1.0, 0.0, 0.0)
    """Base-frame direction that appears *up* in the image (toward the robot)."""
    znear: float = 0.05
    zfar: float = 12.0
    depth_frames: int = 5
    """Frames averaged by the robust depth of paper Eq. 1 (captured at 30 Hz)."""
    median_kernel: int = 5
    """Window of the per-frame median filter of Eq. 1 (pixels, odd)."""
    noise: DepthNoiseConfig = field(default_factory=DepthNoiseConfig)


@dataclass(frozen=True)
class CellConfig:
    """The UR5e + Robotiq 2F-85 cell: table, workspace, drop bin, solver settings."""

    table_half_extents: tuple[float, float, float] = (0.60, 0.80, 0.02)
    table_center_xy: tuple[float, float] = (0.35, 0.0)
    workspace_center: tuple[float, float] = (0.50, 0.0)
    """Centre of the region where piles are built (base frame, m)."""
    workspace_half_extents: tuple[float, float] = (0.20, 0.26)
    """Half sizes of the pile region along x and y (m); objects outside it are 'lost'."""
    bin_center: tuple[float, float] = (0.0, 0.52)
    bin_half_extents: tuple[float, float, float] = (0.16, 0.16, 0.08)
    """Inner half sizes of the drop bin (m); it sits on the table outside the camera's view."""
    home_qpos: tuple[float, ...] = (-3.1416, -1.5708, 1.5708, -1.5708, -1.5708, 0.0)
    """Arm joint angles of the 'home' keyframe (rad): gripper down at (0.13, -0.49, 0.33), out of view."""
    timestep: float = 0.002
    impratio: float = 10.0
    """Friction-to-normal impedance ratio; the 2F-85 needs it high (the attach drops its own)."""
    cone: str = "elliptic"
    object_friction_torsional: float = 0.01
    object_friction_rolling: float = 0.002
    pad_friction: float = 1.2
    """Sliding friction of the silicone finger pads."""
    pad_condim: int = 4
    """Contact dimension of the pads; 4 adds torsional friction, which keeps objects grasped off
    their centre of mass from pivoting out of the fingers (3, sliding only, drops them)."""
    render_samples: int = 0
    """Offscreen multisampling; 0 keeps depth and segmentation edges exact (and renders faster)."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    overview_camera_pos: tuple[float, float, float] = (1.2, -0.75, 0.8)
    overview_look_at: tuple[float, float, float] = (0.3, 0.1, 0.1)


@dataclass(frozen=True)
class GenerationConfig:
    """Parameters of the pile generator (metres, seconds)."""

    grid_resolution: float = 0.002
    """Cell size of the top-view occupancy grid."""
    adjacent_gap: float = 0.002
    """Largest planned gap between a new object and the pile (the check allows 1 cm)."""
    neighbour_distance: float = 0.01
    """Adjacent check: every object has a neighbour within this distance."""
    overlap_tolerance: float = 0.05
    """Adjacent check: largest top-view overlap, as a fraction of the smaller footprint."""
    stacked_fraction: float = 0.30
    """Stacked check: least fraction of objects resting on other objects."""
    stacked_base_fraction: float = 0.5
    """Fraction of a stacked pile's objects laid out as the base layer."""
    drop_support: float = 0.6
    """Least fraction of a dropped object's footprint that lies over the pile."""
    drop_clearance: float = 0.01
    """Height above the pile from which upper objects are released."""
    settle_max_time: float = 3.0
    settle_min_time: float = 0.4
    rest_linear_speed: float = 0.01
    rest_angular_speed: float = 0.15
    max_tries: int = 40
    top_graspable_width: float | None = 0.075
    """Adjacent scenes prefer resting poses whose top view is at most this wide in some direction
    (a top-down grasp fits the 85 mm stroke); None allows any pose. Stacked piles tumble freely."""
    orientation_tries: int = 8
    """Resting orientations (and yaws) tried for an object before a try is given up."""
    packing_jitter: float = 0.03
    """Randomness (m) in choosing how close to the pile centre a base-layer object goes."""
