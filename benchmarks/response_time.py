"""The cascade's response time (the paper's measure: captured frames to the 7-DoF grasp the executor
tries first; the cascade computes further candidates only when they are drawn), stage by stage,
on the first frame of seeded Table III scenes, for cascade planners, torch thread counts, cycle
settings and inference precisions (float32, bfloat16: `ssargsim.perception.precision`).

Each scene is built and captured once; every variant plans on the same observations, taking turns
scene by scene (so a busy spell of the machine hits them alike), `--repeats` times each. Prints
and writes (`--out`: response_time.md, response_time.json) the median and p95 of the response and
the median of each stage (seconds). Run it on an idle machine: the benches run one torch thread
per worker, this measures what a cycle costs on the whole CPU.

    MUJOCO_GL=egl python benchmarks/response_time.py --rounds 2 --seed-offset 1 --out benchmarks/results/response_time
    MUJOCO_GL=egl python benchmarks/response_time.py --planner ss-argnet --planner ss-argnet-plus --max-grasps 3
    MUJOCO_GL=egl python benchmarks/response_time.py --max-grasps 3 --precision float32 bfloat16
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from ssargsim import seeding
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.harness import make_observation, planner_context
from ssargsim.bench.tables import TABLE3_GROUPS, groups, profile
from ssargsim.perception.precision import PRECISIONS
from ssargsim.planning.observation import Observation
from ssargsim.planning.registry import planner_factory
from ssargsim.planning.ssargnet.planner import CascadePlanner
from ssargsim.provenance import provenance
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenes import build_cell, generate_scene

STAGES = ("segmentation", "strategy", "separation", "grasp", "pose", "response")


def observations(rounds: int, seed_offset: int, library: ObjectLibrary, config: HarnessConfig) -> list[tuple[str, Observation]]:
    """The first captured frame of rounds 0..rounds-1 of every Table III group (paper profile)."""
    found = []
    for scenario in groups(TABLE3_GROUPS, profile("paper"), seed_offset):
        for round_index in range(min(rounds, scenario.rounds)):
            scene = generate_scene(scenario, round_index, library)
            cell = build_cell(scene, library, config.cell)
            rig = CameraRig(cell.model, cell.camera_id, config.cell.camera, cell.geom_object_id)
            capture = rig.capture(cell.data, seeding.rng(Stream.CAPTURE, scenario.seed, round_index, 0))
            rig.close()
            ids = set(range(1, len(scene.objects) + 1))
            found.append((f"{scenario.name}/{round_index}", make_observation(capture, cell, ids, frozenset())))
    return found


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=2, help="rounds per group (scenes)")
    parser.add_argument("--seed-offset", type=int, default=1)
    parser.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--planner", action="append", help="cascade planner(s) (repeatable; default ss-argnet)")
    parser.add_argument("--max-grasps", type=int, nargs="+", default=[8, 3])
    parser.add_argument("--precision", nargs="+", choices=PRECISIONS, default=["float32"])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    config = HarnessConfig()
    frames = observations(args.rounds, args.seed_offset, ObjectLibrary.load(), config)
    planners: dict[tuple[str, str, int], CascadePlanner] = {}
    for name in args.planner or ["ss-argnet"]:
        factory = planner_factory(name)
        if not (isinstance(factory, type) and issubclass(factory, CascadePlanner)):
            parser.error(f"--planner {name}: not a cascade planner (its response is not staged)")
        base = factory(planner_context(config)).config
        for precision in args.precision:
            context = planner_context(replace(config, precision=precision))
            for m in args.max_grasps:
                planners[(name, precision, m)] = factory(context, config=replace(base, max_grasps=m))
    times: dict[tuple[str, str, int, int], list[dict[str, float]]] = {
        (name, precision, t, m): [] for name, precision, m in planners for t in args.threads}
    for threads in args.threads:
        torch.set_num_threads(threads)
        for turn in range(args.repeats + 1):  # the first turn warms up
            for _, observation in frames:
                for (name, precision, m), planner in planners.items():
                    first = next(iter(planner.plan(observation)), None)  # the grasp the executor tries first
                    if first is not None and turn > 0:
                        times[(name, precision, threads, m)].append(first.info["timing"])
    rows = []
    for (name, precision, threads, m), timings in times.items():
        row = {"planner": name, "precision": precision, "threads": threads, "max_grasps": m, "cycles": len(timings)}
        for stage in STAGES:
            row[f"{stage}_median_s"] = float(np.median([t[stage] for t in timings]))
        row["response_p95_s"] = float(np.percentile([t["response"] for t in timings], 95))
        rows.append(row)
    header = (f"Response time of cascade planners (seconds), first frames of {len(frames)} Table III scenes (paper profile, "
              f"seed offset {args.seed_offset}, {args.rounds} rounds per group), {args.repeats} cycles each, "
              f"torch {torch.__version__}.\n\n| planner | precision | threads | max grasps | cycles | " + " | ".join(STAGES[:-1])
              + " | response median | response p95 |\n" + "|---" * (len(STAGES) + 6) + "|\n")
    lines = [f"| `{r['planner']}` | {r['precision']} | {r['threads']} | {r['max_grasps']} | {r['cycles']} | "
             + " | ".join(f"{r[f'{s}_median_s']:.3f}" for s in STAGES[:-1])
             + f" | {r['response_median_s']:.3f} | {r['response_p95_s']:.3f} |" for r in rows]
    report = header + "\n".join(lines) + "\n"
    print(report)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "response_time.md").write_text(report)
        (args.out / "response_time.json").write_text(json.dumps({"args": {k: str(v) for k, v in vars(args).items()},
                                                                 "provenance": provenance(), "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
