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
    overview_camera_pos: tuple[float, float, float] = (1.45, -1.05, 1.05)
    overview_look_at: tuple[float, float, float] = (0.25, 0.05, 0.15)
