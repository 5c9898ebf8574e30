"""Capture speed: the parts of a D435i capture, in wall milliseconds, on the first frames of scenes.

For the first frame of each Table III group (the quick profile's round: the smallest count) it times, median of
`--repeats` runs each: the RGB-D render, Eq. 1 over the configured frames (the noise draws and the
robust depth), the sensor's part as the harness records it (`CameraRig.capture_timed`: render +
Eq. 1), the ground-truth segmentation render (not counted in the capture time), and the whole
`CameraRig.capture`; the timed parts take turns, call by call (`timing.turns_ms`). Rendering uses
llvmpipe's own threads (LP_NUM_THREADS); Eq. 1 runs on one.

    MUJOCO_GL=egl python benchmarks/capture_speed.py [--repeats 7] [--seed-offset 0]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from ssargsim import seeding
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.tables import TABLE3_GROUPS, groups, profile
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.depth import capture_robust_depth
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenes import build_cell, generate_scene

sys.path.insert(0, str(Path(__file__).parent))
from timing import turns_ms  # noqa: E402

PARTS = ("render RGB-D", "Eq. 1", "sensor (recorded)", "ground-truth render", "whole capture")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed-offset", type=int, default=0)
    args = parser.parse_args()
    config, library = HarnessConfig(), ObjectLibrary.load()
    camera = config.cell.camera
    print("| scene | " + " | ".join(f"{part} (ms)" for part in PARTS) + " |")
    print("|---|" + "---:|" * len(PARTS))
    rows = []
    for scenario in groups(TABLE3_GROUPS, profile("quick"), args.seed_offset):
        cell = build_cell(generate_scene(scenario, 0, library), library, config.cell)
        rig = CameraRig(cell.model, cell.camera_id, camera, cell.geom_object_id)

        def rng() -> np.random.Generator:
            return seeding.rng(Stream.CAPTURE, scenario.seed, 0, 0)

        rig.capture(cell.data, rng())  # warm-up: GL buffers, the smooth field's grid
        _, depth_true = rig.render_rgbd(cell.data)
        times = turns_ms({
            "render": lambda: rig.render_rgbd(cell.data),
            "eq1": lambda: capture_robust_depth(depth_true, camera.fx, camera.depth_frames, camera.noise, rng(),
                                                kernel=camera.median_kernel),
            "truth": lambda: rig.render_segmentation(cell.data),
            "whole": lambda: rig.capture(cell.data, rng()),
        }, args.repeats, warmup=0)
        sensor = 1e3 * float(np.median([rig.capture_timed(cell.data, rng())[1] for _ in range(args.repeats)]))
        row = [float(np.median(times["render"])), float(np.median(times["eq1"])), sensor,
               float(np.median(times["truth"])), float(np.median(times["whole"]))]
        rig.close()
        rows.append(row)
        print(f"| {scenario.name} ({len(cell.objects)} objects) | " + " | ".join(f"{v:.0f}" for v in row) + " |")
    print("| median | " + " | ".join(f"{v:.0f}" for v in np.median(rows, axis=0)) + " |")


if __name__ == "__main__":
    main()
