"""A grasp planner written outside the package: GG-CNN-style maps made from the robust depth
by geometry instead of a network, registered by `module:Class`.

GG-CNN (Morrison et al., 2018) predicts, per depth pixel, a grasp quality, angle and width and
grasps top-down at the best pixels. This planner makes the same three quantities without learning:
  quality  per pixel: the height above the table (m), plus half of what it stands out from its
           9 x 9 surround; grasps at its local maxima, best first;
  angle    at a peak: across the major axis of the blob within `band_m` of the peak's height
           (image radians);
  width    at a peak: the blob's extent along the closing direction plus `margin_px` (frame px).
Then top-down 7-DoF grasps through the project's own pose conversion (`ssargsim.planning.pose`).

Run it like any planner, from the repository root (so `examples` imports):

    PYTHONPATH=. ssargsim run --scenario similar-adjacent --planner examples.depth_peak_planner:DepthPeakPlanner \
        --rounds 1 --out runs/depth-peak
    PYTHONPATH=. ssargsim bench table4 --planner examples.depth_peak_planner:DepthPeakPlanner --planner ss-argnet \
        --out runs/table4-plugin
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ssargsim.errors import GeometryError
from ssargsim.grasp import Grasp
from ssargsim.planning.config import PoseConfig
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Observation
from ssargsim.planning.pointcloud import depth_to_points
from ssargsim.planning.pose import Fingers, grasp_pose
from ssargsim.sim.gripper import calibrate_gripper


@dataclass(frozen=True)
class DepthPeakConfig:
    stride: int = 4
    """Pixel stride of the height map (px of the 1280 x 720 frame)."""
    min_height_m: float = 0.012
    """Surfaces lower than this above the table are not grasped."""
    band_m: float = 0.015
    """The blob around a peak: its pixels within this height of the peak."""
    margin_px: float = 24.0
    """Added to the blob's extent to open past it (frame px)."""
    max_grasps: int = 8


class DepthPeakPlanner:
    """Top-down grasps at the highest, most prominent surfaces; sees only what a real robot sees."""

    privileges = frozenset()
    dof = 4  # top-down grasps: Table IV's DoF column

    def __init__(self, context=None, config: DepthPeakConfig = DepthPeakConfig()) -> None:
        self.config = config
        context = context or PlannerContext()
        self._fingers = Fingers(calibrate_gripper(context.cell).tip_depth_for_width, context.opening_margin)

    def heights(self, observation: Observation) -> np.ndarray:
        """Height above the table (m, base frame) on the strided pixel grid; 0 outside the work area."""
        points = depth_to_points(observation.depth, observation.K, observation.T_base_camera, self.config.stride)
        height = np.nan_to_num(points[..., 2], nan=0.0).astype(np.float32)
        if observation.workspace_center is not None and observation.workspace_half_extents is not None:
            (cx, cy), (hx, hy) = observation.workspace_center, observation.workspace_half_extents
            inside = (np.abs(points[..., 0] - cx) <= hx) & (np.abs(points[..., 1] - cy) <= hy)
            height = np.where(inside, height, 0.0)
        return height

    def quality(self, height: np.ndarray) -> np.ndarray:
        """The quality map (m) of a height map."""
        prominence = np.maximum(height - cv2.blur(height, (9, 9)), 0.0)
        return np.where(height > self.config.min_height_m, height + 0.5 * prominence, 0.0)

    def _blob_grasp(self, height: np.ndarray, row: int, col: int) -> tuple[float, float]:
        """Closing angle (image rad) and opening (frame px) of the blob around a peak."""
        s, cfg = self.config.stride, self.config
        blob = (height >= height[row, col] - cfg.band_m).astype(np.uint8)
        _, labels = cv2.connectedComponents(blob)
        rows, cols = np.nonzero(labels == labels[row, col])
        coords = np.stack([cols, rows], axis=1).astype(float) * s
        if len(coords) < 3:
            return 0.0, cfg.margin_px
        centred = coords - coords.mean(axis=0)
        _, vectors = np.linalg.eigh(centred.T @ centred)
        closing = vectors[:, 0]  # across the major axis
        extent = np.ptp(centred @ closing)
        return float(np.arctan2(closing[1], closing[0])), float(extent + cfg.margin_px)

    def plan(self, observation: Observation) -> list[Grasp]:
        """Up to `max_grasps` top-down grasps (base frame), the highest quality first."""
        s, cfg = self.config.stride, self.config
        height = self.heights(observation)
        quality = self.quality(height)
        peaks = (quality == cv2.dilate(quality, np.ones((15, 15), np.uint8))) & (quality > 0)
        rows, cols = np.nonzero(peaks)
        order = np.argsort(-quality[rows, cols])[: cfg.max_grasps]
        grasps = []
        for row, col in zip(rows[order], cols[order]):
            angle, opening = self._blob_grasp(height, row, col)
            try:
                grasps.append(grasp_pose(np.array([col * s, row * s], float), angle, opening, observation.depth,
                                         observation.K, observation.T_base_camera, PoseConfig(align_normal=False),
                                         fingers=self._fingers, quality=float(quality[row, col])))
            except GeometryError:
                continue
        return grasps
