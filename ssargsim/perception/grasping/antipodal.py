"""Antipodal grasp labels of one target in a top view: Jacquard-style rectangles from geometry.

A top-down parallel-jaw grasp is a rectangle in the image: centre (x, y), closing direction theta,
opening (px, along theta) and jaw size (px, across: the pad width). It is labelled a good grasp
when, seen from above,
  * the centre lies on the target and within `max_com_offset` of its centroid (the centre of
    mass, seen from above);
  * every line of the pad strip across the centre crosses the target in one run containing the
    centre, the runs' union fits the stroke minus the opening margin, and the sides are
    near-parallel (the shortest run at least `parallel` of the union);
  * the two finger volumes just outside the opening hold nothing above the fingertips, which
    go `grasp_depth` below the target's top but stop short of the table (the 90th percentile of
    the view's depth: the view is mostly table): no neighbour, no other part of the target.
The image is the network's square view (`ssargsim.planning.ssargnet.view`); `px_per_m` converts
the gripper's metres into its pixels at the target's depth. Angles in radians, image x right, y
down, theta measured from +x towards +y.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.ndimage import maximum_filter1d, minimum_filter1d

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.structures import GraspRectangles


@dataclass(frozen=True)
class AntipodalConfig:
    """Gripper geometry (m) and search resolution of the labeller."""

    stroke: float = 0.085
    opening_margin: float = 0.005
    """Room left on each side between the object and a finger when the gripper opens (m)."""
    pad_width: float = 0.022
    finger_thickness: float = 0.012
    grasp_depth: float = 0.02
    """How far below the target's top the fingertips go (m)."""
    clearance: float = 0.003
    """Obstacles at least this far below the fingertips do not count (m)."""
    parallel: float = 0.8
    max_com_offset: float = 0.05
    angles: int = 12
    """Closing directions in [0, pi)."""
    stride: int = 2
    """Candidate centres every `stride` pixels."""

    def __post_init__(self) -> None:
        for name in ("stroke", "pad_width", "finger_thickness", "grasp_depth", "max_com_offset"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"AntipodalConfig.{name} = {getattr(self, name)}; it must be > 0 m")
        if not 0.0 <= self.opening_margin < self.stroke:
            raise ConfigError(f"AntipodalConfig.opening_margin = {self.opening_margin}; it must be in [0, stroke)")
        if not 0.0 < self.parallel <= 1.0 or self.angles < 1 or self.stride < 1 or self.clearance < 0.0:
            raise ConfigError(f"AntipodalConfig: parallel in (0, 1], angles, stride >= 1, clearance >= 0; got {self}")


def label_grasps(
    target: np.ndarray, scene_depth: np.ndarray, px_per_m: float, config: AntipodalConfig = AntipodalConfig()
) -> GraspRectangles:
    """The good top-down grasps on `target` (H, W bool) given the whole scene's depth (H, W, m;
    0 = invalid) in the same view; see the module docstring."""
    target = np.asarray(target, dtype=bool)
    depth = np.asarray(scene_depth, dtype=np.float32)
    if target.shape != depth.shape or target.ndim != 2:
        raise InputError(f"target {target.shape} and depth {depth.shape} must be one (H, W) view")
    on = target & (depth > 0)
    if not on.any():
        raise InputError("the target has no valid depth pixel in the view")
    if not px_per_m > 0:
        raise InputError(f"px_per_m must be > 0, got {px_per_m}")
    top = float(np.percentile(depth[on], 5))
    table = float(np.percentile(depth[depth > 0], 90))  # the view is mostly table
    tips = min(top + config.grasp_depth, table - config.clearance)  # fingertips stop above the table
    obstacle = (depth > 0) & (depth < tips - config.clearance)
    rows, cols = np.nonzero(target)
    centroid = np.array([cols.mean(), rows.mean()])
    h, w = target.shape
    side = int(np.ceil(np.hypot(h, w))) + 2
    pad = (side - np.array([w, h])) // 2
    canvas = lambda image: cv2.copyMakeBorder(image.astype(np.uint8), pad[1], side - h - pad[1], pad[0], side - w - pad[0], cv2.BORDER_CONSTANT, value=0)  # noqa: E731
    big_target, big_obstacle = canvas(target), canvas(obstacle)
    centre = (side / 2.0, side / 2.0)
    stroke = config.stroke * px_per_m
    margin = config.opening_margin * px_per_m
    jaw = max(1, int(round(config.pad_width * px_per_m)))
    finger = max(1, int(round(config.finger_thickness * px_per_m)))
    found_centres, found_theta, found_opening = [], [], []
    reach = int(np.ceil(stroke / 2.0 + finger)) + jaw + 2  # px a grasp on the target can touch
    for theta in np.arange(config.angles) * np.pi / config.angles:
        # Rotate the view by -theta so that the closing direction theta becomes +x (columns).
        turn = cv2.getRotationMatrix2D(centre, float(np.degrees(theta)), 1.0)
        m = cv2.warpAffine(big_target, turn, (side, side), flags=cv2.INTER_NEAREST)
        if not m.any():
            continue
        # Only the window around the rotated target is analysed: the same numbers, less work.
        x, y, bw, bh = cv2.boundingRect(m)
        r0, c0 = max(y - reach, 0), max(x - reach, 0)
        r1, c1 = min(y + bh + reach, side), min(x + bw + reach, side)
        m = m[r0:r1, c0:c1].astype(bool)
        o = cv2.warpAffine(big_obstacle, turn, (side, side), flags=cv2.INTER_NEAREST)[r0:r1, c0:c1].astype(bool)
        index = np.broadcast_to(np.arange(c0, c1), m.shape)
        # Runs along each row: first and last column of the run through each target pixel.
        starts = np.where(m & ~np.pad(m, ((0, 0), (1, 0)))[:, :-1], index, 0)
        left = np.maximum.accumulate(starts, axis=1)
        ends = np.where(m & ~np.pad(m, ((0, 0), (0, 1)))[:, 1:], index, side)
        right = np.minimum.accumulate(ends[:, ::-1], axis=1)[:, ::-1]
        run = np.where(m, right - left + 1, 0)
        all_on = minimum_filter1d(m.astype(np.int8), jaw, axis=0, mode="constant", cval=0) == 1
        low = minimum_filter1d(np.where(m, left, side), jaw, axis=0, mode="constant", cval=side)
        high = maximum_filter1d(np.where(m, right, -1), jaw, axis=0, mode="constant", cval=-1)
        shortest = minimum_filter1d(run, jaw, axis=0, mode="constant", cval=0)
        half = np.maximum(index - low, high - index) + 0.5  # the opening must be centred on the grasp
        opening = 2.0 * half + 2.0 * margin
        ok = all_on & (shortest >= config.parallel * (high - low + 1)) & (opening <= stroke)
        ok &= (np.arange(r0, r1)[:, None] % config.stride == 0) & (index % config.stride == 0)
        r, c = np.nonzero(ok)  # window px
        if len(r) == 0:
            continue
        # Finger volumes: columns [c + opening/2, + finger] and the mirror, rows of the pad strip.
        integral = cv2.integral(o.astype(np.uint8))
        half_open = opening[r, c] / 2.0
        hits = np.zeros(len(r), dtype=np.int64)
        wh, ww = m.shape
        top, bottom = np.clip(r - jaw // 2, 0, wh), np.clip(r - jaw // 2 + jaw, 0, wh)
        for sign in (-1.0, 1.0):
            inner = c + sign * half_open
            a = np.clip(np.floor(np.minimum(inner, inner + sign * finger)), 0, ww).astype(int)
            b = np.clip(np.ceil(np.maximum(inner, inner + sign * finger)) + 1, 0, ww).astype(int)
            hits += integral[bottom, b] - integral[top, b] - integral[bottom, a] + integral[top, a]
        free = hits == 0
        back = cv2.invertAffineTransform(turn)
        xy = np.stack([c[free] + c0, r[free] + r0, np.ones(int(free.sum()))], axis=1) @ back.T - pad
        near = np.hypot(*(xy - centroid).T) <= config.max_com_offset * px_per_m
        found_centres.append(xy[near])
        found_theta.append(np.full(int(near.sum()), theta))
        found_opening.append(opening[r, c][free][near])
    if not found_centres:
        return GraspRectangles.empty()
    centres = np.concatenate(found_centres)
    return GraspRectangles(centres, np.concatenate(found_theta), np.concatenate(found_opening), np.full(len(centres), float(jaw)))
