"""The SS-ARGNet cascade (paper Fig. 2): masks -> Algorithm 1 -> grasp network -> 7-DoF grasps.

One planning cycle on an RGB-D frame (robust depth, Eq. 1):
  1. segmentation: one mask per object (`ssargsim.planning.ssargnet.segmenter`);
  2. the collision-free strategy (Sec. V-D, `ssargsim.planning.strategy`): the objects ordered
     by height, the highest first (or, without it, every object at once); with `height_band` (a
     variant), in layers, the best grasp of the highest layer first; with `workspace_margin` (a
     variant), none pushed off the workspace;
  3. separation: Algorithm 1 on each target's mask, in the 240 x 240 workspace view (or the view
     around the target, for a network trained on the per-object view: its weights file says; with
     `follow_target`, a variant, the same square moved onto a target that has left it or lies
     within `follow_margin` of its edge);
  4. grasp prediction: the network's four maps, the best peaks inside the target's mask (with
     `verify`, checked against the target's feasible antipodal grasps, the verified ones first;
     with `retry_radius`, a variant, away from the grasps that failed on it);
  5. pose: each peak to a 7-DoF grasp in the base frame (Eq. 9–16, `ssargsim.planning.pose`),
     closing to the predicted width (or the full stroke with `fixed_width`);
  6. with `uncovered` (a variant), a frame whose masks gave no grasp is planned again on the
     above-table regions no mask covers (`ssargsim.planning.ssargnet.uncovered`).
With `mask_overlap` (a variant), masks lying mostly inside masks before them are dropped first.
With the strategy the grasps come target by target in height order (with `height_band`, layer
by layer, each layer's sorted by quality); without it, all targets' grasps sorted by quality (the
global maximum first: the paper's ablation). The grasps are computed as they are drawn
(`iter_cascade`): with the strategy, steps 3–5 of the next target run only when the executor asks
for a grasp beyond those of the targets before it. Every grasp carries `info["timing"]`: the
seconds of each stage from the captured frames to that grasp and `response`, their sum (the
paper's response time).
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from itertools import islice

import numpy as np

from ssargsim.errors import GeometryError, InputError
from ssargsim.grasp import Grasp
from ssargsim.perception.grasping.decoding import decode_grasps
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.planning.config import CascadeConfig
from ssargsim.planning.pointcloud import depth_to_points
from ssargsim.planning.pose import Fingers, grasp_pose
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.planning.ssargnet.uncovered import uncovered_targets
from ssargsim.planning.ssargnet.verification import verify_in_view
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.planning.ssargnet.view import following_view, object_view, workspace_view
from ssargsim.planning.strategy import (height_layers, highest_first, misses_near, near_misses, object_heights,
                                       outside_workspace)
from ssargsim.sim.robot import GRIPPER_MAX_WIDTH


@dataclass(frozen=True)
class Frame:
    """An RGB-D frame and its camera: what the cascade plans on (inside the cell or outside it)."""

    rgb: np.ndarray
    """uint8 (H, W, 3)."""
    depth: np.ndarray
    """float32 (H, W) metres along the optical axis, 0 = invalid (the robust depth of Eq. 1)."""
    K: np.ndarray
    T_base_camera: np.ndarray
    """4x4 pose of the OpenCV camera frame in the base frame (identity: plan in the camera frame)."""
    workspace_center: tuple[float, float] | None = None
    workspace_half_extents: tuple[float, float] | None = None
    """The pile region (base frame, m): the view is the square around it; None: the centred
    square of the frame (unless `view` is given)."""
    view: SquareView | None = None
    """The network's view, if chosen in the image (e.g. around a workspace mask)."""


def frame_view(frame: Frame, size: int) -> SquareView:
    """The network's square view of a frame: `frame.view` if set, the square around the workspace
    if known, else the centred square."""
    h, w = frame.depth.shape
    if frame.view is not None:
        return SquareView(frame.view.u0, frame.view.v0, frame.view.side, size)
    if frame.workspace_center is not None and frame.workspace_half_extents is not None:
        return workspace_view(frame.K, frame.T_base_camera, (w, h), frame.workspace_center,
                              frame.workspace_half_extents, size=size)
    return SquareView.centred((h, w), size)


def distinct_masks(masks: np.ndarray, candidates: np.ndarray, max_overlap: float, stride: int = 1) -> np.ndarray:
    """The `candidates` (indices into masks (K, H, W) bool, in order) whose pixels lie inside the
    kept masks before them for at most `max_overlap` of their area (counted every `stride` px)."""
    grid = masks[:, ::stride, ::stride]
    covered = np.zeros(grid.shape[1:], dtype=bool)
    kept = []
    for k in candidates:
        area = int(grid[k].sum())
        if area and (grid[k] & covered).sum() <= max_overlap * area:
            kept.append(int(k))
            covered |= grid[k]
    return np.asarray(kept, dtype=np.int64)


def _search_mask(frame: Frame, mask: np.ndarray, mask_view: np.ndarray, view: SquareView,
                 misses: Sequence[np.ndarray], failed: bool, config: CascadeConfig) -> np.ndarray:
    """The target's mask in the view for the peak search. With `config.mask_above_table` (and a
    known table), only the pixels whose points stand that high above the table; then, on a target
    `failed` on, with `config.retry_radius`, without the pixels whose points lie that near a failed
    grasp. Each step keeps what it had if it would leave nothing."""
    table = config.pose.table_height
    above = config.mask_above_table is not None and table is not None
    retry = failed and config.retry_radius is not None
    if not (above or retry):
        return mask_view
    points = depth_to_points(frame.depth, frame.K, frame.T_base_camera, 1, where=mask)
    search = mask_view
    if above:
        with np.errstate(invalid="ignore"):  # NaN outside the mask: not above
            kept = view.crop(mask & (points[..., 2] >= table + config.mask_above_table)) & search
        search = kept if kept.any() else search
    if retry:
        kept = view.crop(mask & ~near_misses(points, misses, config.retry_radius)) & search
        search = kept if kept.any() else search
    return search


def plan_cascade(frame: Frame, masks: np.ndarray, network: GraspNetwork, config: CascadeConfig,
                 fingers: Fingers | None = None, segmentation_s: float = 0.0,
                 misses: Sequence[np.ndarray] = ()) -> list[Grasp]:
    """Every grasp `iter_cascade` gives, at once (for a caller that wants the whole ranking)."""
    return list(iter_cascade(frame, masks, network, config, fingers, segmentation_s, misses))


def iter_cascade(frame: Frame, masks: np.ndarray, network: GraspNetwork, config: CascadeConfig,
                 fingers: Fingers | None = None, segmentation_s: float = 0.0,
                 misses: Sequence[np.ndarray] = ()) -> Iterator[Grasp]:
    """Ranked 7-DoF grasps (base frame) of a frame and its object masks (K, H, W) bool, computed
    as they are drawn: with the strategy, a target's maps only when the grasps before it are used
    up (the executor rarely needs a second; `bench.candidates`), and `config.max_grasps` at most.

    `segmentation_s` is the time the masks took; each grasp's `info["timing"]` holds the seconds
    of each stage from the frames to that grasp, and `response`, their sum. `misses` are the
    surface points (base frame, m) of the episode's failed grasps (`config.give_up_after`).
    With `config.uncovered`, a frame whose masks give no grasp is planned again on the
    above-table regions no mask covers (their grasps carry `info["uncovered"]` and a
    `mask_index` counting on after the masks'). The masks are checked at the call.
    """
    masks = np.asarray(masks, dtype=bool)
    if masks.ndim != 3 or masks.shape[1:] != frame.depth.shape:
        raise InputError(f"masks {masks.shape} must be a (K, H, W) stack on the {frame.depth.shape} depth image")
    timing = {"segmentation": segmentation_s, "strategy": 0.0, "separation": 0.0, "grasp": 0.0, "pose": 0.0}
    grasps = _every_grasp(frame, masks, network, config, fingers, tuple(misses), timing)
    return (_stamped(grasp, timing) for grasp in islice(grasps, config.max_grasps))


def _every_grasp(frame: Frame, masks: np.ndarray, network: GraspNetwork, config: CascadeConfig,
                 fingers: Fingers | None, misses: tuple[np.ndarray, ...], timing: dict[str, float]) -> Iterator[Grasp]:
    """The masks' grasps in the cascade's order, then, if they gave none and `config.uncovered`
    asks for it, those of the uncovered regions."""
    given = False
    for grasp in _plan_targets(frame, masks, network, config, fingers, misses, timing):
        given = True
        yield grasp
    if given or config.uncovered is None:
        return
    clock = time.perf_counter()
    regions = uncovered_targets(frame.depth, frame.K, frame.T_base_camera, masks, frame.workspace_center,
                                frame.workspace_half_extents, config.uncovered)
    timing["segmentation"] += time.perf_counter() - clock
    for grasp in _plan_targets(frame, regions, network, config, fingers, misses, timing):
        grasp.info.update(mask_index=grasp.info["mask_index"] + len(masks), uncovered=True)
        yield grasp


def _stamped(grasp: Grasp, timing: dict[str, float]) -> Grasp:
    """`grasp` carrying the stage seconds spent so far and `response`, their sum."""
    grasp.info["timing"] = {**timing, "response": sum(timing.values())}
    return grasp


def _plan_targets(frame: Frame, masks: np.ndarray, network: GraspNetwork, config: CascadeConfig,
                  fingers: Fingers | None, misses: Sequence[np.ndarray], timing: dict[str, float]) -> Iterator[Grasp]:
    """Steps 2–5 on the masks: the grasps in the cascade's order, a layer of the strategy at a
    time (a target, without `height_band`; every target, without the strategy), each stage's
    seconds added to `timing`. With `config.verify`, the unverified grasps come after every
    verified one."""
    start = time.perf_counter()
    measured = frame.depth > 0
    kept = np.flatnonzero([np.count_nonzero(m & measured) >= config.min_mask_pixels for m in masks])
    if config.mask_overlap is not None:
        kept = distinct_masks(masks, kept, config.mask_overlap, config.height_stride)
    masks = masks[kept]
    labels = np.zeros(frame.depth.shape, dtype=np.int32)
    for k in range(len(masks), 0, -1):  # the last first, so a pixel of several masks keeps the first's id
        labels[masks[k - 1]] = k
    stride = config.height_stride
    points = depth_to_points(frame.depth, frame.K, frame.T_base_camera, stride, where=labels > 0)
    heights = object_heights(points, labels[::stride, ::stride], list(range(1, len(masks) + 1)))
    if config.workspace_margin is not None:
        if frame.workspace_center is None or frame.workspace_half_extents is None:
            raise InputError("CascadeConfig.workspace_margin needs the frame's workspace_center and "
                             "workspace_half_extents (base frame, m); give them or set it to None")
        outside = outside_workspace(points, labels[::stride, ::stride], heights, frame.workspace_center,
                                    frame.workspace_half_extents, config.workspace_margin)
        heights = {t: h for t, h in heights.items() if t not in outside}
    failures = misses_near(points, labels[::stride, ::stride], heights, misses, config.miss_radius)
    given_up = {t for t, n in failures.items() if config.give_up_after is not None and n >= config.give_up_after}
    if not config.collision_free:
        layers = [sorted(heights, key=lambda target: target in given_up)]
    elif config.height_band is None:
        layers = [[target] for target in highest_first(heights, failures, config.give_up_after)]
    else:
        layers = height_layers(heights, config.height_band, failures, config.give_up_after)
    order = [target for layer in layers for target in layer][: config.max_targets]
    view = base_view = frame_view(frame, network.size)
    timing["strategy"] += time.perf_counter() - start
    pending: list[Grasp] = []  # the grasps of the layer under way
    unverified: list[Grasp] = []
    layer_of = {target: k for k, layer in enumerate(layers) for target in layer}
    for target, next_target in zip(order, [*order[1:], None]):
        mask = masks[target - 1]
        clock = time.perf_counter()
        if network.view == "object":  # the network learnt a square around each target: feed it that
            view = object_view(mask, frame.depth, frame.K, network.object_view_m, network.size)
        elif config.follow_target:
            border = config.follow_margin * frame.K[0, 0] / float(np.median(frame.depth[mask & measured]))
            view = following_view(base_view, mask, int(np.ceil(border)))
        single = view.crop(separate_target(mask & measured, frame.depth))  # Algorithm 1
        mask_view = view.crop(mask)
        timing["separation"] += time.perf_counter() - clock
        clock = time.perf_counter()
        maps = network.maps(single, mask_view)
        search = _search_mask(frame, mask & measured, mask_view, view, misses, bool(failures.get(target)), config)
        peaks = decode_grasps(maps, config.decode, mask=search)
        if not len(peaks) and search is not mask_view:  # no peak away from the misses: the best one again
            peaks = decode_grasps(maps, config.decode, mask=mask_view)
        verified = np.zeros(len(peaks), dtype=bool)
        if config.verify is not None:
            checked = verify_in_view(peaks, maps.quality[0, 0].numpy(), mask, frame.depth, frame.K, view,
                                     config.decode.max_grasps, config.verify, failures.get(target, 0))
            peaks, verified = checked.peaks, checked.verified
        timing["grasp"] += time.perf_counter() - clock
        clock = time.perf_counter()
        found = []
        others = (labels > 0) & ~mask if config.support_on_masks else None  # the fingers' possible supports
        for row, col, angle, width, quality, ok in zip(peaks.rows, peaks.cols, peaks.angles, peaks.widths,
                                                       peaks.qualities, verified):
            centre = view.to_frame(np.array([[col, row]], dtype=float))[0]
            opening = GRIPPER_MAX_WIDTH if config.fixed_width else None
            try:
                grasp = grasp_pose(centre, float(angle), float(width) * view.scale, frame.depth, frame.K,
                                   frame.T_base_camera, config.pose, fingers=fingers, quality=float(quality),
                                   target_mask=mask if config.normal_on_target else None,
                                   support_mask=others)
            except GeometryError:
                continue  # no depth under the peak: the next peak
            if opening is not None:
                grasp = Grasp(grasp.position, grasp.rotvec, opening, grasp.quality, None, grasp.info)
            grasp.info.update({"mask_index": int(kept[target - 1]), "height_m": heights[target],
                               "failures_near": failures.get(target, 0),
                               "opening_px": float(width) * view.scale, "verified": bool(ok)})
            found.append(grasp)
        timing["pose"] += time.perf_counter() - clock
        pending.extend(found)
        if next_target is not None and layer_of[next_target] == layer_of[target]:
            continue
        if not config.collision_free:  # the global maximum of quality over all targets (given-up ones last)
            given_up_masks = {int(kept[t - 1]) for t in given_up}
            pending.sort(key=lambda g: (g.info["mask_index"] in given_up_masks, -g.quality))
        elif config.height_band is not None:  # the best grasp of a layer first
            pending.sort(key=lambda g: -g.quality)
        for grasp in pending:
            if config.verify is None or grasp.info["verified"]:
                yield grasp
            else:  # a verified grasp on a lower target before an unverified one
                unverified.append(grasp)
        pending = []
    yield from unverified
