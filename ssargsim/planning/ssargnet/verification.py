"""Geometric verification of the grasp network's peaks (a variant of the cascade, not the paper's).

The network proposes; the target's top view checks. The antipodal analysis that labels the
grasp data (`ssargsim.perception.grasping.antipodal`) runs on the predicted mask and the
measured depth in the network's view and gives the target's feasible top-down grasps: both
fingers land beside the target, nothing stands in the finger volumes, the opening fits the
stroke; where no grasp passes, the analysis is repeated with looser settings (`relaxed`), for
targets nearly as wide as the stroke or wider, and, for a target already failed on in the
episode, once more with the loosest (`after_miss`). Then, in this order:
  1. each network peak within `match_px` of a feasible grasp whose angle differs by less than
     `match_angle`, snapped to the nearest such grasp (its centre, angle and opening);
  2. the feasible grasps the peaks did not find, ranked by the network's quality map at their
     centres, no two closer than `min_distance` px;
  3. only when the target has no feasible grasp at all: the network's own peaks, unverified.
With `balance_m`, steps 1 and 2 run first on the balanced feasible grasps (centre within
`balance_m` of the target's centroid across the jaws), then on the others.
Only observed data is used (predicted mask, robust depth): the variant is not privileged.
Pixels are view pixels, angles radians from +col towards +row.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ssargsim.perception.grasping.antipodal import label_grasps
from ssargsim.perception.grasping.decoding import GraspPeaks
from ssargsim.perception.structures import angle_difference
from ssargsim.planning.config import VerifyConfig
from ssargsim.perception.structures.square_view import SquareView


@dataclass(frozen=True)
class VerifiedPeaks:
    """Peaks as in `GraspPeaks`, best first, and whether each passed the check."""

    peaks: GraspPeaks
    verified: np.ndarray
    """(k,) bool."""


def verify_peaks(peaks: GraspPeaks, quality: np.ndarray, mask: np.ndarray, depth: np.ndarray, px_per_m: float,
                 max_grasps: int, config: VerifyConfig = VerifyConfig(), failures: int = 0) -> VerifiedPeaks:
    """Up to `max_grasps` grasps of one target, verified ones first (see the module docstring).

    quality: (H, W) the network's quality map; mask: (H, W) bool, the target's predicted mask;
    depth: (H, W) the scene's depth in the same view (m, 0 = invalid); px_per_m: view pixels per
    metre at the target's depth; failures: the failed grasps near the target this episode
    (`after_miss` runs only when there are some).
    """
    feasible = label_grasps(mask, depth, px_per_m, config.antipodal) if (mask & (depth > 0)).any() else None
    for settings in (config.relaxed, config.after_miss if failures > 0 else None):
        if settings is not None and feasible is not None and not len(feasible):
            feasible = label_grasps(mask, depth, px_per_m, settings)
    chosen: list[tuple[float, float, float, float, float, bool]] = []  # row, col, angle, width, quality, verified
    if feasible is not None and len(feasible):
        cols, rows = feasible.centers[:, 0], feasible.centers[:, 1]
        h, w = quality.shape
        at = quality[np.clip(np.round(rows).astype(int), 0, h - 1), np.clip(np.round(cols).astype(int), 0, w - 1)]
        groups = [np.ones(len(feasible), dtype=bool)]
        if config.balance_m is not None:
            balanced = lever_arms(feasible.centers, feasible.angles, mask) <= config.balance_m * px_per_m
            groups = [balanced, ~balanced]
        taken: list[int] = []
        for group in groups:
            _take(peaks, cols, rows, feasible.angles, at, group, taken, max_grasps, config)
        chosen = [(float(rows[k]), float(cols[k]), float(feasible.angles[k]), float(feasible.openings[k]),
                   float(at[k]), True) for k in taken]
    if not chosen:  # nothing feasible: the network's own peaks, unverified
        chosen = [(float(r), float(c), float(a), float(wd), float(q), False)
                  for r, c, a, wd, q in zip(peaks.rows, peaks.cols, peaks.angles, peaks.widths, peaks.qualities)]
    chosen = chosen[:max_grasps]
    columns = list(zip(*chosen)) if chosen else [()] * 6
    arrays = [np.asarray(c, dtype=np.float64) for c in columns[:5]]
    return VerifiedPeaks(GraspPeaks(*arrays), np.asarray(columns[5], dtype=bool))


def lever_arms(centers: np.ndarray, angles: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(n,) distances (px) of the centroid of `mask` (H, W bool) from the closing axes of grasps
    centred at `centers` (n, 2: col, row) closing along `angles` (n,): the offset across the jaws."""
    rows, cols = np.nonzero(mask)
    offset = np.array([cols.mean(), rows.mean()]) - np.asarray(centers, dtype=np.float64)
    return np.abs(offset[:, 1] * np.cos(angles) - offset[:, 0] * np.sin(angles))


def _take(peaks: GraspPeaks, cols: np.ndarray, rows: np.ndarray, angles: np.ndarray, at: np.ndarray,
          group: np.ndarray, taken: list[int], max_grasps: int, config: VerifyConfig) -> None:
    """Appends to `taken` the feasible grasps of `group` (bool over them) in the module's order:
    those the peaks snap to, then the rest by quality `at`, up to `max_grasps` in all."""
    for row, col, angle in zip(peaks.rows, peaks.cols, peaks.angles):
        near = group & (np.hypot(cols - col, rows - row) <= config.match_px) \
            & (angle_difference(angles, angle) < config.match_angle)
        if near.any():
            k = int(np.flatnonzero(near)[np.argmin(np.hypot(cols[near] - col, rows[near] - row))])
            if k not in taken:  # two peaks snapped to one grasp give it once
                taken.append(k)
    for k in np.argsort(-at, kind="stable"):
        if len(taken) >= max_grasps:
            break
        if group[k] and k not in taken and \
                all(max(abs(cols[k] - cols[j]), abs(rows[k] - rows[j])) >= config.min_distance for j in taken):
            taken.append(int(k))


def verify_in_view(peaks: GraspPeaks, quality: np.ndarray, mask: np.ndarray, depth: np.ndarray, K: np.ndarray,
                   view: SquareView, max_grasps: int, config: VerifyConfig = VerifyConfig(),
                   failures: int = 0) -> VerifiedPeaks:
    """`verify_peaks` for a target given in the frame: mask (H, W) bool and depth (H, W, m) in frame
    pixels, K the frame's intrinsics; `view` is the network's view the peaks and quality map are in."""
    px_per_m = float(K[0, 0] / np.median(depth[mask & (depth > 0)]) / view.scale)
    return verify_peaks(peaks, quality, view.crop(mask), view.crop(depth, cv2.INTER_NEAREST_EXACT), px_per_m,
                        max_grasps, config, failures)
