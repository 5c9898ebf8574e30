"""Table I's simulated test accuracy split by object: where the grasp networks fail.

Reads the per-image results `benchmarks/table1.py` keeps (`<evals>/<row>/<set>/per_image.jsonl`;
or those of `ssargsim eval argnet --out DIR`, given as `--eval ROW=DIR`), takes each sample's
object from its Jacquard-style name (`<index>_<object>`), and writes per_object.md and
per_object.json to --out: per object, the images, each model's top-1 Jacquard accuracy, the median
number of labelled rectangles and the median best IoU of ARG-Net's prediction (or the first
model's), worst objects first.

    python benchmarks/table1_per_object.py --evals benchmarks/results/table1/evals --set sim_test \
        --out benchmarks/results/table1
"""

from __future__ import annotations

import argparse
import json
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

_NAME = re.compile(r"^\d+_(?P<object>.+)$")


def object_of(sample_name: str) -> str:
    """The object of a sample named `<index>_<object>` (a path's last part)."""
    stem = Path(sample_name).name
    match = _NAME.match(stem)
    if match is None:
        raise ValueError(f"sample {sample_name!r}: expected a name `<index>_<object>` (ssargsim data grasps)")
    return match["object"]


def read_records(path: Path) -> list[dict]:
    """The records of one per_image.jsonl."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no per-image results; run benchmarks/table1.py or `ssargsim eval argnet`")
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def per_object(results: dict[str, list[dict]]) -> list[dict]:
    """Rows per object, worst mean accuracy over the models first. `results`: model -> records."""
    models = list(results)
    grouped: dict[str, dict[str, list[dict]]] = defaultdict(lambda: defaultdict(list))
    for model, records in results.items():
        for record in records:
            grouped[object_of(record["name"])][model].append(record)
    reference = "argnet" if "argnet" in models else models[0]
    rows = []
    for name, by_model in grouped.items():
        counts = {len(by_model[m]) for m in models}
        if len(counts) != 1:
            raise ValueError(f"object {name}: the models were scored on different images ({counts}); "
                             "give evaluations of the same test set")
        first = by_model[reference]
        rows.append({
            "object": name, "images": len(first),
            "accuracy": {m: float(np.mean([r["correct"] for r in by_model[m]])) for m in models},
            "labels_median": float(np.median([r["n_ground_truth"] for r in first])),
            "best_iou_median": float(np.median([r["best_iou"] or 0.0 for r in first])),
            "iou_model": reference,
        })
    rows.sort(key=lambda r: (np.mean(list(r["accuracy"].values())), -r["images"]))
    return rows


def markdown(rows: list[dict], models: list[str], source: str) -> str:
    head = (f"# Simulated test accuracy per object ({source})\n\n"
            "Top-1 Jacquard accuracy (IoU > 0.25, angle < 30°) per object, worst first. Labels: the median\n"
            "number of labelled rectangles per image; best IoU: the median, over the object's images, of\n"
            f"the best IoU of `{rows[0]['iou_model'] if rows else models[0]}`'s prediction with any label.\n\n"
            "| object | images | " + " | ".join(models) + " | labels (median) | best IoU (median) |\n"
            "|---|---:|" + "---:|" * len(models) + "---:|---:|\n")
    lines = [f"| {r['object']} | {r['images']} | " + " | ".join(f"{100 * r['accuracy'][m]:.0f} %" for m in models)
             + f" | {r['labels_median']:.0f} | {r['best_iou_median']:.2f} |" for r in rows]
    total = sum(r["images"] for r in rows)
    overall = " | ".join(f"{100 * sum(r['accuracy'][m] * r['images'] for r in rows) / total:.1f} %" for m in models)
    return head + "\n".join(lines) + f"\n| all | {total} | {overall} | | |\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--evals", type=Path, help="the evals folder of benchmarks/table1.py")
    parser.add_argument("--set", default="sim_test", help="which evaluation of each row (a folder name)")
    parser.add_argument("--models", nargs="+", default=["argnet", "baseline", "grconvnet"])
    parser.add_argument("--eval", action="append", default=[], metavar="ROW=DIR",
                        help="an evaluation folder of `ssargsim eval argnet` instead (repeatable)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    if args.eval:
        folders = dict(item.split("=", 1) for item in args.eval)
    elif args.evals is not None:
        folders = {m: args.evals / m / args.set for m in args.models}
    else:
        parser.error("give --evals or --eval ROW=DIR")
    results = {m: read_records(Path(d) / "per_image.jsonl") for m, d in folders.items()}
    rows = per_object(results)
    args.out.mkdir(parents=True, exist_ok=True)
    source = ", ".join(f"{m}: {d}" for m, d in folders.items())
    (args.out / "per_object.md").write_text(markdown(rows, list(results), source))
    (args.out / "per_object.json").write_text(json.dumps({"sources": {m: str(d) for m, d in folders.items()},
                                                          "rows": rows}, indent=1))
    print(markdown(rows, list(results), source))


if __name__ == "__main__":
    main()
