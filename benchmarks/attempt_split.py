"""Where a run's attempts go: the objects it holds in the end, and the ones it never holds.

C_R counts every attempt of a round (SG / (SG + FG)), and a round goes on until its attempt
budget runs out or the table is clear, so attempts a better grasp saves on one object can go to
another the planner never holds. For each run folder (`runs/<planner>` of a bench, or the --out of
`ssargsim run`), from its attempts.jsonl: the attempts, those aimed at no object, the objects
attempted (per scenario and round), the share held on the first attempt at them, the objects held
in the end, and the attempts spent on held and on never-held objects (with their means per
object). Writes attempt_split.md and attempt_split.json to --out.

    python benchmarks/attempt_split.py --run A=benchmarks/results/table4_paper_portable/runs/ss-argnet-oracle-masks \
        --run B=<another run on the same piles> --out <folder>
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from named_runs import add_run_argument, attempt_lines  # noqa: E402


def attempt_split(attempts: list[dict]) -> dict:
    """The split of one run's attempt records (the harness's attempts.jsonl, in order)."""
    outcomes: dict[tuple, list[str]] = defaultdict(list)
    aimed_at_nothing = 0
    for attempt in attempts:
        if attempt.get("target") is None:
            aimed_at_nothing += 1
            continue
        outcomes[attempt["scenario"], attempt["round"], attempt["target"]].append(attempt["outcome"])
    held = {key for key, seen in outcomes.items() if "success" in seen}
    on_held = sum(len(outcomes[key]) for key in held)
    on_never = sum(len(seen) for key, seen in outcomes.items() if key not in held)
    never = len(outcomes) - len(held)
    first = sum(seen[0] == "success" for seen in outcomes.values())
    return {"attempts": len(attempts), "aimed_at_nothing": aimed_at_nothing, "objects": len(outcomes),
            "first_attempt_success": first / len(outcomes) if outcomes else float("nan"),
            "held": len(held), "attempts_on_held": on_held,
            "attempts_per_held": on_held / len(held) if held else float("nan"),
            "never_held": never, "attempts_on_never_held": on_never,
            "attempts_per_never_held": on_never / never if never else float("nan")}


def markdown(rows: dict[str, dict], sources: dict[str, str]) -> str:
    head = ("# Where the attempts go (" + ", ".join(f"{k}: {v}" for k, v in sources.items()) + ")\n\n"
            "Objects: per scenario and round, those at least one attempt was aimed at (the harness's\n"
            "resolved target). First attempt: the share of them held on the first attempt at them.\n\n"
            "| run | attempts | aimed at no object | objects | first attempt | held | attempts on held (per object) "
            "| never held | attempts on never held (per object) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {name} | {r['attempts']} | {r['aimed_at_nothing']} | {r['objects']} | "
             f"{100 * r['first_attempt_success']:.1f} % | {r['held']} | {r['attempts_on_held']} "
             f"({r['attempts_per_held']:.2f}) | {r['never_held']} | {r['attempts_on_never_held']} "
             f"({r['attempts_per_never_held']:.2f}) |" for name, r in rows.items()]
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_run_argument(parser)
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    sources, lines = attempt_lines(parser, args.run)
    rows = {name: attempt_split([json.loads(line) for line in run]) for name, run in lines.items()}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "attempt_split.md").write_text(markdown(rows, sources))
    (args.out / "attempt_split.json").write_text(json.dumps({"sources": sources, "runs": rows}, indent=1))
    print(markdown(rows, sources))


if __name__ == "__main__":
    main()
