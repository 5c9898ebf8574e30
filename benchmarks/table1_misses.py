"""Where a grasp network's top grasp lies against the labels and the object, per object.

Table I's accuracy says how often the top grasp matches a label; this says where the others go.
Reads one evaluation's per-image results (`ssargsim eval argnet --out DIR`) and the labelled
samples it scored (`--data`, Jacquard's format with masks: `ssargsim data grasps`), and writes
misses.md and misses.json to --out: per object, worst accuracy first, the images and the accuracy;
for the wrong and the right predictions, the median distance in pixels of the original image from
the predicted centre to the nearest labelled centre; the median distance from the object mask's
centroid to the predicted centre and to the labels' centres; the share of predicted centres
that lie on the mask; and which of the metric's two tests each wrong prediction fails: the angle
(some label overlaps it, IoU > 0.25, but none of those is within 30 deg), the overlap (some label
is within 30 deg but none of those overlaps) or both (no label passes either). The totals also
rescore the stored predictions under each jaw-size rule of the metric
(`ssargsim.perception.grasping.metrics.JAW_RULES`).

    python benchmarks/table1_misses.py --eval benchmarks/results/table1_tools5k_ema/evals/argnet_tools5k_ema \
        --data data/grasps_unknown/test --out benchmarks/results/table1_tools5k_ema/misses/argnet_tools5k_ema
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from ssargsim.datasets.jacquard import load_jacquard_sample
from ssargsim.perception.grasping.metrics import JAW_RULES, JacquardCriterion, correct_predictions
from ssargsim.perception.structures import GraspRectangles, angle_difference, pairwise_iou

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import object_of, read_records  # noqa: E402


MISS_KINDS = ("angle", "overlap", "both")
"""Which of the Jacquard metric's tests a wrong prediction fails (see the module docstring)."""


def predicted_rectangle(record: dict) -> GraspRectangles:
    """The top grasp of one per-image record (px and degrees, original image) as a set of one."""
    p = record["predicted"]
    return GraspRectangles(np.array([[p["x"], p["y"]]]), np.array([math.radians(p["angle_deg"])]),
                           np.array([p["opening"]]), np.array([p["jaw_size"]]))


def miss_kind(prediction: GraspRectangles, labels: GraspRectangles,
              criterion: JacquardCriterion = JacquardCriterion()) -> str | None:
    """None when the prediction (a set of one) is correct, else the test it fails: one of MISS_KINDS.
    The jaw size is drawn as the metric's default rule draws it (half the opening)."""
    if criterion.jaw_rule != "half_opening":
        raise ValueError(f"miss_kind draws the jaw as half the opening, got jaw_rule {criterion.jaw_rule!r}")
    close = angle_difference(prediction.angles[0], labels.angles) < criterion.max_angle_difference
    overlaps = pairwise_iou(prediction.with_jaw_sizes(prediction.openings / 2), labels)[0] > criterion.iou_threshold
    if np.any(close & overlaps):
        return None
    return "angle" if overlaps.any() else "overlap" if close.any() else "both"


def placement(record: dict, labels: GraspRectangles, mask: np.ndarray) -> dict:
    """One image: the predicted centre (px, original image) against the labelled rectangles and
    the object mask (H, W bool)."""
    centres, rectangle = labels.centers, predicted_rectangle(record)
    predicted = rectangle.centers[0]
    rows, cols = np.nonzero(mask)
    centroid = np.array([cols.mean(), rows.mean()])
    u, v = np.clip(np.rint(predicted).astype(int), 0, np.array(mask.shape[::-1]) - 1)
    return {"correct": bool(record["correct"]),
            "to_label_px": float(np.min(np.linalg.norm(centres - predicted, axis=1))),
            "prediction_to_centroid_px": float(np.linalg.norm(predicted - centroid)),
            "labels_to_centroid_px": float(np.median(np.linalg.norm(centres - centroid, axis=1))),
            "on_mask": bool(mask[v, u]),
            "miss": miss_kind(rectangle, labels),
            "correct_by_jaw_rule": {rule: bool(correct_predictions(
                rectangle, labels, JacquardCriterion(jaw_rule=rule))[0]) for rule in JAW_RULES}}


def _median(values: list[float]) -> float | None:
    return float(np.median(values)) if values else None


def misses(records: list[dict], data: Path) -> tuple[list[dict], dict]:
    """Rows per object (worst accuracy first) and the totals, from an evaluation's records and its
    data folder."""
    grouped: dict[str, list[dict]] = defaultdict(list)
    for record in records:
        if record.get("predicted") is None:
            continue
        sample = load_jacquard_sample(data / record["name"])
        if sample.mask is None or not sample.mask.any() or len(sample.grasps) == 0:
            raise ValueError(f"{data / record['name']}: no object mask or no label; give the folder the "
                             "evaluation scored (ssargsim data grasps writes masks)")
        grouped[object_of(record["name"])].append(placement(record, sample.grasps, sample.mask))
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
            **{f"missed_{kind}": sum(i["miss"] == kind for i in items) for kind in MISS_KINDS},
        })
    rows.sort(key=lambda r: (r["accuracy"], -r["images"]))
    every = [i for items in grouped.values() for i in items]
    totals = {"images": len(every), "accuracy": float(np.mean([i["correct"] for i in every])),
              **{f"missed_{kind}": sum(i["miss"] == kind for i in every) for kind in MISS_KINDS},
              "accuracy_by_jaw_rule": {rule: float(np.mean([i["correct_by_jaw_rule"][rule] for i in every]))
                                       for rule in JAW_RULES}}
    return rows, totals


def markdown(rows: list[dict], totals: dict, source: str) -> str:
    def px(value: float | None) -> str:
        return "" if value is None else f"{value:.1f}"

    head = (f"# Where the top grasp lies, per object ({source})\n\n"
            "Distances in pixels of the original image, medians over the object's images. To label: from\n"
            "the predicted centre to the nearest labelled centre (wrong / right predictions). From the\n"
            "centroid: from the object mask's centroid to the predicted centre, and to the labels' centres.\n"
            "Missed on: the wrong predictions that fail the angle test only / the overlap test only / both.\n\n"
            "| object | images | accuracy | to label, wrong | to label, right | prediction from centroid | "
            "labels from centroid | on the mask | missed on angle / overlap / both |\n"
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|\n")
    lines = [f"| {r['object']} | {r['images']} | {100 * r['accuracy']:.0f} % | {px(r['wrong_to_label_px'])} | "
             f"{px(r['right_to_label_px'])} | {px(r['prediction_to_centroid_px'])} | "
             f"{px(r['labels_to_centroid_px'])} | {100 * r['on_mask']:.0f} % | "
             f"{r['missed_angle']} / {r['missed_overlap']} / {r['missed_both']} |" for r in rows]
    rules = ", ".join(f"{rule} {100 * value:.1f} %" for rule, value in totals["accuracy_by_jaw_rule"].items())
    foot = (f"\nAll {totals['images']} images: accuracy {100 * totals['accuracy']:.1f} %; missed on the angle "
            f"{totals['missed_angle']}, the overlap {totals['missed_overlap']}, both {totals['missed_both']}. "
            f"The stored predictions rescored by jaw-size rule: {rules}.\n")
    return head + "\n".join(lines) + "\n" + foot


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--eval", type=Path, required=True, help="an evaluation folder of `ssargsim eval argnet`")
    parser.add_argument("--data", type=Path, required=True, help="the labelled folder it scored")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    rows, totals = misses(read_records(args.eval / "per_image.jsonl"), args.data)
    args.out.mkdir(parents=True, exist_ok=True)
    text = markdown(rows, totals, f"{args.eval} on {args.data}")
    (args.out / "misses.md").write_text(text)
    (args.out / "misses.json").write_text(json.dumps({"eval": str(args.eval), "data": str(args.data),
                                                      "totals": totals, "rows": rows}, indent=1))
    print(text)


if __name__ == "__main__":
    main()
