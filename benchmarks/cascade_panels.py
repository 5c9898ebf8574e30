"""Panels like the paper's Fig. 13/14: what the cascade sees and does, one per Table III group.

For round 0 of each group (scenes/table3.toml, the smallest object count) the cell is built and
captured, the planner's segmenter gives the masks, and one planning cycle runs. The panel shows,
in the network's 240 x 240 view: the RGB, the masks, the chosen target's single-target depth
(Algorithm 1), its quality map, the grasp drawn on the RGB; and, from the overview camera, the
gripper closing on the target when the executor runs that grasp (the "3-D" view, a close-up). Written as
`<out>/<group>.png`.

    MUJOCO_GL=egl python benchmarks/cascade_panels.py --planner ss-argnet-oracle-masks --out benchmarks/results/panels
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from ssargsim import seeding
from ssargsim.bench.harness import _observation, planner_context, resolve_target
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.tables import TABLE3_GROUPS, groups, profile
from ssargsim.control.executor import Executor
from ssargsim.datasets.files import write_image
from ssargsim.perception.grasping.decoding import decode_grasps
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side
from ssargsim.planning.registry import make_planner, privileges
from ssargsim.planning.ssargnet.cascade import frame_view
from ssargsim.planning.ssargnet.planner import observation_frame
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.overview import OverviewRenderer
from ssargsim.sim.scenes import build_cell, generate_scene
from ssargsim.bench.frame_plan import draw_grasps


def _colour(values: np.ndarray, colormap: int) -> np.ndarray:
    low, high = float(values.min()), float(values.max())
    scaled = np.clip((values - low) / max(high - low, 1e-9), 0.0, 1.0)
    return cv2.cvtColor(cv2.applyColorMap((255 * scaled).astype(np.uint8), colormap), cv2.COLOR_BGR2RGB)


def panel(group: str, planner_name: str, library: ObjectLibrary, out: Path) -> Path:
    """The panel of round 0 of one group."""
    scenario = groups([group], profile("quick"))[0]
    config = HarnessConfig()
    scene = generate_scene(scenario, 0, library)
    cell = build_cell(scene, library, config.cell)
    rig = CameraRig(cell.model, cell.camera_id, config.cell.camera, cell.geom_object_id)
    capture = rig.capture(cell.data, seeding.rng(Stream.CAPTURE, scenario.seed, 0, 0))
    rig.close()
    planner = make_planner(planner_name, planner_context(config))
    observation = _observation(capture, cell, set(range(1, len(scene.objects) + 1)), privileges(planner))
    masks = planner.segmenter.masks(observation)
    grasps = planner.plan(observation)
    frame = observation_frame(observation)
    view = frame_view(frame, planner.network.size)
    rgb_view = view.crop(capture.rgb)
    mask_view = np.stack([view.crop(m) for m in masks]) if len(masks) else np.zeros((0, *rgb_view.shape[:2]), bool)
    tiles = [rgb_view, draw_instances(rgb_view, mask_view)]
    titles = ["RGB (view)", f"{len(masks)} masks"]
    if grasps:
        best = grasps[0]
        target = masks[best.info["mask_index"]]
        single = view.crop(separate_target(target & (frame.depth > 0), frame.depth))
        maps = planner.network.maps(single)
        quality = maps.quality[0, 0].numpy()
        decode_grasps(maps, planner.config.decode)  # the same decoding the planner ran
        tiles += [_colour(single, cv2.COLORMAP_BONE), _colour(quality, cv2.COLORMAP_VIRIDIS),
                  view.crop(draw_grasps(capture.rgb, grasps))]
        titles += ["single-target depth (Alg. 1)", "quality map", f"grasps (best q={best.quality:.2f})"]
        executor = Executor(cell, config.executor)
        renderer = OverviewRenderer(cell.model, 480, 360)
        frames: dict[str, np.ndarray] = {}

        def callback(data, phase=None):
            if phase == "grasp":
                frames["grasp"] = renderer.render(data, focus=np.asarray(best.position))

        result = executor.execute(best, resolve_target(best, capture, set(range(1, len(scene.objects) + 1))), callback)
        renderer.close()
        if "grasp" in frames:
            tiles.append(cv2.resize(frames["grasp"], (320, 240)))
            titles.append(f"gripper at the grasp: {result.outcome.value}")
    path = out / f"{group}.png"
    write_image(path, side_by_side(tiles, titles, height=240))
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", default="ss-argnet")
    parser.add_argument("--groups", nargs="+", default=list(TABLE3_GROUPS))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/panels"))
    args = parser.parse_args()
    library = ObjectLibrary.load()
    for group in args.groups:
        print(panel(group, args.planner, library, args.out))


if __name__ == "__main__":
    main()
