"""What a planner sees: one RGB-D capture, the camera model, and (only if asked) ground truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class GroundTruth:
    """Privileged state, given only to planners that declare `uses_ground_truth = True`."""

    segmentation: np.ndarray
    """int32 (H, W) object ids, 0 = background/table/robot."""
    object_ids: tuple[int, ...]
    """Ids of the objects still in the workspace."""
    object_names: dict[int, str]
    object_poses: dict[int, np.ndarray]
    """id -> [x, y, z, qw, qx, qy, qz] in the base frame (m)."""


@dataclass(frozen=True)
class Observation:
    """A capture of the fixed D435i. Images share the colour camera's pixel grid."""

    rgb: np.ndarray
    """uint8 (H, W, 3)."""
    depth: np.ndarray
    """float32 (H, W) robust depth of Eq. 1, metres along the optical axis, 0 = invalid."""
    K: np.ndarray
    """3x3 intrinsics (pixels)."""
    T_base_camera: np.ndarray
    """4x4 pose of the OpenCV camera frame in the robot base frame."""
    workspace_center: tuple[float, float]
    workspace_half_extents: tuple[float, float]
    """Pile region on the table (base frame, m); the table top is z = 0."""
    ground_truth: GroundTruth | None = None
