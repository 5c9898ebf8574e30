"""Validation of the antipodal grasp labels by simulated grasp trials with the cell's own robot.

The grasp data (`ssargsim data grasps`) is labelled by geometry (`ssargsim.perception.grasping.antipodal`).
This script checks those labels the way Jacquard's were made: by trying them. For scenes drawn
exactly as the data set draws them (same recipe, scene indices the data set never used), it
takes up to `--per-sample` labelled rectangles per target and as many random unlabelled ones
(a centre on the target's mask, a random angle and a labelled opening, overlapping no label by
the Jacquard criterion) and executes each one with the benchmark's executor (UR5e + 2F-85,
mink IK: approach, close, lift, carry to the bin) on a copy of the scene, restored after each
trial. The image grasp becomes a top-down 7-DoF grasp through `ssargsim.planning.pose` on the
noise-free depth. Reported: the success rate of labelled and of unlabelled rectangles among
the executed trials (unreachable ones aside), with Wilson 95 % intervals, by arrangement.

    MUJOCO_GL=egl python benchmarks/label_validation.py --objects pool --scenes 40 \
        --out benchmarks/results/label_validation
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from pathlib import Path

import mujoco
import numpy as np

from ssargsim import seeding
from ssargsim.bench.metrics import wilson_interval
from ssargsim.control.executor import Executor
from ssargsim.datasets.grasp_dataset import object_parts
from ssargsim.datasets.grasp_scenes import GraspSceneConfig, grasp_scene, scene_samples
from ssargsim.datasets.pool import load_objects
from ssargsim.outcomes import Outcome
from ssargsim.perception.grasping.metrics import JacquardCriterion, correct_predictions
from ssargsim.perception.structures import GraspRectangles
from ssargsim.planning.config import PoseConfig
from ssargsim.planning.pose import Fingers, grasp_pose
from ssargsim.provenance import git_commit
from ssargsim.seeding import Stream

FIRST_SCENE = 1_000_000
"""Scene indices from here on: far beyond any data set's, so no trial scene is a training scene."""


def random_rectangles(mask: np.ndarray, labels: GraspRectangles, count: int, rng: np.random.Generator) -> GraspRectangles:
    """Up to `count` rectangles centred on the mask that match no label (Jacquard criterion)."""
    v, u = np.nonzero(mask)
    found: list[tuple[np.ndarray, float, float, float]] = []
    for _ in range(50 * count):
        if len(found) == count:
            break
        k = int(rng.integers(len(u)))
        i = int(rng.integers(len(labels)))
        candidate = GraspRectangles(np.array([[u[k], v[k]]], float), np.array([rng.uniform(-np.pi / 2, np.pi / 2)]),
                                    labels.openings[i : i + 1], labels.jaw_sizes[i : i + 1])
        if not correct_predictions(candidate, labels, JacquardCriterion())[0]:
            found.append((candidate.centers[0], float(candidate.angles[0]), float(candidate.openings[0]),
                          float(candidate.jaw_sizes[0])))
    if not found:
        return GraspRectangles(np.zeros((0, 2)), np.zeros(0), np.zeros(0), np.zeros(0))
    centres, angles, openings, jaws = zip(*found)
    return GraspRectangles(np.array(centres), np.array(angles), np.array(openings), np.array(jaws))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--objects", choices=("pool", "unknown"), default="pool")
    parser.add_argument("--scenes", type=int, default=40)
    parser.add_argument("--per-sample", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    library, procedural = load_objects(args.objects, args.seed, 40)
    parts = object_parts(library, args.objects, args.seed, 0.15, procedural)
    names = sorted(set().union(*parts.values()))
    config, pose = GraspSceneConfig(), PoseConfig(align_normal=False)
    trials_path = args.out / "trials.jsonl"
    trials_path.unlink(missing_ok=True)
    start = time.perf_counter()
    with trials_path.open("w") as log:
        for scene in range(FIRST_SCENE, FIRST_SCENE + args.scenes):
            built = grasp_scene(library, names, scene, args.seed, config)
            if built is None:
                continue
            executor = Executor(built.cell)
            m, d = built.cell.model, built.cell.data
            saved = mujoco.MjData(m)
            mujoco.mj_copyData(saved, m, d)
            rng = seeding.rng(Stream.GRASP_DATA, args.seed, scene, 7)
            capture, view = built.capture, built.view
            for sample in scene_samples(library, names, scene, args.seed, config, built=built):
                if len(sample.grasps) == 0:
                    continue
                pick = rng.choice(len(sample.grasps), size=min(args.per_sample, len(sample.grasps)), replace=False)
                labelled = GraspRectangles(*(a[pick] for a in (sample.grasps.centers, sample.grasps.angles,
                                                               sample.grasps.openings, sample.grasps.jaw_sizes)))
                unlabelled = random_rectangles(sample.mask, sample.grasps, args.per_sample, rng)
                for kind, rectangles in (("labelled", labelled), ("unlabelled", unlabelled)):
                    for centre, angle, opening in zip(rectangles.centers, rectangles.angles, rectangles.openings):
                        frame_centre = view.to_frame(centre[None])[0]
                        width = opening * view.scale
                        grasp = grasp_pose(frame_centre, float(angle), float(width), capture.depth_true, capture.K,
                                           capture.T_base_camera, pose,
                                           fingers=Fingers(executor.gripper.tip_depth_for_width,
                                                           executor.config.width_margin))
                        outcome = executor.execute(grasp, sample.object_id).outcome
                        mujoco.mj_copyData(d, m, saved)
                        trial = {"scene": scene, "object": sample.name, "arrangement": sample.arrangement,
                                 "kind": kind, "outcome": Outcome(outcome).value, "width_m": grasp.width}
                        log.write(json.dumps(trial) + "\n")
                        log.flush()
            print(f"scene {scene - FIRST_SCENE + 1}/{args.scenes}  {time.perf_counter() - start:.0f} s", flush=True)
    trials = [json.loads(line) for line in trials_path.read_text().splitlines()]
    rows, summary = [], {}
    for arrangement in ("all", "adjacent", "stacked"):
        for kind in ("labelled", "unlabelled"):
            chosen = [t for t in trials if t["kind"] == kind and arrangement in ("all", t["arrangement"])]
            executed = [t for t in chosen if t["outcome"] != Outcome.UNREACHABLE.value]
            wins = sum(t["outcome"] == Outcome.SUCCESS.value for t in executed)
            low, high = wilson_interval(wins, len(executed)) if executed else (math.nan, math.nan)
            rate = wins / len(executed) if executed else math.nan
            outcomes = dict(Counter(t["outcome"] for t in chosen))
            summary[f"{arrangement}/{kind}"] = {"trials": len(chosen), "executed": len(executed), "successes": wins,
                                                "success_rate": rate, "wilson_95": [low, high], "outcomes": outcomes}
            rows.append(f"| {arrangement} | {kind} | {len(chosen)} | {len(executed)} | {100 * rate:.1f} % "
                        f"[{100 * low:.1f}, {100 * high:.1f}] | {', '.join(f'{k} {v}' for k, v in sorted(outcomes.items()))} |")
    record = {"objects": args.objects, "scenes": args.scenes, "per_sample": args.per_sample, "seed": args.seed,
              "first_scene": FIRST_SCENE, "pose": "top-down (PoseConfig(align_normal=False)) on the true depth",
              "commit": git_commit(), "wall_s": time.perf_counter() - start, "summary": summary}
    (args.out / "summary.json").write_text(json.dumps(record, indent=1))
    table = "\n".join(["| arrangement | rectangles | trials | executed | success (Wilson 95 %) | outcomes |",
                       "|---|---|---:|---:|---|---|", *rows])
    (args.out / "summary.md").write_text(
        f"# Antipodal labels against simulated grasp trials ({args.objects}, {args.scenes} scenes, seed {args.seed})\n\n"
        f"Command: `MUJOCO_GL=egl python benchmarks/label_validation.py --objects {args.objects} --scenes {args.scenes} "
        f"--per-sample {args.per_sample} --seed {args.seed} --out {args.out}`; commit {record['commit']['commit'][:12]}"
        f"{' (dirty)' if record['commit']['dirty'] else ''}, {record['wall_s']:.0f} s.\n\n{table}\n")
    print(table)


if __name__ == "__main__":
    main()
