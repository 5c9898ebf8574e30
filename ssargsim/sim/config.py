"""Configuration of the simulated work cell: geometry, solver, camera (all frozen dataclasses).

Frames: the world frame of the MuJoCo model *is* the robot base frame (UR5e base at the origin,
z up, the table top at z = 0). Lengths are metres, angles radians unless a name says otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ssargsim.errors import ConfigError
from ssargsim.sim.depth import DepthNoiseConfig


def _positive(config: object, *names: str) -> None:
    """ConfigError unless every named field of `config` is > 0."""
    for name in names:
        value = getattr(config, name)
        if not value > 0:
            raise ConfigError(f"{type(config).__name__}.{name} = {value!r}; it must be > 0.")


def _at_least(config: object, name: str, minimum: float) -> None:
    value = getattr(config, name)
    if not value >= minimum:
        raise ConfigError(f"{type(config).__name__}.{name} = {value!r}; it must be >= {minimum}.")


def _fraction(config: object, *names: str) -> None:
    for name in names:
        value = getattr(config, name)
        if not 0.0 <= value <= 1.0:
            raise ConfigError(f"{type(config).__name__}.{name} = {value!r}; it must be in [0, 1].")


def _sizes(config: object, *names: str) -> None:
    """ConfigError unless every component of the named tuple fields is > 0."""
    for name in names:
        value = getattr(config, name)
        if not all(v > 0 for v in value):
            raise ConfigError(f"{type(config).__name__}.{name} = {value!r}; every component must be > 0.")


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

    def __post_init__(self) -> None:
        _positive(self, "width", "height", "fx", "fy", "znear", "depth_frames")
        if not (0.0 <= self.cx <= self.width and 0.0 <= self.cy <= self.height):
            raise ConfigError(
                f"CameraConfig principal point ({self.cx}, {self.cy}) px lies outside the {self.width} x "
                f"{self.height} image; give cx in [0, width] and cy in [0, height]."
            )
        if not self.zfar > self.znear:
            raise ConfigError(f"CameraConfig.zfar = {self.zfar}; it must be > znear = {self.znear} m.")
        if self.median_kernel < 1 or self.median_kernel % 2 == 0:
            raise ConfigError(f"CameraConfig.median_kernel = {self.median_kernel}; it must be an odd integer >= 1.")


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
    object_friction_scale: float = 1.0
    """Factor on the sliding friction of every contact an object can make: the objects' material
    friction, the finger pads' and the table top's (a scene's `friction_scale` multiplies it). With
    MuJoCo's max rule, max(a s, b s) = s max(a, b): every object-object, object-pad and
    object-table friction is scaled by exactly this factor, the grip included."""
    table_friction: float = 0.6
    """Sliding friction of the table top (laminated wood/plastic, Engineering ToolBox wood and plastic
    pairs 0.25-0.6); with MuJoCo's max rule it is the floor of every object-table contact."""
    pad_friction: float = 1.0
    """Sliding friction of the 2F-85's silicone-rubber finger pads. Robotiq publishes no value; rubber
    on dry rigid surfaces is about 0.6-1.2 (MISUMI table: rubber on dry concrete 0.6-0.85 sliding,
    rubber on rubber 1.16 static), and 1.0 is the usual figure for a rubber fingertip. MuJoCo takes the
    MAXIMUM of the two geoms' friction, so this is the object-pad friction of every object whose own
    (scaled) value is lower - all materials of the manifest (0.4-0.8) at scale 1: rubber, not the
    object's surface, sets the grip. (It was 1.2, above the range of the sources.)"""
    pad_condim: int = 4
    """Contact dimension of the pads; 4 adds torsional friction, which keeps objects grasped off
    their centre of mass from pivoting out of the fingers (3, sliding only, drops them)."""
    render_samples: int = 0
    """Offscreen multisampling; 0 keeps depth and segmentation edges exact (and renders faster)."""
    camera: CameraConfig = field(default_factory=CameraConfig)
    overview_camera_pos: tuple[float, float, float] = (1.2, -0.75, 0.8)
    overview_look_at: tuple[float, float, float] = (0.3, 0.1, 0.1)

    def __post_init__(self) -> None:
        _sizes(self, "table_half_extents", "workspace_half_extents", "bin_half_extents")
        _positive(self, "timestep", "impratio", "object_friction_scale", "table_friction", "pad_friction")
        _at_least(self, "object_friction_torsional", 0.0)
        _at_least(self, "object_friction_rolling", 0.0)
        _at_least(self, "render_samples", 0)
        if self.timestep > 0.01:
            raise ConfigError(f"CellConfig.timestep = {self.timestep} s; it must be in (0, 0.01] s for stable grasps.")
        if self.cone not in ("elliptic", "pyramidal"):
            raise ConfigError(f"CellConfig.cone = {self.cone!r}; it must be 'elliptic' or 'pyramidal'.")
        if self.pad_condim not in (3, 4, 6):
            raise ConfigError(f"CellConfig.pad_condim = {self.pad_condim}; it must be 3, 4 or 6.")
        if len(self.home_qpos) != 6:
            raise ConfigError(f"CellConfig.home_qpos has {len(self.home_qpos)} angles; the UR5e needs 6 (rad).")


@dataclass(frozen=True)
class SettleConfig:
    """When objects count as at rest (`ssargsim.sim.settle.settle`); seconds, m/s, rad/s.

    The defaults are for settling after a grasp attempt (arm at home): at least `min_time`,
    at most `max_time` of simulated time; at rest once every object moves slower than both speeds
    at `calm_checks` consecutive checks, `check_interval` apart.
    """

    min_time: float = 0.2
    max_time: float = 2.0
    rest_linear_speed: float = 0.01
    rest_angular_speed: float = 0.15
    check_interval: float = 0.05
    calm_checks: int = 4

    def __post_init__(self) -> None:
        _positive(self, "max_time", "rest_linear_speed", "rest_angular_speed", "check_interval", "calm_checks")
        if not 0.0 <= self.min_time <= self.max_time:
            raise ConfigError(f"SettleConfig.min_time = {self.min_time}; it must be in [0, max_time = {self.max_time}] s.")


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
    settle: SettleConfig = field(default_factory=lambda: SettleConfig(min_time=0.4, max_time=3.0))
    """How a new pile settles before it is checked; a pile that does not settle is a failed try."""
    heap_base_fraction: float = 0.25
    """`stacking = "heap"`: fraction of the pile's objects laid out as its base layer."""
    heap_support: float = 0.8
    """`stacking = "heap"`: least fraction of a dropped object's footprint over the settled pile (an
    object with no such spot is dropped with half of it over the pile)."""
    heap_top_quantile: float = 0.2
    """`stacking = "heap"`: a drop point is drawn among this best fraction of the supported ones,
    ranked by the mean height of the pile under the footprint less `heap_roughness` times its
    standard deviation (high and level first)."""
    heap_roughness: float = 2.0
    """`stacking = "heap"`: weight of the height spread under a footprint in ranking drop points."""
    heap_settle: SettleConfig = field(default_factory=lambda: SettleConfig(min_time=0.2, max_time=4.0))
    """`stacking = "heap"`: how the pile settles after each drop."""
    heap_drop_tries: int = 4
    """`stacking = "heap"`: drops of one object tried (each undone if the pile does not settle, an
    object leaves the workspace or the new one does not rest on another) before keeping the last that
    held, or, if none held, giving up the try of the whole pile."""
    max_tries: int = 40
    top_graspable_width: float = 0.075
    """With the scenario key `graspable_poses = true`, resting poses whose top view is less than this
    wide in some direction (a top-down grasp fits the 85 mm stroke) are preferred when the object
    has any; by default poses are drawn by their probability alone (natural piles)."""
    orientation_tries: int = 8
    """Resting orientations (and yaws) tried for an object before a try is given up."""
    packing_jitter: float = 0.03
    """Randomness (m) in choosing how close to the pile centre a base-layer object goes."""

    def __post_init__(self) -> None:
        _positive(self, "grid_resolution", "adjacent_gap", "neighbour_distance", "drop_clearance", "max_tries",
                  "top_graspable_width", "orientation_tries", "heap_drop_tries")
        _at_least(self, "heap_roughness", 0.0)
        _fraction(self, "overlap_tolerance", "stacked_fraction", "drop_support", "heap_support", "heap_top_quantile")
        _at_least(self, "packing_jitter", 0.0)
        for name in ("stacked_base_fraction", "heap_base_fraction"):
            if not 0.0 < getattr(self, name) < 1.0:
                raise ConfigError(f"GenerationConfig.{name} = {getattr(self, name)}; it must be in (0, 1).")
