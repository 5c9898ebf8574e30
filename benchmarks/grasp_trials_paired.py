"""Table I by execution compared network against network, target by target (McNemar).

Reads the trials of one or more `benchmarks/grasp_trials.py` runs on the same scenes (`--trials
DIR`, repeatable: runs split by network share the scenes and their labelled reference) and, per
pose, compares every two rows (networks, their `+prior` and `+verified` forms, `labels`) on the
targets both executed (unreachable and no-grasp aside): both success rates, the difference in
points, the targets only each one held, and the exact two-sided McNemar p-value
(`table1_paired.paired`). Writes paired.md and paired.json to --out.

    python benchmarks/grasp_trials_paired.py --trials benchmarks/results/grasp_trials_tools5k/argnet \
        --trials benchmarks/results/grasp_trials_tools5k/grconvnet --out benchmarks/results/grasp_trials_tools5k
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from table1_paired import paired  # noqa: E402

NOT_EXECUTED = ("unreachable", "no_grasp")


def executed_trials(folders: list[Path]) -> dict[tuple[str, str], dict[str, bool]]:
    """(network, pose) -> {"<scene>/<object>": held} over the executed trials of the runs in
    `folders`; a row found in two runs must agree trial for trial (the same scenes)."""
    rows: dict[tuple[str, str], dict[str, bool]] = {}
    for folder in folders:
        found: dict[tuple[str, str], dict[str, bool]] = {}
        for line in (folder / "trials.jsonl").read_text().splitlines():
            trial = json.loads(line)
            if not trial.get("network") or trial["outcome"] in NOT_EXECUTED:
                continue
            found.setdefault((trial["network"], trial["pose"]), {})[f"{trial['scene']}/{trial['object']}"] = (
                trial["outcome"] == "success")
        for key, held in found.items():
            if key in rows and rows[key] != held:
                raise ValueError(f"{folder}: row {key[0]} ({key[1]}) differs from the same row of an earlier run; "
                                 "give runs of the same scenes and seed")
            rows[key] = held
    return rows


def compare(rows: dict[tuple[str, str], dict[str, bool]]) -> list[dict]:
    """Every two rows of one pose, on the targets both executed."""
    out = []
    for (a, pose_a), (b, pose_b) in itertools.combinations(sorted(rows), 2):
        if pose_a != pose_b:
            continue
        common = rows[a, pose_a].keys() & rows[b, pose_b].keys()
        records = [[{"name": k, "correct": rows[n, pose_a][k]} for k in sorted(common)] for n in (a, b)]
        out.append({"pose": pose_a, "a": a, "b": b, **paired(*records)})
    return out


def markdown(results: list[dict], sources: list[str]) -> str:
    head = (f"# Paired success by execution, target by target ({', '.join(sources)})\n\n"
            "Targets: those both rows executed. Only A / only B: the targets one row held and the other\n"
            "did not; p: exact two-sided McNemar test on those targets.\n\n"
            "| pose | A | B | targets | A % | B % | A − B (points) | only A | only B | p |\n"
            "|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {r['pose']} | {r['a']} | {r['b']} | {r['images']} | {100 * r['accuracy_a']:.1f} | "
             f"{100 * r['accuracy_b']:.1f} | {r['difference_points']:+.1f} | {r['only_a']} | {r['only_b']} | "
             f"{r['p_value']:.3f} |" for r in results]
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", action="append", type=Path, required=True,
                        help="a folder of benchmarks/grasp_trials.py holding trials.jsonl (repeatable)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    results = compare(executed_trials(args.trials))
    sources = [str(folder) for folder in args.trials]
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "paired.md").write_text(markdown(results, sources))
    (args.out / "paired.json").write_text(json.dumps({"sources": sources, "rows": results}, indent=1))
    print(markdown(results, sources))


if __name__ == "__main__":
    main()
