"""Depth images to base-frame point clouds, and local surface normals (paper Eq. 9, 13, 14)."""

from __future__ import annotations

import numpy as np

from ssargsim.errors import GeometryError
from ssargsim.geometry import backproject, transform_points
from ssargsim.planning.observation import Observation


def depth_to_points(depth: np.ndarray, K: np.ndarray, T_base_camera: np.ndarray, stride: int = 1,
                    where: np.ndarray | None = None) -> np.ndarray:
    """Every pixel of a depth image (m) as a base-frame point, (H//stride, W//stride, 3); NaN if
    invalid. `where` (H, W) bool: back-project only those pixels (NaN elsewhere), which is faster
    when they are few."""
    d = depth[::stride, ::stride].astype(np.float64)
    keep = d > 0 if where is None else (d > 0) & where[::stride, ::stride]
    v, u = np.nonzero(keep)
    base = np.full((*d.shape, 3), np.nan)
    cam = backproject(np.stack([u * stride, v * stride], axis=1), d[v, u], K)  # Eq. 9
    base[v, u] = transform_points(T_base_camera, cam)
    return base


def observation_points(observation: Observation, stride: int = 2) -> np.ndarray:
    """The observation's depth as base-frame points (H//stride, W//stride, 3), NaN where invalid."""
    return depth_to_points(observation.depth, observation.K, observation.T_base_camera, stride)


def surface_normal(points: np.ndarray, centre: np.ndarray, viewpoint: np.ndarray, radius: float = 0.02) -> np.ndarray:
    """Unit normal at `centre` from the points within `radius` (m), pointing toward `viewpoint`.

    PCA of the local covariance (Eq. 14); the normal is the eigenvector of the smallest eigenvalue,
    its sign chosen to face the camera (Eq. 13).
    """
    near = points[np.linalg.norm(points - centre, axis=1) < radius]
    if len(near) < 5:
        raise GeometryError(f"only {len(near)} points within {radius} m of the grasp point; cannot fit a normal")
    diff = near - centre
    covariance = diff.T @ diff / len(near)  # Eq. 14
    _, vectors = np.linalg.eigh(covariance)
    normal = vectors[:, 0]
    if np.dot(normal, viewpoint - centre) < 0:  # Eq. 13
        normal = -normal
    return normal / np.linalg.norm(normal)
