"""The network input view: a square crop of the 1280 x 720 frame around the workspace,
down-sampled to 240 x 240 (paper Sec. III-B), as a `SquareView` (the mapping between its pixels
and the frame's).

`object_view` is an option beside the paper's view, never a silent replacement: a square of fixed
metric size around one target, so that the target fills the network's input about as an object
fills a Jacquard image. A network is fed the view it was trained on (its weights file says which).

Pixel coordinates are (u, v) = (column, row), x right, y down, with pixel centres at integers.
"""

from __future__ import annotations

import numpy as np

from ssargsim.errors import InputError
from ssargsim.geometry import transform_points
from ssargsim.perception.structures.square_view import SquareView


def workspace_view(
    K: np.ndarray, T_base_camera: np.ndarray, frame_size: tuple[int, int], center: tuple[float, float],
    half_extents: tuple[float, float], size: int = 240, heights: tuple[float, ...] = (0.0,),
    margin: int = 8,
) -> SquareView:
    """The smallest square of the frame (`frame_size` = (width, height) px) holding the workspace
    rectangle (base frame, m) at the given heights above the table (m), plus `margin` px, centred
    on it and shifted to lie inside the frame. InputError if the workspace is not in front of the
    camera."""
    (cx, cy), (hx, hy) = center, half_extents
    corners = np.array([[cx + sx * hx, cy + sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in heights])
    cam = transform_points(np.linalg.inv(T_base_camera), corners)
    if np.any(cam[:, 2] <= 0):
        raise InputError("part of the workspace is behind the camera; check T_base_camera")
    uv = (cam[:, :2] / cam[:, 2:3]) * np.array([K[0, 0], K[1, 1]]) + np.array([K[0, 2], K[1, 2]])
    width, height = frame_size
    side = int(np.ceil(max(np.ptp(uv[:, 0]), np.ptp(uv[:, 1])))) + 2 * margin
    side = min(side, width, height)
    mid = (uv.min(axis=0) + uv.max(axis=0)) / 2.0
    u0 = int(np.clip(round(mid[0] - side / 2.0), 0, width - side))
    v0 = int(np.clip(round(mid[1] - side / 2.0), 0, height - side))
    return SquareView(u0, v0, side, size)


VIEWS = ("workspace", "object")
"""The paper's view of the whole workspace, or the per-object zoomed view."""


def object_view(mask: np.ndarray, depth: np.ndarray, K: np.ndarray, side_m: float, size: int = 240) -> SquareView:
    """The square of `side_m` metres at the target's median valid depth (side = side_m * fx / z px),
    centred on the mask's bounding box and shifted to lie inside the frame (at most the frame's
    height). InputError if the mask has no valid depth."""
    mask = np.asarray(mask, dtype=bool)
    if mask.shape != depth.shape:
        raise InputError(f"mask {mask.shape} and depth {depth.shape} must be the same (H, W) image")
    valid = mask & (depth > 0)
    if not valid.any() or not side_m > 0:
        raise InputError("object_view needs a mask with valid depth and a side > 0 m")
    h, w = depth.shape
    z = float(np.median(depth[valid]))
    return _square_on(mask, int(min(round(side_m * K[0, 0] / z), h, w)), size)


def _square_on(mask: np.ndarray, side: int, size: int) -> SquareView:
    """The square of `side` px centred on the (non-empty) mask's bounding box, shifted to lie
    inside the frame (side <= the frame's height and width)."""
    h, w = mask.shape
    rows, cols = np.nonzero(mask)
    u0 = int(np.clip(round((cols.min() + cols.max() + 1 - side) / 2), 0, w - side))
    v0 = int(np.clip(round((rows.min() + rows.max() + 1 - side) / 2), 0, h - side))
    return SquareView(u0, v0, side, size)


def following_view(view: SquareView, mask: np.ndarray, border: int = 0) -> SquareView:
    """`view` if it holds every pixel of `mask` (H, W bool, frame px) with `border` px to spare on
    every side, else the square of the same side and size (so the same scale) centred on the
    mask's bounding box and shifted to lie inside the frame: a target pushed out of the paper's
    view of the workspace, or to its edge, stays in the network's with room around it."""
    rows, cols = np.nonzero(np.asarray(mask, dtype=bool))
    if not len(rows) or (cols.min() - border >= view.u0 and cols.max() + border < view.u0 + view.side
                         and rows.min() - border >= view.v0 and rows.max() + border < view.v0 + view.side):
        return view
    h, w = mask.shape
    if view.side > min(h, w):
        raise InputError(f"{view} does not fit a {w} x {h} frame")
    return _square_on(np.asarray(mask, dtype=bool), view.side, view.size)
