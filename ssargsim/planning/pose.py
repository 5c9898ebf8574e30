"""From an image grasp to the paper's 7-DoF grasp in the robot base frame (Sec. IV, Eq. 9–16).

An image grasp is a rectangle's centre (u, v) in frame pixels, its closing angle θ in the image
(radians, from +u towards +v) and its opening in frame pixels. The conversion:
  * the centre, back-projected through K at its (robust) depth (Eq. 9), taken to the base frame
    with T_base_camera (Eq. 16);
  * the surface normal there: the eigenvector of the smallest eigenvalue of the local point
    cloud's covariance, signed towards the camera (Eq. 13–14; `ssargsim.planning.pointcloud`),
    tilted at most `max_tilt` from straight down; given the target's mask, the local cloud holds
    the target's own points only (a neighbour or the table beside a small object would tilt it);
  * the rotation taking the gripper's approach axis z to minus the normal (Eq. 10–12), composed
    with the spin about it that lays the gripper's closing axis x on the image angle θ;
  * axis-angle through Rodrigues (Eq. 15, `Grasp.from_pose`), the width in metres from the
    opening's two ends back-projected at the centre's depth.
The TCP goes `grasp_depth` into the object along the approach, and no deeper than keeps the
fingertips `table_clearance` above the table (`table_height`, z = 0 in the cell's base frame)
over the whole closing motion: from the opening the executor opens to (`Fingers`) down to closed,
the 2F-85's tips sweep forward (11 mm beyond the TCP open, 23 mm closed) while their lateral
offset, which a tilted approach turns into height, shrinks. With `contact_slack` (a variant) the
sweep that must clear the table ends where the fingers meet the target, the predicted width less
the slack: a thin object is then pinched near its base instead of at its top edge. With
`support_clearance` (a variant) the tips also clear whatever the depth shows outside the target's
mask under the fingers' paths (`support_top`): the object the target rests on, or a neighbour.
With `tilt_floor_slack` (a variant) the normal's tilt is reduced towards straight down until the
table backs the TCP off no more than that beyond what it backs off a top-down grasp there.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from ssargsim.errors import GeometryError, InputError
from ssargsim.geometry import axis_angle_to_matrix, backproject, rotation_between, transform_points
from ssargsim.grasp import Grasp
from ssargsim.planning.config import PoseConfig
from ssargsim.planning.pointcloud import depth_to_points, surface_normal
from ssargsim.sim.gripper import calibrate_gripper
from ssargsim.sim.robot import GRIPPER_MAX_WIDTH

if TYPE_CHECKING:
    from ssargsim.planning.context import PlannerContext

_DOWN = np.array([0.0, 0.0, -1.0])
_CLOSING_SAMPLES = 9


@dataclass(frozen=True)
class Fingers:
    """The fingertips' reach beyond the TCP along the approach (m) as a function of the pad gap
    (m; `GripperCalibration.tip_depth_for_width`), and how much wider than `Grasp.width` the
    executor opens (m; `PlannerContext.opening_margin`)."""

    reach: Callable[[float], float]
    opening_margin: float = 0.0

    @classmethod
    def of(cls, context: PlannerContext) -> Fingers:
        """The fingers of the context's cell, opened as its executor opens them."""
        return cls(calibrate_gripper(context.cell).tip_depth_for_width, context.opening_margin)

    def lowest_tip(self, tcp: np.ndarray, rotation: np.ndarray, width: float, until: float = 0.0) -> float:
        """The lowest z (m, base frame) a fingertip reaches while closing from the opening down to
        the pad gap `until` (m; 0: fully closed)."""
        opening = min(width + self.opening_margin, GRIPPER_MAX_WIDTH)
        approach_z, closing_z = rotation[2, 2], abs(rotation[2, 0])
        return min(tcp[2] + approach_z * self.reach(gap) - closing_z * gap / 2.0
                   for gap in np.linspace(min(until, opening), opening, _CLOSING_SAMPLES))


def centre_depth(depth: np.ndarray, uv: np.ndarray, window: int) -> float:
    """The median valid depth (m) in the (2 window + 1)^2 pixels around uv; GeometryError if none."""
    h, w = depth.shape
    u, v = int(round(float(uv[0]))), int(round(float(uv[1])))
    if not (0 <= u < w and 0 <= v < h):
        raise InputError(f"grasp centre ({uv[0]:.1f}, {uv[1]:.1f}) px lies outside the {w} x {h} depth image")
    patch = depth[max(0, v - window) : v + window + 1, max(0, u - window) : u + window + 1]
    valid = patch[patch > 0]
    if not len(valid):
        raise GeometryError(f"no valid depth within {window} px of the grasp centre ({u}, {v})")
    return float(np.median(valid))


def approach_direction(points: np.ndarray, centre: np.ndarray, camera: np.ndarray, config: PoseConfig) -> np.ndarray:
    """Unit approach (into the surface, base frame): minus the normal of Eq. 13–14, clamped to
    `max_tilt` from straight down; straight down when `align_normal` is off or no normal fits."""
    if not config.align_normal:
        return _DOWN.copy()
    try:
        approach = -surface_normal(points, centre, camera, config.normal_radius)
    except GeometryError:
        return _DOWN.copy()
    tilt = float(np.arccos(np.clip(approach @ _DOWN, -1.0, 1.0)))
    if tilt > config.max_tilt:
        axis = np.cross(_DOWN, approach)
        approach = axis_angle_to_matrix(axis / np.linalg.norm(axis) * config.max_tilt) @ _DOWN
    return approach


def gripper_rotation(approach: np.ndarray, closing: np.ndarray) -> np.ndarray:
    """Gripper frame (columns x, y, z) with z = approach and x the closing direction projected on
    the plane normal to it: Eq. 10–12's alignment of z with the approach, then the spin about z."""
    align = rotation_between(np.array([0.0, 0.0, 1.0]), approach)  # Eq. 10–12 (Rodrigues)
    x_aligned = align[:, 0]
    projected = closing - (closing @ approach) * approach
    if np.linalg.norm(projected) < 1e-9:
        raise GeometryError("the closing direction is parallel to the approach; no in-plane angle")
    projected /= np.linalg.norm(projected)
    spin = np.arctan2(np.cross(x_aligned, projected) @ approach, x_aligned @ projected)
    c, s = np.cos(spin), np.sin(spin)
    return align @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def grasp_pose(
    centre_uv: np.ndarray, angle: float, opening_px: float, depth: np.ndarray, K: np.ndarray,
    T_base_camera: np.ndarray, config: PoseConfig = PoseConfig(), fingers: Fingers | None = None,
    quality: float = 1.0, target: int | None = None, target_mask: np.ndarray | None = None,
    support_mask: np.ndarray | None = None,
) -> Grasp:
    """The 7-DoF grasp (base frame, metres, radians) of an image grasp on a depth image (m).

    `fingers` keeps the fingertips off the table (None: the TCP itself is kept above it).
    `target_mask` (H, W bool, the depth image's shape) restricts the normal's points to the
    target's pixels. With `config.support_clearance`, `support_mask` (H, W bool) holds the pixels
    that may hold up or block the fingers (e.g. the other objects' masks); None: every pixel
    outside the target's mask.
    """
    centre_uv = np.asarray(centre_uv, dtype=float).reshape(2)
    z = centre_depth(depth, centre_uv, config.depth_window)
    ends_uv = centre_uv + 0.5 * opening_px * np.array([[np.cos(angle), np.sin(angle)], [-np.cos(angle), -np.sin(angle)]])
    camera_points = backproject(np.vstack([centre_uv, ends_uv]), np.full(3, z), K)  # Eq. 9
    centre, end_a, end_b = transform_points(T_base_camera, camera_points)  # Eq. 16: camera -> base
    camera = T_base_camera[:3, 3]
    window = config.normal_window
    u, v = int(round(centre_uv[0])), int(round(centre_uv[1]))
    top, left = max(0, v - window), max(0, u - window)
    patch = depth[top : v + window + 1, left : u + window + 1]
    if target_mask is not None:
        if target_mask.shape != depth.shape:
            raise InputError(f"target_mask {target_mask.shape} must have the depth image's shape {depth.shape}")
        patch = np.where(target_mask[top : v + window + 1, left : u + window + 1], patch, 0.0)
    points = depth_to_points(patch, _shifted(K, left, top), T_base_camera).reshape(-1, 3)
    points = points[np.isfinite(points).all(axis=1)]
    approach = approach_direction(points, centre, camera, config)
    width = float(np.clip(np.linalg.norm(end_a - end_b), config.min_width, GRIPPER_MAX_WIDTH))
    contact = 0.0 if config.contact_slack is None else max(width - config.contact_slack, 0.0)
    floors = [] if config.table_height is None else [config.table_height + config.table_clearance]
    if config.support_clearance is not None and target_mask is not None:
        opening = min(width + (0.0 if fingers is None else fingers.opening_margin), GRIPPER_MAX_WIDTH)
        support = support_top(depth, K, T_base_camera, centre_uv, angle, z, contact / 2.0,
                              opening / 2.0 + config.finger_thickness, config.pad_width, target_mask,
                              below=centre[2] - config.support_pinch, margin=config.support_margin,
                              candidates=support_mask)
        if support is not None:
            floors.append(support + config.support_clearance)
    floor = max(floors) if floors else None

    def placed(approach: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        """The rotation, the TCP and how far (m) it was backed off along `approach` from
        `grasp_depth` so that the tips clear the floor (the table, and the support)."""
        rotation = gripper_rotation(approach, end_a - end_b)
        tcp = centre + approach * config.grasp_depth
        if floor is None:
            return rotation, tcp, 0.0
        lowest = tcp[2] if fingers is None else fingers.lowest_tip(tcp, rotation, width, contact)
        backoff = max(0.0, floor - lowest) / max(1e-3, -approach[2])
        return rotation, tcp - approach * backoff, backoff  # the tips clear the table (and support)

    rotation, tcp, backoff = placed(approach)
    if config.tilt_floor_slack is not None and floor is not None:
        rotation, tcp = _tilt_within_floor(approach, (rotation, tcp, backoff), placed, config.tilt_floor_slack)
    return Grasp.from_pose(tcp, rotation, width, quality=float(quality), target=target,  # Eq. 15
                           info={"surface_point": [float(c) for c in centre], "centre_uv": [float(c) for c in centre_uv],
                                 "angle_image": float(angle)})


def _tilt_within_floor(
    approach: np.ndarray, as_tilted: tuple[np.ndarray, np.ndarray, float],
    placed: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, float]], slack: float, steps: int = 8,
) -> tuple[np.ndarray, np.ndarray]:
    """The rotation and TCP of the approach tilted towards straight down just enough that the floor
    backs the TCP off at most `slack` (m) further than it backs off a top-down grasp (the most
    tilted such approach, to 1/2^steps of the tilt): a tilt turns the fingers' lateral offset into
    height, and the floor then lifts the whole grasp above a low target. `as_tilted` is
    `placed(approach)`."""
    rotation, tcp, backoff = as_tilted
    tilt = float(np.arccos(np.clip(approach @ _DOWN, -1.0, 1.0)))
    if tilt < 1e-6:
        return rotation, tcp
    down_rotation, down_tcp, down_backoff = placed(_DOWN.copy())
    if backoff <= down_backoff + slack:
        return rotation, tcp
    axis = np.cross(_DOWN, approach)
    axis /= np.linalg.norm(axis)
    best, low, high = (down_rotation, down_tcp), 0.0, 1.0
    for _ in range(steps):  # bisection on the fraction of the tilt kept
        middle = 0.5 * (low + high)
        rotation, tcp, backoff = placed(axis_angle_to_matrix(axis * middle * tilt) @ _DOWN)
        if backoff <= down_backoff + slack:
            best, low = (rotation, tcp), middle
        else:
            high = middle
    return best


def support_top(depth: np.ndarray, K: np.ndarray, T_base_camera: np.ndarray, centre_uv: np.ndarray, angle: float,
                z: float, inner: float, outer: float, pad_width: float, mask: np.ndarray, below: float,
                margin: float = 0.0, candidates: np.ndarray | None = None, step: float = 0.002) -> float | None:
    """The highest base-frame z (m), under `below` (m), of the valid depth pixels farther than
    `margin` (m) outside `mask` (H, W bool), and among `candidates` (H, W bool) if given, under
    the fingers' paths: on both sides of the centre
    (frame px), along the image angle `angle` (rad, from +u towards +v) from `inner` to `outer` (m)
    and `pad_width` (m) across, scaled at the centre's depth `z` (m), sampled every `step` (m).
    None when no such pixel is seen."""
    along = np.arange(inner, outer + 1e-9, step)
    across = np.arange(-pad_width / 2.0, pad_width / 2.0 + 1e-9, step)
    a, c = (g.ravel() for g in np.meshgrid(np.concatenate([along, -along]), across))
    u = np.rint(centre_uv[0] + (a * np.cos(angle) - c * np.sin(angle)) * K[0, 0] / z).astype(int)
    v = np.rint(centre_uv[1] + (a * np.sin(angle) + c * np.cos(angle)) * K[1, 1] / z).astype(int)
    h, w = depth.shape
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    u, v = u[inside], v[inside]
    if not len(u):
        return None
    radius = int(round(margin * K[0, 0] / z))
    top, left = max(0, v.min() - radius), max(0, u.min() - radius)  # the mask near the strips only
    near = mask[top : v.max() + radius + 1, left : u.max() + radius + 1].astype(np.uint8)
    if radius > 0:
        near = cv2.dilate(near, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1,) * 2))
    seen = (depth[v, u] > 0) & (near[v - top, u - left] == 0) & (True if candidates is None else candidates[v, u])
    if not seen.any():
        return None
    heights = transform_points(T_base_camera, backproject(np.stack([u[seen], v[seen]], axis=1),
                                                          depth[v[seen], u[seen]], K))[:, 2]
    heights = heights[heights < below]
    return float(heights.max()) if len(heights) else None


def _shifted(K: np.ndarray, left: int, top: int) -> np.ndarray:
    """Intrinsics of the image cropped at (left, top)."""
    shifted = np.array(K, dtype=float)
    shifted[0, 2] -= left
    shifted[1, 2] -= top
    return shifted
