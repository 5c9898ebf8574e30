"""How a run's missed grasps met their target: pinched and dropped, came down on it, grazed it, or
closed on nothing (`ssargsim.bench.metrics.missed_grip`, from the grip the executor records).

For each run folder (`runs/<planner>` of a bench, or the --out of `ssargsim run`) written since the
grip was recorded: the misses of each kind, their share, and the median TCP height above the table
(m, base frame z), predicted width and pads' gap at the end of the close; then the objects missed
most often, by kind. Writes missed_grip.md, missed_grip.json and missed_grip.png (how every
attempt ended, the misses by kind) to --out.

    python benchmarks/missed_grip.py --run ss-argnet=benchmarks/results/table3_paper_portable_grip/runs/ss-argnet \
        --out benchmarks/results/table3_paper_portable_grip
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np

from ssargsim.bench.figures import ending_bars
from ssargsim.bench.metrics import MISSED_GRIP_KINDS, missed_grip_kind
from ssargsim.bench.records import AttemptRecord
from ssargsim.outcomes import Outcome

sys.path.insert(0, str(Path(__file__).parent))
from named_runs import add_run_argument, attempt_lines  # noqa: E402


def grip_split(attempts: list[AttemptRecord], top: int = 8) -> dict:
    """The misses of one run by kind, their medians, and the `top` objects missed most often."""
    misses = [a for a in attempts if a.outcome is Outcome.MISSED and a.fingers_pinching is not None]
    by_kind: dict[str, list[AttemptRecord]] = {kind: [] for kind in MISSED_GRIP_KINDS}
    for record in misses:
        by_kind[missed_grip_kind(record)].append(record)
    kinds = {}
    for kind, records in by_kind.items():
        kinds[kind] = {
            "misses": len(records),
            "share": len(records) / len(misses) if misses else None,
            "median_tcp_height_m": _median([r.grasp["position"][2] for r in records if r.grasp]),
            "median_width_m": _median([r.grasp["width"] for r in records if r.grasp]),
            "median_closed_gap_m": _median([r.closed_gap_m for r in records]),
        }
    objects: dict[str, Counter] = defaultdict(Counter)
    for record in misses:
        objects[record.target_name or "(no object)"][missed_grip_kind(record)] += 1
    worst = sorted(objects, key=lambda name: (-sum(objects[name].values()), name))[:top]
    endings = Counter({"success": 0, "slipped": 0})
    for record in attempts:
        missed = record.outcome is Outcome.MISSED and record.fingers_pinching is not None
        endings["missed: " + missed_grip_kind(record) if missed else record.outcome.value] += 1
    return {"attempts": len(attempts), "misses": len(misses), "kinds": kinds,
            "objects": {name: dict(objects[name]) for name in worst}, "endings": dict(endings)}


def markdown(rows: dict[str, dict], sources: dict[str, str]) -> str:
    out = ["# How the missed grasps met their target (" + ", ".join(f"{k}: {v}" for k, v in sources.items()) + ")",
           "", "Kinds (`ssargsim.bench.metrics`): pinched and not lifted; came down on it (touched before the",
           "close, not pinched); grazed (a finger on it only at the end of the close); closed on nothing.",
           "Heights are the TCP's z above the table (m); gap: the pads' gap when the close ended.", "",
           "| run | kind | misses | share | median TCP height | median width | median gap |",
           "|---|---|---:|---:|---:|---:|---:|"]
    for name, row in rows.items():
        for kind, k in row["kinds"].items():
            share = "" if k["share"] is None else f"{100 * k['share']:.1f} %"
            out.append(f"| {name} | {kind} | {k['misses']} | {share} | {_mm(k['median_tcp_height_m'])} | "
                       f"{_mm(k['median_width_m'])} | {_mm(k['median_closed_gap_m'])} |")
    out += ["", "The objects missed most often, misses by kind:", "",
            "| run | object | " + " | ".join(MISSED_GRIP_KINDS) + " |", "|---|---|" + "---:|" * len(MISSED_GRIP_KINDS)]
    for name, row in rows.items():
        for obj, counts in row["objects"].items():
            out.append(f"| {name} | {obj} | " + " | ".join(str(counts.get(kind, 0)) for kind in MISSED_GRIP_KINDS) + " |")
    return "\n".join(out) + "\n"


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def _mm(value: float | None) -> str:
    return "" if value is None else f"{1000 * value:.1f} mm"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_argument(parser)
    parser.add_argument("--top", type=int, default=8, help="objects listed per run")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    sources, lines = attempt_lines(parser, args.run)
    rows = {}
    for name, run in lines.items():
        attempts = [AttemptRecord.from_json(line) for line in run]
        rows[name] = grip_split(attempts, args.top)
        if not rows[name]["misses"] and any(a.outcome is Outcome.MISSED for a in attempts):
            parser.error(f"{sources[name]} records no grip; rerun it (the executor records the grip since commit 0d3a509)")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "missed_grip.md").write_text(markdown(rows, sources))
    (args.out / "missed_grip.json").write_text(json.dumps({"sources": sources, "runs": rows}, indent=1))
    order = ["success", "slipped", *("missed: " + kind for kind in MISSED_GRIP_KINDS)]
    ending_bars({name: {kind: row["endings"].get(kind, 0) for kind in [*order, *sorted(set(row["endings"]) - set(order))]}
                 for name, row in rows.items()}, args.out / "missed_grip.png", "How the attempts ended")
    print(markdown(rows, sources))


if __name__ == "__main__":
    main()
