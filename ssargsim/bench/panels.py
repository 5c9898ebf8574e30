"""Panels like the paper's Fig. 13/14: what the cascade sees and does in one planning cycle.

For round 0 of a scenario the cell is built and captured, the planner's segmenter gives the masks
and one planning cycle runs. The panel shows, in the grasp network's 240 x 240 view: the RGB, the
masks, the chosen target's single-target depth (Algorithm 1), its quality map, the grasps drawn
on the RGB; and, from the overview camera, the gripper closing on the target when the executor
runs the best grasp (the "3-D" view, a close-up). Planners without a segmenter and a grasp
network (the oracles) get no panel.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ssargsim import seeding
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.frame_plan import draw_grasps
from ssargsim.bench.episode import resolve_target
from ssargsim.bench.harness import make_observation, planner_context
from ssargsim.control.executor import Executor
from ssargsim.datasets.files import write_image
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side
from ssargsim.planning.registry import make_planner, privileges
from ssargsim.planning.ssargnet.cascade import frame_view
from ssargsim.planning.ssargnet.planner import observation_frame
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.planning.ssargnet.uncovered import uncovered_targets
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.overview import OverviewRenderer
from ssargsim.sim.scenario import Scenario
from ssargsim.sim.scenes import build_cell, generate_scene


def colour_map(values: np.ndarray, colormap: int) -> np.ndarray:
    """A float image scaled from its min to its max and coloured with an OpenCV colormap (RGB)."""
    low, high = float(values.min()), float(values.max())
    scaled = np.clip((values - low) / max(high - low, 1e-9), 0.0, 1.0)
    return cv2.cvtColor(cv2.applyColorMap((255 * scaled).astype(np.uint8), colormap), cv2.COLOR_BGR2RGB)


def has_panel(planner: object) -> bool:
    """Whether a planner exposes the cascade's stages (a segmenter and a grasp network)."""
    return hasattr(planner, "segmenter") and hasattr(planner, "network")


def write_panel(scenario: Scenario, planner_name: str, library: ObjectLibrary, path: Path,
                config: HarnessConfig = HarnessConfig()) -> Path | None:
    """Writes the panel of round 0 of `scenario` to `path` (PNG); None for a planner without stages."""
    planner = make_planner(planner_name, planner_context(config))
    if not has_panel(planner):
        return None
    scene = generate_scene(scenario, 0, library)
    cell = build_cell(scene, library, config.cell)
    rig = CameraRig(cell.model, cell.camera_id, config.cell.camera, cell.geom_object_id)
    capture = rig.capture(cell.data, seeding.rng(Stream.CAPTURE, scenario.seed, 0, 0))
    rig.close()
    ids = set(range(1, len(scene.objects) + 1))
    observation = make_observation(capture, cell, ids, privileges(planner))
    masks = planner.segmenter.masks(observation)
    grasps = list(planner.plan(observation))
    frame = observation_frame(observation)
    view = frame_view(frame, planner.network.size)
    rgb_view = view.crop(capture.rgb)
    mask_view = np.stack([view.crop(m) for m in masks]) if len(masks) else np.zeros((0, *rgb_view.shape[:2]), bool)
    tiles = [rgb_view, draw_instances(rgb_view, mask_view)]
    titles = ["RGB (view)", f"{len(masks)} masks"]
    if grasps:
        best = grasps[0]
        target = (uncovered_targets(frame.depth, frame.K, frame.T_base_camera, masks, frame.workspace_center,
                                    frame.workspace_half_extents, planner.config.uncovered)[best.info["mask_index"] - len(masks)]
                  if best.info.get("uncovered") else masks[best.info["mask_index"]])
        single = view.crop(separate_target(target & (frame.depth > 0), frame.depth))  # Algorithm 1
        quality = planner.network.maps(single, view.crop(target)).quality[0, 0].numpy()
        tiles += [colour_map(single, cv2.COLORMAP_BONE), colour_map(quality, cv2.COLORMAP_VIRIDIS),
                  view.crop(draw_grasps(capture.rgb, grasps))]
        titles += ["single-target depth (Alg. 1)", "quality map", f"grasps (best q={best.quality:.2f})"]
        renderer = OverviewRenderer(cell.model, 480, 360)
        frames: dict[str, np.ndarray] = {}

        def callback(data, phase=None):
            if phase == "grasp":
                frames["grasp"] = renderer.render(data, focus=np.asarray(best.position))

        result = Executor(cell, config.executor).execute(best, resolve_target(best, capture, ids), callback)
        renderer.close()
        if "grasp" in frames:
            tiles.append(cv2.resize(frames["grasp"], (320, 240)))
            titles.append(f"gripper at the grasp: {result.outcome.value}")
    write_image(path, side_by_side(tiles, titles, height=240))
    return path
