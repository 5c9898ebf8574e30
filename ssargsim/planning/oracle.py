"""The oracle planners: antipodal grasps on the highest object, from ground-truth masks.

`oracle-geometric` sees the robust depth like any planner, plus the ground-truth segmentation
(privileged), and ranks antipodal grasps by geometry alone. `oracle`, the benchmark's upper
bound, also rolls its candidates out in a copy of the simulation and executes one that works.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import replace

import numpy as np

from ssargsim.planning.config import OracleConfig
from ssargsim.errors import GeometryError
from ssargsim.geometry import axis_angle_to_matrix, rotation_between
from ssargsim.grasp import Grasp
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Feedback, Observation, Privilege
from ssargsim.planning.pointcloud import observation_points, surface_normal
from ssargsim.planning.registry import register_planner
from ssargsim.planning.strategy import highest_first, object_heights
from ssargsim.sim.robot import GRIPPER_MAX_WIDTH
from ssargsim.sim.gripper import calibrate_gripper

_DOWN = np.array([0.0, 0.0, -1.0])


def _frame(approach: np.ndarray, angle: float) -> np.ndarray:
    """Gripper rotation whose z is `approach` and whose x is at `angle` about it."""
    base = rotation_between(np.array([0.0, 0.0, 1.0]), approach)
    c, s = np.cos(angle), np.sin(angle)
    spin = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return base @ spin


@register_planner("oracle-geometric")
class OraclePlanner:
    """Antipodal grasps on the highest visible object, approached along its surface normal."""

    privileges = frozenset({Privilege.GROUND_TRUTH})

    def __init__(self, context: PlannerContext | None = None, config: OracleConfig = OracleConfig()) -> None:
        self.context = context or PlannerContext()
        self.config = config
        self._gripper = calibrate_gripper(self.context.cell)
        self._failures: dict[int, int] = {}

    def feedback(self, feedback: Feedback) -> None:
        """Harness hook: remembers objects it failed on, so it moves on instead of repeating."""
        target = feedback.record.get("target") if feedback.record else None
        if target is not None and not feedback.success:
            self._failures[target] = self._failures.get(target, 0) + 1

    def plan(self, observation: Observation) -> list[Grasp]:
        """Up to `max_candidates` grasps, best first."""
        return self.candidates(observation, self.config.max_candidates)

    def candidates(self, observation: Observation, limit: int) -> list[Grasp]:
        """Up to `limit` grasps over the objects in play, ranked by the collision-free strategy:
        the highest object first, unless its fingers would land on a neighbour; then the next
        object whose grasp is free goes before it."""
        cfg = self.config
        objects, scene, scene_ids, viewpoint = self._scene(observation)
        clear: list[Grasp] = []
        blocked: list[Grasp] = []
        for object_id in objects:
            found = self._grasps_for(object_id, scene, scene_ids, viewpoint, cfg.candidates_per_object)
            (clear if _is_clear(found) else blocked).extend(found)
            if len(clear) >= limit:
                break
        grasps = clear + blocked
        if len(grasps) < limit and objects:
            # Nothing (more) fits the stroke: try the highest object across its narrowest side.
            grasps += self._grasps_for(objects[0], scene, scene_ids, viewpoint, cfg.candidates_per_object, relaxed=True)
        return grasps[:limit]

    def _scene(self, observation: Observation) -> tuple[list[int], np.ndarray, np.ndarray, np.ndarray]:
        """Object ids in strategy order (highest first; objects failed on `give_up_after` times
        last), the valid base-frame points, their object ids, and the camera position."""
        gt = observation.ground_truth
        cfg = self.config
        points = observation_points(observation, cfg.stride)
        seg = gt.segmentation[:: cfg.stride, :: cfg.stride]
        valid = np.isfinite(points[..., 0])
        heights = object_heights(points, seg, gt.object_ids, cfg.min_points)
        objects = highest_first(heights, self._failures, cfg.give_up_after)
        return objects, points[valid], seg[valid], observation.T_base_camera[:3, 3]

    def _grasps_for(
        self, object_id: int, scene: np.ndarray, scene_ids: np.ndarray, viewpoint: np.ndarray, count: int,
        relaxed: bool = False,
    ) -> list[Grasp]:
        """Up to `count` distinct grasps on one object, best first; `relaxed` accepts objects wider
        than the stroke."""
        cfg = self.config
        target = scene[scene_ids == object_id]
        reach = np.linalg.norm(scene[:, :2] - np.median(target[:, :2], axis=0), axis=1) < 0.2
        others = scene[(scene_ids != object_id) & reach & (scene[:, 2] > 0.003)]  # neighbours, not the table
        top = np.percentile(target[:, 2], 95)
        upper = target[target[:, 2] > top - 0.03]
        candidates = []
        low = top < cfg.low_object_height  # flat things: normals are noise, come straight down
        centroid = np.median(target[:, :2], axis=0)  # top-view centre: close to the centre of mass
        spread = max(0.02, float(np.percentile(np.linalg.norm(target[:, :2] - centroid, axis=1), 90)))
        for centre in self._centres(upper):
            approach = _DOWN.copy() if low else self._approach(target, centre, viewpoint)
            for angle in np.linspace(0.0, np.pi, cfg.n_angles, endpoint=False):
                for depth in cfg.grasp_depths:
                    grasp = self._evaluate(object_id, _frame(approach, angle), centre, target, others, depth, relaxed)
                    if grasp is not None:
                        # Off-centre grasps turn the object in the fingers as it lifts.
                        offset = np.linalg.norm(np.asarray(grasp.position[:2]) - centroid) / spread
                        candidates.append(replace(grasp, quality=grasp.quality * (1.0 - cfg.offset_weight * min(1.0, offset))))
        candidates.sort(key=lambda g: -g.quality)
        distinct: list[Grasp] = []
        for g in candidates:  # drop near-duplicates (same pose from several centres or depths)
            if all(np.linalg.norm(g.as_vector() - d.as_vector()) > 0.01 for d in distinct):
                distinct.append(g)
        candidates = distinct
        # After failures on this object, try its next-best grasps rather than the same one again.
        skip = 3 * self._failures.get(object_id, 0) % max(1, len(candidates))
        return (candidates[skip:] + candidates[:skip])[:count]

    def _centres(self, upper: np.ndarray) -> list[np.ndarray]:
        """Grasp centres on the object's top: its middle and points along its long axis."""
        xy = upper[:, :2]
        mean = np.median(xy, axis=0)
        _, vectors = np.linalg.eigh(np.cov((xy - mean).T))
        axis = vectors[:, -1]
        along = (xy - mean) @ axis
        length = np.percentile(along, 95) - np.percentile(along, 5)
        centres = []
        for offset in self.config.centre_offsets:
            goal = mean + axis * offset * length
            near = np.linalg.norm(xy - goal, axis=1)
            if near.min() < 0.01:
                centres.append(upper[np.argmin(near)])
        return centres

    def _approach(self, target: np.ndarray, centre: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
        """Into the surface along its normal (Eq. 13–14), tilted at most `max_tilt` from vertical."""
        cfg = self.config
        try:
            approach = -surface_normal(target, centre, viewpoint, cfg.normal_radius)
        except GeometryError:
            return _DOWN.copy()
        tilt = np.arccos(np.clip(np.dot(approach, _DOWN), -1.0, 1.0))
        if tilt > cfg.max_tilt:
            axis = np.cross(_DOWN, approach)
            approach = axis_angle_to_matrix(axis / np.linalg.norm(axis) * cfg.max_tilt) @ _DOWN
        return approach

    def _evaluate(
        self, object_id: int, rotation: np.ndarray, centre: np.ndarray, target: np.ndarray, others: np.ndarray,
        depth: float, relaxed: bool = False,
    ) -> Grasp | None:
        """Width, depth and collision check of one closing direction; None if infeasible."""
        cfg = self.config
        x_axis, y_axis, z_axis = rotation[:, 0], rotation[:, 1], rotation[:, 2]
        rel = target - centre
        along_y, along_z = rel @ y_axis, rel @ z_axis
        # Points the pads can touch: the slab across the pads, from the top down to the fingertips.
        width_guess = cfg.max_width
        tip = self._gripper.tip_depth_for_width(width_guess)
        slab = (np.abs(along_y) < cfg.pad_half_width) & (along_z > -0.01) & (along_z < depth + tip)
        if slab.sum() < 10:
            return None
        xs = rel[slab] @ x_axis
        lo, hi = np.percentile(xs, 1), np.percentile(xs, 99)
        width = float(hi - lo)
        if width < 0.004 or (width > cfg.max_width and not relaxed):
            return None
        too_wide = width > cfg.max_width
        width = min(width, GRIPPER_MAX_WIDTH - cfg.width_clearance / 2)  # relaxed: the full stroke
        grasp_width = min(width + cfg.width_clearance, GRIPPER_MAX_WIDTH)
        tip = self._gripper.tip_depth_for_width(grasp_width)  # fingertips reach further as they close
        mid = centre + x_axis * (lo + hi) / 2.0
        tcp = mid + z_axis * depth
        opening = min(GRIPPER_MAX_WIDTH, grasp_width + self.context.opening_margin)
        # Lowest fingertip corner: a tilted gripper dips one finger below the TCP axis.
        tip_z = (tcp + z_axis * tip)[2] - abs(x_axis[2]) * (opening / 2 + cfg.finger_thickness) - abs(
            y_axis[2]
        ) * cfg.pad_half_width
        if tip_z < cfg.table_clearance:  # back off along the approach until the tips clear the table
            tcp = tcp - z_axis * (cfg.table_clearance - tip_z) / max(1e-3, -z_axis[2])
        # Collision: points of other objects inside the two finger volumes as the gripper descends.
        collisions = 0
        if len(others):
            rel_o = others - mid
            ox, oy, oz = rel_o @ x_axis, rel_o @ y_axis, rel_o @ z_axis
            in_y = np.abs(oy) < cfg.pad_half_width + 0.004
            in_z = oz < depth + tip
            inner = opening / 2.0
            in_x = (np.abs(ox) > inner) & (np.abs(ox) < inner + cfg.finger_thickness)
            between = np.abs(ox) <= width / 2.0
            collisions = int(np.count_nonzero(in_x & in_y & in_z)) + int(np.count_nonzero(between & in_y & (oz < 0.0) & (oz > -0.005)))
        tilt = np.arccos(np.clip(-z_axis[2], -1, 1))
        # How much of the pads' length the object fills (a thin handle gives little to hold).
        tip_along = float((tcp - centre) @ z_axis) + tip
        held = along_z[slab]
        overlap = min(tip_along, float(held.max())) - max(tip_along - cfg.pad_height, float(held.min()))
        contact = float(np.clip(overlap / cfg.pad_height, 0.0, 1.0))
        reach = float(np.clip(((tcp - centre) @ z_axis) / max(cfg.grasp_depths), 0.0, 1.0))  # deeper holds better
        quality = float(
            0.3 * np.clip(1.0 - width / GRIPPER_MAX_WIDTH, 0, 1) + 0.2 * (1 - tilt / np.pi) + 0.35 * contact
            + 0.15 * reach
        )
        if collisions:
            quality *= 0.2 / (1 + collisions / 10)
        # Grasps that need nearly the whole stroke leave no room for error: later, if at all.
        quality *= 1.0 - cfg.near_stroke_penalty * float(np.clip((grasp_width - cfg.comfortable_width) / (
            GRIPPER_MAX_WIDTH - cfg.comfortable_width), 0.0, 1.0))
        if too_wide:
            quality *= 0.01 * (1.0 - min(1.0, (hi - lo - cfg.max_width) / cfg.max_width))
        return Grasp.from_pose(tcp, rotation, grasp_width, quality=quality, target=object_id,
                               info={"object_width": width, "collision_points": collisions})


@register_planner("oracle")
class VerifiedOraclePlanner(OraclePlanner):
    """The benchmark's ceiling: the geometric oracle's candidates, each rolled out in a copy of
    the simulation (Privilege.SIMULATOR) until one succeeds.

    Candidates are rolled out in the strategy's order, a few per object at a time: the best of
    the highest clear object, of the next, ..., then the next-best of each, up to `rollouts`.
    It returns the first that succeeds; if none does, the first that would at least execute (it
    fails, but changes the pile), else nothing (`no_grasp`). An object no candidate can take is
    thus shown to be out of reach of this executor's parallel-jaw grasps, for the candidates
    tried (see the attempt records and objects.md).
    """

    privileges = frozenset({Privilege.GROUND_TRUTH, Privilege.SIMULATOR})

    def plan(self, observation: Observation) -> list[Grasp]:
        executable: list[Grasp] = []
        for grasp in itertools.islice(self._rollout_order(observation), self.config.rollouts):
            outcome = observation.simulator.try_grasp(grasp)
            if outcome == "success":
                return [grasp]
            if outcome not in ("unreachable", "no_grasp") and not executable:
                executable.append(grasp)
        return executable

    def _rollout_order(self, observation: Observation) -> Iterator[Grasp]:
        """Candidates round-robin over the objects in strategy order, computed lazily."""
        cfg = self.config
        step = cfg.candidates_per_object
        objects, scene, scene_ids, viewpoint = self._scene(observation)
        lists: list[list[Grasp]] = []
        blocked: list[list[Grasp]] = []
        for object_id in objects:
            found = self._grasps_for(object_id, scene, scene_ids, viewpoint, cfg.rollouts)
            lists.append(found)
            if _is_clear(found):
                yield from found[:step]
            else:
                blocked.append(found)
        for found in blocked:
            yield from found[:step]
        for start in range(step, cfg.rollouts, step):
            for found in lists:
                yield from found[start : start + step]
        for object_id in objects:
            yield from self._grasps_for(object_id, scene, scene_ids, viewpoint, step, relaxed=True)


def _is_clear(grasps: list[Grasp]) -> bool:
    """True if the best of an object's grasps puts no finger on a neighbour."""
    return bool(grasps) and grasps[0].info["collision_points"] == 0
