"""`grconvnet`: the planar rival of Table IV — GR-ConvNet on the whole scene, 4-DoF, global maximum.

No segmentation and no separation: the robust depth of the whole 240 x 240 workspace view goes
into the network (GR-ConvNet's own use: one map for the scene), the highest-quality peaks of the
scene are the grasps, best first, each converted top-down (`PoseConfig(align_normal=False)`) by
`ssargsim.planning.pose`. Like the cascade it remembers where its grasps failed (harness
feedback): a peak within `miss_radius` of `give_up_after` failed grasps goes last. The shipped
GR-ConvNet weights (`assets/weights/grconvnet.pt`) are used unless it is built with others. Not
privileged.
"""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ssargsim.errors import GeometryError
from ssargsim.grasp import Grasp
from ssargsim.planning.config import CascadeConfig
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Feedback, Observation, Privilege
from ssargsim.planning.pose import Fingers
from ssargsim.planning.registry import register_planner
from ssargsim.planning.strategy import failed_surface_point

if TYPE_CHECKING:
    from ssargsim.perception.grasping.weights import GraspNetwork

PEAKS_PER_GRASP = 3
"""Peaks decoded per grasp returned: spares for the peaks near failed grasps, which go last."""


@register_planner("grconvnet")
class GRConvNetPlanner:
    """GR-ConvNet's grasps on the whole workspace view, straight down, by quality alone."""

    privileges: frozenset[Privilege] = frozenset()
    dof = 4

    def __init__(self, context: PlannerContext | None = None, config: CascadeConfig | None = None,
                 grasp_weights: str | Path = "grconvnet", network: "GraspNetwork | None" = None) -> None:
        from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights

        self.context = context or PlannerContext()
        base = config or CascadeConfig()
        self.config = replace(base, collision_free=False, pose=replace(base.pose, align_normal=False),
                              decode=replace(base.decode, max_grasps=PEAKS_PER_GRASP * base.max_grasps))
        chosen = resolve_weights(self.context.chosen_grasp_weights(grasp_weights))
        self.network = network or load_grasp_network(chosen, self.context.precision)
        self._fingers = Fingers.of(self.context)
        self._misses: list[np.ndarray] = []

    @property
    def weights(self) -> dict[str, Path]:
        """The grasp network's file (the harness records its digest)."""
        return {"grasp": self.network.path} if self.network.path is not None else {}

    def feedback(self, feedback: Feedback) -> None:
        """Harness hook: remembers where (base frame) an executed grasp failed."""
        if (point := failed_surface_point(feedback)) is not None:
            self._misses.append(point)

    def plan(self, observation: Observation) -> list[Grasp]:
        """Up to `max_grasps` top-down grasps over the whole scene, the best quality first."""
        from ssargsim.perception.grasping.decoding import decode_grasps
        from ssargsim.planning.pose import grasp_pose
        from ssargsim.planning.ssargnet.cascade import frame_view
        from ssargsim.planning.ssargnet.planner import observation_frame

        start = time.perf_counter()
        frame = observation_frame(observation)
        view = frame_view(frame, self.network.size)
        peaks = decode_grasps(self.network.maps(view.crop(frame.depth)), self.config.decode)
        grasp_s = time.perf_counter() - start
        clock = time.perf_counter()
        grasps = []
        for row, col, angle, width, quality in zip(peaks.rows, peaks.cols, peaks.angles, peaks.widths, peaks.qualities):
            centre = view.to_frame(np.array([[col, row]], dtype=float))[0]
            try:
                grasps.append(grasp_pose(centre, float(angle), float(width) * view.scale, frame.depth, frame.K,
                                         frame.T_base_camera, self.config.pose, self._fingers, float(quality)))
            except GeometryError:
                continue
        if self.config.give_up_after is not None and self._misses:
            misses = np.asarray(self._misses)
            for grasp in grasps:
                distances = np.linalg.norm(misses - np.asarray(grasp.info["surface_point"]), axis=1)
                grasp.info["failures_near"] = int((distances < self.config.miss_radius).sum())
            grasps.sort(key=lambda g: g.info["failures_near"] >= self.config.give_up_after)  # stable: by quality
        grasps = grasps[: self.config.max_grasps]
        timing = {"grasp": grasp_s, "pose": time.perf_counter() - clock}
        timing["response"] = sum(timing.values())
        for grasp in grasps:
            grasp.info["timing"] = dict(timing)
        return grasps
