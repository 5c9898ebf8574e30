"""Table I's simulated test accuracy compared model against model, image by image (McNemar).

Two grasp networks scored on the same test set differ on the images one gets right and the other
wrong; the exact McNemar test asks whether those discordant images split evenly (a two-sided
binomial test at 1/2 on them). Reads the per-image results `benchmarks/table1.py` keeps, or those
of `ssargsim eval argnet --out DIR` (`--eval ROW=DIR`, repeatable), and writes paired.md and
paired.json to --out: per pair of rows, both accuracies, the difference in points, the images only
each one gets right, and the p-value.

    python benchmarks/table1_paired.py --eval argnet_ema=runs/eval_argnet_ema \
        --eval grconvnet_ema=runs/eval_grconvnet_ema --out benchmarks/results/table1_tools_ema
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from pathlib import Path

from scipy.stats import binomtest

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import read_records  # noqa: E402


def paired(a: list[dict], b: list[dict]) -> dict:
    """Paired comparison of two models' per-image records of one test set (matched by sample name)."""
    correct_a = {r["name"]: bool(r["correct"]) for r in a}
    correct_b = {r["name"]: bool(r["correct"]) for r in b}
    if correct_a.keys() != correct_b.keys():
        missing = sorted(correct_a.keys() ^ correct_b.keys())
        raise ValueError(f"the two evaluations hold different images ({len(missing)} not in both, e.g. "
                         f"{missing[0]!r}); give evaluations of the same test set")
    only_a = sum(correct_a[n] and not correct_b[n] for n in correct_a)
    only_b = sum(correct_b[n] and not correct_a[n] for n in correct_a)
    n = len(correct_a)
    discordant = only_a + only_b
    p_value = binomtest(only_a, discordant, 0.5).pvalue if discordant else 1.0
    accuracy_a, accuracy_b = sum(correct_a.values()) / n, sum(correct_b.values()) / n
    return {"images": n, "accuracy_a": accuracy_a, "accuracy_b": accuracy_b,
            "difference_points": 100.0 * (accuracy_a - accuracy_b),
            "only_a": only_a, "only_b": only_b, "p_value": float(p_value)}


def markdown(rows: list[dict], source: str) -> str:
    head = (f"# Paired accuracy on one test set ({source})\n\n"
            "Top-1 Jacquard accuracy (IoU > 0.25, angle < 30°). Only A / only B: the images one model\n"
            "gets right and the other wrong; p: exact two-sided McNemar test on those images.\n\n"
            "| A | B | images | A % | B % | A − B (points) | only A | only B | p |\n"
            "|---|---|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {r['a']} | {r['b']} | {r['images']} | {100 * r['accuracy_a']:.1f} | {100 * r['accuracy_b']:.1f} "
             f"| {r['difference_points']:+.1f} | {r['only_a']} | {r['only_b']} | {r['p_value']:.3f} |" for r in rows]
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--eval", action="append", required=True, metavar="ROW=DIR",
                        help="an evaluation folder holding per_image.jsonl (repeatable, at least two)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    folders = dict(item.split("=", 1) for item in args.eval)
    if len(folders) < 2:
        parser.error("give at least two --eval ROW=DIR")
    results = {row: read_records(Path(folder) / "per_image.jsonl") for row, folder in folders.items()}
    rows = [{"a": a, "b": b, **paired(results[a], results[b])} for a, b in itertools.combinations(results, 2)]
    source = ", ".join(f"{row}: {folder}" for row, folder in folders.items())
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "paired.md").write_text(markdown(rows, source))
    (args.out / "paired.json").write_text(json.dumps({"sources": folders, "rows": rows}, indent=1))
    print(markdown(rows, source))


if __name__ == "__main__":
    main()
