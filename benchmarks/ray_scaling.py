"""Throughput of the Ray executor for 1 and 2 workers here, and the projected wall time of the
paper-protocol Table IV sweep on N nodes.

Runs the same rounds (`--rounds` of `--group` at its smallest count, `--planner`) with
`--executor ray` on a local instance of 1 and then 2 CPUs, each into a fresh folder, and prints
wall time, rounds per minute, the speed-up and the attempts of both runs compared (they must be
identical). The projection: Table IV's paper protocol is len(TABLE4_PLANNERS) planners x
len(TABLE4_GROUPS) groups x 9 rounds; its time on N nodes of C CPUs is rounds x the measured
per-round cost / (N x C x the measured 2-worker efficiency). The per-round cost is the
planner's on this group at this count, so the projection is as good as that stand-in. Run it on
an idle machine.

    MUJOCO_GL=egl python benchmarks/ray_scaling.py [--planner ss-argnet] [--group similar-stacked]
        [--rounds 4] [--nodes 1 2 4 8] [--cpus-per-node 2] --out DIR
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace
from pathlib import Path

from ssargsim.bench.harness import RunFolder, run_benchmark
from ssargsim.bench.tables import TABLE4_GROUPS, TABLE4_PLANNERS, groups, profile
from ssargsim.parallel import import_ray


def _attempts(folder: Path) -> list[tuple]:
    return sorted((a.scenario, a.round, a.attempt, a.outcome.value, json.dumps(a.grasp)) for a in RunFolder(folder).attempts())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", default="ss-argnet")
    parser.add_argument("--group", default="similar-stacked")
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--nodes", type=int, nargs="+", default=[1, 2, 4, 8])
    parser.add_argument("--cpus-per-node", type=int, default=2)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    ray = import_ray()
    scenario = groups([args.group], profile("quick"))[0]
    scenario = replace(scenario, rounds=args.rounds)
    timings = {}
    for workers in (1, 2):
        out = args.out / f"workers{workers}"
        if out.exists():
            raise SystemExit(f"{out} exists; give a fresh --out (a resumed run would not be timed)")
        start = time.perf_counter()
        run_benchmark([scenario], args.planner, out, workers=workers, executor="ray", progress=False)
        timings[workers] = time.perf_counter() - start
        ray.shutdown()
    same = _attempts(args.out / "workers1") == _attempts(args.out / "workers2")
    per_round = timings[1] / args.rounds
    efficiency = timings[1] / (2 * timings[2])
    sweep_rounds = len(TABLE4_PLANNERS) * len(TABLE4_GROUPS) * 9
    lines = [f"# Ray executor: {args.planner}, {args.rounds} rounds of {args.group} ({scenario.counts[0]} objects)", "",
             "| workers | wall (s) | rounds / min | speed-up |", "|---:|---:|---:|---:|"]
    for workers, seconds in timings.items():
        lines.append(f"| {workers} | {seconds:.1f} | {60 * args.rounds / seconds:.2f} | {timings[1] / seconds:.2f} |")
    lines += ["", f"Attempts identical for 1 and 2 workers: {same}. Per-round cost {per_round:.1f} s; "
              f"2-worker efficiency {100 * efficiency:.0f} %.", "",
              f"Projected paper-protocol Table IV sweep ({sweep_rounds} rounds: {len(TABLE4_PLANNERS)} planners x "
              f"{len(TABLE4_GROUPS)} groups x 9), {args.cpus_per_node} CPUs per node:", "",
              "| nodes | projected wall (min) |", "|---:|---:|"]
    for nodes in args.nodes:
        lines.append(f"| {nodes} | {sweep_rounds * per_round / (nodes * args.cpus_per_node * efficiency) / 60:.1f} |")
    text = "\n".join(lines) + "\n"
    (args.out / "ray_scaling.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
