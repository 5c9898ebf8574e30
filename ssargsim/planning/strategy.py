"""The collision-free strategy (paper Sec. V-D), shared by the oracle and the cascade planners.

In a stacked pile the object on top is the one whose grasp disturbs nothing beneath it, so the
objects are ordered by height, the highest first: an object's height is the 95th percentile of
the base-frame z (metres, table top at 0) of its visible points. An object a planner has already
failed on `give_up_after` times goes to the back of the order. A variant, not the paper's, trades
height against grasp quality: `height_layers` groups the order into layers, each the highest
object left and those within a height band below it, among which a planner takes the best grasp. (The other two parts of the
strategy, keeping the grasp inside the target's mask and closing to the predicted width rather
than the full stroke, are each planner's to apply: they depend on how it finds grasps.) A planner
that does not know object ids counts its failures by place: `misses_near` counts the failed
grasps' surface points that lie near each object's points.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence

import numpy as np

from ssargsim.errors import InputError
from ssargsim.planning.observation import Feedback

HEIGHT_PERCENTILE = 95.0
"""The percentile of an object's point heights that stands for its height (robust to stray points)."""


def object_heights(points: np.ndarray, labels: np.ndarray, ids: Iterable[int], min_points: int = 1) -> dict[int, float]:
    """Height (m, base frame) of each object id with at least `min_points` valid points.

    points: (H, W, 3) base-frame points, NaN where the depth is invalid; labels: (H, W) int, the
    object id of each pixel (a segmentation, ground truth or predicted), 0 for none (ids are > 0).
    """
    ids = [int(object_id) for object_id in ids]
    if points.shape[:2] != labels.shape or points.ndim != 3 or points.shape[2] != 3:
        raise InputError(f"points {points.shape} and labels {labels.shape}: expected (H, W, 3) and (H, W)")
    valid = np.isfinite(points[..., 0]) & (labels != 0)
    found, z = labels[valid], points[valid][:, 2]
    order = np.argsort(found, kind="stable")
    found, z = found[order], z[order]
    starts, ends = np.searchsorted(found, ids, side="left"), np.searchsorted(found, ids, side="right")
    return {object_id: float(np.percentile(z[start:end], HEIGHT_PERCENTILE))
            for object_id, start, end in zip(ids, starts, ends) if end - start >= min_points}


def outside_workspace(points: np.ndarray, labels: np.ndarray, ids: Iterable[int], center: tuple[float, float],
                      half_extents: tuple[float, float], margin: float) -> set[int]:
    """The object ids whose points' median (x, y) lies farther than `margin` (m) outside the
    workspace rectangle (`center`, `half_extents`: base frame, m). points and labels as in
    `object_heights`; ids without a valid point are not counted outside."""
    valid = np.isfinite(points[..., 0]) & (labels != 0)
    found, xy = labels[valid], points[valid][:, :2]
    limit = np.asarray(half_extents, dtype=float) + margin
    return {int(object_id) for object_id in ids
            if (found == object_id).any()
            and (np.abs(np.median(xy[found == object_id], axis=0) - np.asarray(center, dtype=float)) > limit).any()}


def failed_surface_point(feedback: Feedback) -> np.ndarray | None:
    """The surface point (base frame, m) of an executed grasp that failed; None otherwise."""
    if feedback.grasp is None or feedback.success or "surface_point" not in feedback.grasp.info:
        return None
    return np.asarray(feedback.grasp.info["surface_point"], dtype=float)


def _within(points: np.ndarray, misses: np.ndarray, radius: float) -> np.ndarray:
    """(M, N) bool: which of the N points (N, 3, m) lie within `radius` (m) of each of the M
    failed grasps' surface points `misses` (M, 3, m)."""
    return np.linalg.norm(points[None, :, :] - misses[:, None, :], axis=2) < radius


def misses_near(points: np.ndarray, labels: np.ndarray, ids: Iterable[int], misses: Sequence[np.ndarray],
                radius: float) -> dict[int, int]:
    """How many of the failed grasps' surface points `misses` (base frame, m) lie within `radius`
    (m) of each object's points (points and labels as in `object_heights`); objects with none are
    left out."""
    if not len(misses):
        return {}
    misses = np.asarray(misses, dtype=float).reshape(-1, 3)
    valid = np.isfinite(points).all(axis=-1)
    counts = {}
    for object_id in ids:
        own = points[(labels == object_id) & valid]
        if len(own):
            near = _within(own, misses, radius).any(axis=1)
            if near.any():
                counts[int(object_id)] = int(near.sum())
    return counts


def near_misses(points: np.ndarray, misses: Sequence[np.ndarray], radius: float) -> np.ndarray:
    """(H, W) bool: the points (H, W, 3, base frame, m; NaN where invalid) lying within `radius`
    (m) of any failed grasp's surface point in `misses`."""
    near = np.zeros(points.shape[:2], dtype=bool)
    valid = np.isfinite(points).all(axis=-1)
    if len(misses) and valid.any():
        near[valid] = _within(points[valid], np.asarray(misses, dtype=float).reshape(-1, 3), radius).any(axis=0)
    return near


def highest_first(heights: Mapping[int, float], failures: Mapping[int, int] | None = None,
                  give_up_after: int | None = None) -> list[int]:
    """Object ids, the highest first; those failed on at least `give_up_after` times go last."""
    failures = failures or {}

    def key(object_id: int) -> tuple[bool, float]:
        given_up = give_up_after is not None and failures.get(object_id, 0) >= give_up_after
        return given_up, -heights[object_id]

    return sorted(heights, key=key)


def height_layers(heights: Mapping[int, float], band: float, failures: Mapping[int, int] | None = None,
                  give_up_after: int | None = None) -> list[list[int]]:
    """Object ids in layers, the highest layer first, each in height order: a layer is the highest
    object left and every object less than or equal to `band` (m) below it. The objects failed on
    at least `give_up_after` times form layers of their own after the others. band 0 gives one
    object per layer (at equal heights, several): `highest_first` in layers."""
    if not band >= 0.0:
        raise InputError(f"height band {band!r}: give metres >= 0")
    failures = failures or {}
    layers: list[list[int]] = []
    given_up_before = None
    for object_id in highest_first(heights, failures, give_up_after):
        given_up = give_up_after is not None and failures.get(object_id, 0) >= give_up_after
        if layers and given_up == given_up_before and heights[layers[-1][0]] - heights[object_id] <= band:
            layers[-1].append(object_id)
        else:
            layers.append([object_id])
        given_up_before = given_up
    return layers
