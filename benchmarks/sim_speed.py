"""Simulation speed on this machine, for a settled 12-object stacked scene with the arm.

Prints physics steps per second and real-time factor, seconds to generate and settle a scene
(decomposition cache warm), seconds per camera capture (RGB + depth + segmentation at 1280x720)
and per Eq. 1 robust depth. Targets: physics >= 10x real time, a scene <= 3 s, a capture <= 0.3 s.

    MUJOCO_GL=egl python benchmarks/sim_speed.py [--scenario similar-stacked] [--round 2] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace

import mujoco
import numpy as np

from ssargsim.sim.camera import CameraRig
from ssargsim.sim.depth import capture_robust_depth
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import load_scenario
from ssargsim.sim.scenes import build_cell, generate_scene


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", default="similar-stacked")
    parser.add_argument("--count", type=int, default=12)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    scenario = replace(load_scenario(args.scenario), counts=(args.count,))
    library = ObjectLibrary.load()
    for name in library.names(scenario.split):
        library.get(name)  # warm the decomposition cache (not timed)
    generate_scene(scenario, 0, library)  # warm imports, GL, mesh caches

    times = []
    for k in range(args.repeats):
        t0 = time.perf_counter()
        scene = generate_scene(scenario, k + 1, library)
        times.append(time.perf_counter() - t0)
    print(f"scene generate+settle ({args.count} objects, {scenario.arrangement}): "
          f"median {np.median(times):.2f} s over {args.repeats} (min {min(times):.2f}, max {max(times):.2f})")

    t0 = time.perf_counter()
    cell = build_cell(scene, library)
    print(f"cell compile from scene.json: {time.perf_counter() - t0:.2f} s")
    m, d = cell.model, cell.data
    n_steps = 2000
    t0 = time.perf_counter()
    for _ in range(n_steps):
        mujoco.mj_step(m, d)
    dt = time.perf_counter() - t0
    print(f"physics: {n_steps / dt:.0f} steps/s, real-time factor {n_steps * m.opt.timestep / dt:.1f}x "
          f"(timestep {m.opt.timestep * 1e3:.1f} ms, {d.ncon} contacts)")

    rig = CameraRig(m, cell.camera_id, cell.config.camera, cell.geom_object_id)
    rng = np.random.default_rng(0)
    rig.capture(d, rng)
    n = 5
    t0 = time.perf_counter()
    for _ in range(n):
        rgb, depth = rig.render_rgbd(d)
        rig.render_segmentation(d)
    render = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        capture_robust_depth(depth, rig.config.fx, rig.config.depth_frames, rig.config.noise, rng, rig.config.median_kernel)
    robust = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    for _ in range(n):
        rig.capture(d, rng)
    full = (time.perf_counter() - t0) / n
    print(f"capture RGB + depth + segmentation 1280x720: {render:.3f} s")
    print(f"Eq. 1 robust depth ({rig.config.depth_frames} frames, median {rig.config.median_kernel}): {robust:.3f} s")
    print(f"full capture (render + robust depth): {full:.3f} s")
    rig.close()


if __name__ == "__main__":
    main()
