"""Where a grasp network's top grasp lies against the labels and the object, per object.

Table I's accuracy says how often the top grasp matches a label; this says where the others go.
Reads one evaluation's per-image results (`ssargsim eval argnet --out DIR`) and the labelled
samples it scored (`--data`, Jacquard's format with masks: `ssargsim data grasps`), and writes
misses.md and misses.json to --out: per object, worst accuracy first, the images and the accuracy;
for the wrong and the right predictions, the median distance in pixels of the original image from
the predicted centre to the nearest labelled centre; the median distance from the object mask's
centroid to the predicted centre and to the labels' centres; and the share of predicted centres
that lie on the mask.

    python benchmarks/table1_misses.py --eval benchmarks/results/table1_tools5k_ema/evals/argnet_tools5k_ema \
        --data data/grasps_unknown/test --out benchmarks/results/table1_tools5k_ema/misses
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from ssargsim.datasets.jacquard import load_jacquard_sample

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import object_of, read_records  # noqa: E402


def placement(record: dict, centres: np.ndarray, mask: np.ndarray) -> dict:
    """One image: the predicted centre (px, original image) against the labelled centres (N, 2)
    and the object mask (H, W bool)."""
    predicted = np.array([record["predicted"]["x"], record["predicted"]["y"]])
    rows, cols = np.nonzero(mask)
    centroid = np.array([cols.mean(), rows.mean()])
    u, v = np.clip(np.rint(predicted).astype(int), 0, np.array(mask.shape[::-1]) - 1)
    return {"correct": bool(record["correct"]),
            "to_label_px": float(np.min(np.linalg.norm(centres - predicted, axis=1))),
            "prediction_to_centroid_px": float(np.linalg.norm(predicted - centroid)),
            "labels_to_centroid_px": float(np.median(np.linalg.norm(centres - centroid, axis=1))),
            "on_mask": bool(mask[v, u])}


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def misses(records: list[dict], data: Path) -> list[dict]:
    """Rows per object (worst accuracy first) from an evaluation's records and its data folder."""
    grouped: dict[str, list[dict]] = defaultdict(list)
    for record in records:
        if record.get("predicted") is None:
            continue
        sample = load_jacquard_sample(data / record["name"])
        if sample.mask is None or not sample.mask.any() or len(sample.grasps) == 0:
            raise ValueError(f"{data / record['name']}: no object mask or no label; give the folder the "
                             "evaluation scored (ssargsim data grasps writes masks)")
        grouped[object_of(record["name"])].append(placement(record, sample.grasps.centers, sample.mask))
    rows = []
    for name, items in grouped.items():
        wrong, right = [i for i in items if not i["correct"]], [i for i in items if i["correct"]]
        rows.append({
            "object": name, "images": len(items), "accuracy": len(right) / len(items),
            "wrong_to_label_px": _median([i["to_label_px"] for i in wrong]),
            "right_to_label_px": _median([i["to_label_px"] for i in right]),
            "prediction_to_centroid_px": _median([i["prediction_to_centroid_px"] for i in items]),
            "labels_to_centroid_px": _median([i["labels_to_centroid_px"] for i in items]),
            "on_mask": float(np.mean([i["on_mask"] for i in items])),
        })
    rows.sort(key=lambda r: (r["accuracy"], -r["images"]))
    return rows


def markdown(rows: list[dict], source: str) -> str:
    def px(value: float | None) -> str:
        return "" if value is None else f"{value:.1f}"

    head = (f"# Where the top grasp lies, per object ({source})\n\n"
            "Distances in pixels of the original image, medians over the object's images. To label: from\n"
            "the predicted centre to the nearest labelled centre (wrong / right predictions). From the\n"
            "centroid: from the object mask's centroid to the predicted centre, and to the labels' centres.\n\n"
            "| object | images | accuracy | to label, wrong | to label, right | prediction from centroid | "
            "labels from centroid | on the mask |\n|---|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {r['object']} | {r['images']} | {100 * r['accuracy']:.0f} % | {px(r['wrong_to_label_px'])} | "
             f"{px(r['right_to_label_px'])} | {px(r['prediction_to_centroid_px'])} | "
             f"{px(r['labels_to_centroid_px'])} | {100 * r['on_mask']:.0f} % |" for r in rows]
    return head + "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--eval", type=Path, required=True, help="an evaluation folder of `ssargsim eval argnet`")
    parser.add_argument("--data", type=Path, required=True, help="the labelled folder it scored")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    rows = misses(read_records(args.eval / "per_image.jsonl"), args.data)
    args.out.mkdir(parents=True, exist_ok=True)
    text = markdown(rows, f"{args.eval} on {args.data}")
    (args.out / "misses.md").write_text(text)
    (args.out / "misses.json").write_text(json.dumps({"eval": str(args.eval), "data": str(args.data),
                                                      "rows": rows}, indent=1))
    print(text)


if __name__ == "__main__":
    main()
