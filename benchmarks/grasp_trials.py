"""Each grasp network's best grasp on a target, tried with the cell's robot: Table I by execution.

Table I scores a network by rectangle overlap with labels; a robot lab asks whether the grasp
holds. For scenes drawn as the grasp data draws them (`ssargsim.datasets.grasp_scenes`, scene
indices no data set used; by default objects of the unknown split, which no network trained
on), each target in turn gets, from every network, the grasp the cascade would execute if SS-Net
masked it perfectly: the ground-truth mask, Algorithm 1 on the robust (D435i) depth, the network's
maps in its own view (the workspace view, or the square around the target for a per-object-view
network), the best peak inside the mask (`CascadeConfig().decode`), and the pose of
`ssargsim.planning.pose` on the robust depth: top-down (4-DoF) and normal-aligned (the paper's
7-DoF, clamped at `PoseConfig.max_tilt`). GR-ConvNet sees the whole workspace view (its own use)
and is held to the target's mask here. A random labelled rectangle (`labels`, top-down, the
label recipe) is the reference. Each grasp runs on a copy of the settled scene, restored after
each trial; the object a grasp is aimed at is resolved as the harness does (`resolve_target`).
With `--verify`, also each network's grasp checked as the `ss-argnet-verified` variant checks it;
with `--centroid-prior S`, also each network's best grasp under the centroid prior
(`DecodeConfig.centroid_prior`, rows `<network>+prior`, the same forward pass); with
`--grconvnet-input target`, GR-ConvNet gets Algorithm 1's single-target map like the others (the
input its Jacquard-style training data holds) instead of the whole view.
Reported: success among executed trials (unreachable ones aside) with Wilson 95 % intervals,
by network, pose and arrangement, and the outcomes.

    MUJOCO_GL=egl OMP_NUM_THREADS=1 python benchmarks/grasp_trials.py --objects unknown --scenes 40 \
        --out benchmarks/results/grasp_trials
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import torch

from ssargsim import seeding
from ssargsim.bench.episode import resolve_target
from ssargsim.bench.metrics import wilson_interval
from ssargsim.control.executor import Executor
from ssargsim.datasets.grasp_dataset import object_parts
from ssargsim.datasets.grasp_scenes import GraspSceneConfig, grasp_scene, scene_samples
from ssargsim.datasets.pool import load_objects
from ssargsim.errors import GeometryError
from ssargsim.outcomes import Outcome
from ssargsim.perception.grasping.decoding import GraspPeaks, decode_grasps
from ssargsim.perception.grasping.weights import GraspNetwork, load_grasp_network, resolve_weights
from ssargsim.planning.config import CascadeConfig, PoseConfig, VerifyConfig
from ssargsim.planning.pose import Fingers, grasp_pose
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.planning.ssargnet.verification import verify_in_view
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.planning.ssargnet.view import object_view
from ssargsim.provenance import git_commit
from ssargsim.seeding import Stream
from ssargsim.sim.camera import Capture

FIRST_SCENE = 2_000_000
"""Scene indices from here on: beyond any data set's and the label validation's."""
POSES = {"top-down": PoseConfig(align_normal=False), "7-dof": PoseConfig()}


Peak = tuple[np.ndarray, float, float] | None
"""A grasp in the frame: centre (frame px), angle (rad), opening (frame px); None: no grasp."""


def network_peaks(network: GraspNetwork, capture: Capture, view: SquareView, mask: np.ndarray,
                  verify: VerifyConfig | None = None, centroid_prior: float | None = None,
                  grconvnet_scene: bool = True) -> tuple[Peak, Peak, Peak]:
    """The network's best grasp inside `mask` (frame bool), fed as the cascade feeds it; (with
    `verify`, else None) the best grasp once checked as the verified variant checks it
    (`ssargsim.planning.ssargnet.verification`); and (with `centroid_prior`, else None) the best
    grasp under the centroid prior; all from one forward pass. GR-ConvNet sees the whole view
    unless `grconvnet_scene` is False."""
    decode = CascadeConfig().decode
    depth = capture.depth
    if network.name == "grconvnet" and grconvnet_scene:  # the whole scene, as GR-ConvNet is used
        single = view.crop(depth)
    else:
        if network.view == "object":
            view = object_view(mask, depth, capture.K, network.object_view_m, network.size)
        single = view.crop(separate_target(mask & (depth > 0), depth))  # Algorithm 1
    maps = network.maps(single, view.crop(mask))
    peaks = decode_grasps(maps, decode, mask=view.crop(mask))

    def first(found: GraspPeaks) -> Peak:
        if not len(found.rows):
            return None
        centre = view.to_frame(np.array([[found.cols[0], found.rows[0]]], dtype=float))[0]
        return centre, float(found.angles[0]), float(found.widths[0]) * view.scale

    prior = None if centroid_prior is None else first(
        decode_grasps(maps, replace(decode, centroid_prior=centroid_prior), mask=view.crop(mask)))
    if verify is None:
        return first(peaks), None, prior
    checked = verify_in_view(peaks, maps.quality[0, 0].numpy(), mask, depth, capture.K, view, decode.max_grasps, verify)
    return first(peaks), first(checked.peaks), prior


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", choices=("pool", "unknown"), default="unknown")
    parser.add_argument("--scenes", type=int, default=40)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--network", action="append", default=None,
                        help="a shipped name or a weights path (repeatable; default: every shipped grasp network)")
    parser.add_argument("--verify", action="store_true",
                        help="also each network's grasp checked against the target's feasible antipodal grasps")
    parser.add_argument("--centroid-prior", type=float, default=None, metavar="S",
                        help="also each network's best grasp under the centroid prior (sigma S RMS radii; "
                             "rows <network>+prior)")
    parser.add_argument("--grconvnet-input", choices=("scene", "target"), default="scene",
                        help="GR-ConvNet's input: the whole view (its own use) or Algorithm 1's single-target map")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    torch.set_num_threads(1)
    args.out.mkdir(parents=True, exist_ok=True)
    names_or_paths = args.network or ["argnet", "baseline", "grconvnet", "argnet_object"]
    networks = {name: load_grasp_network(resolve_weights(name)) for name in names_or_paths}
    library, procedural = load_objects(args.objects, args.seed, 40)
    parts = object_parts(library, args.objects, args.seed, 0.15, procedural)
    names = sorted(set().union(*parts.values()))
    config = GraspSceneConfig()
    trials_path = args.out / "trials.jsonl"
    trials = [json.loads(line) for line in trials_path.read_text().splitlines()] if trials_path.exists() else []
    done = {t["scene"] for t in trials}  # resumes: a scene is written whole or not at all
    start = time.perf_counter()
    for scene in range(FIRST_SCENE, FIRST_SCENE + args.scenes):
        if scene in done:
            continue
        built = grasp_scene(library, names, scene, args.seed, config)
        scene_trials = []
        if built is not None:
            executor = Executor(built.cell)
            fingers = Fingers(executor.gripper.tip_depth_for_width, executor.config.width_margin)
            m, d = built.cell.model, built.cell.data
            saved = mujoco.MjData(m)
            mujoco.mj_copyData(saved, m, d)
            rng = seeding.rng(Stream.GRASP_DATA, args.seed, scene, 11)
            capture, view = built.capture, built.view
            remaining = range(1, len(built.cell.objects) + 1)
            for sample in scene_samples(library, names, scene, args.seed, config, built=built):
                mask = capture.segmentation == sample.object_id
                candidates: list[tuple[str, str, tuple | None]] = []
                if len(sample.grasps):
                    k = int(rng.integers(len(sample.grasps)))
                    label = (view.to_frame(sample.grasps.centers[k : k + 1])[0], float(sample.grasps.angles[k]),
                             float(sample.grasps.openings[k]) * view.scale)
                    candidates.append(("labels", "top-down", label))
                for name, network in networks.items():
                    peak, checked, prior = network_peaks(network, capture, view, mask,
                                                         VerifyConfig() if args.verify else None, args.centroid_prior,
                                                         args.grconvnet_input == "scene")
                    candidates += [(name, pose, peak) for pose in POSES]
                    if args.verify:
                        candidates += [(f"{name}+verified", pose, checked) for pose in POSES]
                    if args.centroid_prior is not None:
                        candidates += [(f"{name}+prior", pose, prior) for pose in POSES]
                for name, pose, peak in candidates:
                    trial = {"scene": scene, "object": sample.name, "arrangement": sample.arrangement,
                             "network": name, "pose": pose}
                    if peak is None:
                        trial["outcome"] = "no_grasp"
                    else:
                        try:
                            grasp = grasp_pose(*peak, capture.depth, capture.K, capture.T_base_camera, POSES[pose],
                                               fingers=fingers, target_mask=mask)
                        except GeometryError:
                            trial["outcome"] = "no_grasp"
                        else:
                            target = resolve_target(grasp, capture, remaining)
                            trial["outcome"] = Outcome(executor.execute(grasp, target).outcome).value
                            trial["on_target"] = target == sample.object_id
                            trial["width_m"] = grasp.width
                            mujoco.mj_copyData(d, m, saved)
                    scene_trials.append(trial)
        scene_trials = scene_trials or [{"scene": scene, "network": None}]  # an empty scene is still done
        with trials_path.open("a") as log:
            log.write("".join(json.dumps(t) + "\n" for t in scene_trials))
        trials += scene_trials
        print(f"scene {scene - FIRST_SCENE + 1}/{args.scenes}  {time.perf_counter() - start:.0f} s", flush=True)
    write_summary(args, [t for t in trials if t.get("network")], time.perf_counter() - start)


def write_summary(args: argparse.Namespace, trials: list[dict], wall_s: float) -> None:
    """summary.json and summary.md: success per network, pose and arrangement."""
    rows, summary = [], {}
    keys = sorted({(t["network"], t["pose"]) for t in trials}, key=lambda k: (k[0] != "labels", k))
    for network, pose in keys:
        for arrangement in ("all", "adjacent", "stacked"):
            chosen = [t for t in trials if (t["network"], t["pose"]) == (network, pose)
                      and arrangement in ("all", t["arrangement"])]
            executed = [t for t in chosen if t["outcome"] not in (Outcome.UNREACHABLE.value, "no_grasp")]
            wins = sum(t["outcome"] == Outcome.SUCCESS.value for t in executed)
            low, high = wilson_interval(wins, len(executed)) if executed else (math.nan, math.nan)
            rate = wins / len(executed) if executed else math.nan
            outcomes = dict(Counter(t["outcome"] for t in chosen))
            summary[f"{network}/{pose}/{arrangement}"] = {
                "targets": len(chosen), "executed": len(executed), "successes": wins, "success_rate": rate,
                "wilson_95": [low, high], "outcomes": outcomes}
            rows.append(f"| {network} | {pose} | {arrangement} | {len(chosen)} | {len(executed)} | {100 * rate:.1f} % "
                        f"[{100 * low:.1f}, {100 * high:.1f}] | {', '.join(f'{k} {v}' for k, v in sorted(outcomes.items()))} |")
    record = {"objects": args.objects, "scenes": args.scenes, "seed": args.seed, "first_scene": FIRST_SCENE,
              "networks": args.network, "centroid_prior": args.centroid_prior,
              "grconvnet_input": args.grconvnet_input, "commit": git_commit(), "wall_s": wall_s, "summary": summary}
    (args.out / "summary.json").write_text(json.dumps(record, indent=1))
    table = "\n".join(["| network | pose | arrangement | targets | executed | success (Wilson 95 %) | outcomes |",
                       "|---|---|---|---:|---:|---|---|", *rows])
    command = (f"MUJOCO_GL=egl OMP_NUM_THREADS=1 python benchmarks/grasp_trials.py --objects {args.objects} "
               f"--scenes {args.scenes} --seed {args.seed}"
               + "".join(f" --network {n}" for n in args.network or []) + " --verify" * args.verify
               + (f" --centroid-prior {args.centroid_prior:g}" if args.centroid_prior is not None else "")
               + (f" --grconvnet-input {args.grconvnet_input}" if args.grconvnet_input != "scene" else "")
               + f" --out {args.out}")
    (args.out / "summary.md").write_text(
        f"# Each network's best grasp per target, executed ({args.objects} objects, {args.scenes} scenes, seed "
        f"{args.seed})\n\nCommand: `{command}`; commit {record['commit']['commit'][:12]}"
        f"{' (dirty)' if record['commit']['dirty'] else ''}; {wall_s:.0f} s in the last piece. Ground-truth masks, "
        f"robust depth; success among executed trials (unreachable and no-grasp aside).\n\n{table}\n")
    print(table)


if __name__ == "__main__":
    main()
