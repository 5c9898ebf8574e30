"""How much of each target Algorithm 1 leaves a grasp network to see, and where its labels lie.

Algorithm 1 gives every pixel of the frame deeper than the target's mean depth that mean, so the
single-target depth map shows only the part of the target above its mean height. For each object
of a simulated grasp set (`ssargsim data grasps`, whose depth files hold Algorithm 1's map on the
ground-truth mask), this writes the share of the mask's pixels flattened to the mean and the share
of the labelled rectangles whose centre lies on a flattened pixel of the mask: a grasp the depth
channel alone gives no sign of. Both for the stereo (D435i noise) and the perfect depth.

    python benchmarks/flattened_labels.py --data /work/data/grasps_unknown/test --out benchmarks/results/flattened_labels
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from ssargsim.datasets.jacquard import list_jacquard_samples, load_jacquard_sample

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import object_of  # noqa: E402


def flattened(depth: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """(H, W) bool: the mask's pixels at (or, after the view's resize, within 1e-6 m of) the target's
    mean depth, which Algorithm 1 gives every pixel off the mask: their median."""
    if mask.all():
        return np.zeros_like(mask)
    return mask & (depth >= np.median(depth[~mask]) - 1e-6)


def sample_counts(prefix: Path, depth: str) -> dict:
    """Mask pixels, flattened pixels, labels, and labels centred on flattened mask pixels of one sample."""
    sample = load_jacquard_sample(prefix, depth=depth)
    if sample.mask is None:
        raise FileNotFoundError(f"{prefix}: no *_mask.png (a simulated grasp set has one per sample)")
    flat = flattened(sample.depth, sample.mask)
    h, w = sample.mask.shape
    cols = np.clip(np.rint(sample.grasps.centers[:, 0]).astype(int), 0, w - 1)
    rows = np.clip(np.rint(sample.grasps.centers[:, 1]).astype(int), 0, h - 1)
    return {"mask_px": int(sample.mask.sum()), "flat_px": int(flat.sum()), "labels": len(sample.grasps),
            "labels_flat": int(flat[rows, cols].sum())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True, help="a simulated grasp set (ssargsim data grasps)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    prefixes = list_jacquard_samples(args.data)
    if not prefixes:
        raise SystemExit(f"{args.data}: no Jacquard-format samples; make them with `ssargsim data grasps`")
    totals: dict[str, dict[str, dict[str, int]]] = {}
    for depth in ("stereo", "perfect"):
        per_object: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
        for prefix in prefixes:
            counts = sample_counts(prefix, depth)
            entry = per_object[object_of(prefix.name)]
            entry["images"] += 1
            for key, value in counts.items():
                entry[key] += value
        totals[depth] = {name: dict(entry) for name, entry in per_object.items()}

    def share(entry: dict, part: str, whole: str) -> float:
        return entry[part] / entry[whole] if entry[whole] else float("nan")

    rows = sorted(totals["stereo"], key=lambda n: -share(totals["stereo"][n], "labels_flat", "labels"))
    lines = [f"# What Algorithm 1 leaves to see: `{args.data}`", "",
             "Share of the mask flattened to the target's mean depth, and of the labelled rectangles centred on a "
             "flattened pixel of the mask (the depth channel gives no sign of them).", "",
             "| object | images | labels | mask flattened, stereo | labels on flattened pixels, stereo "
             "| mask flattened, perfect | labels on flattened pixels, perfect |", "|---|---:|---:|---:|---:|---:|---:|"]
    for name in [*rows, "all"]:
        entries = {d: ({k: sum(e[k] for e in totals[d].values()) for k in totals[d][rows[0]]} if name == "all"
                       else totals[d][name]) for d in totals}
        s, p = entries["stereo"], entries["perfect"]
        lines.append(f"| {name} | {s['images']} | {s['labels']} | {share(s, 'flat_px', 'mask_px'):.0%} "
                     f"| {share(s, 'labels_flat', 'labels'):.0%} | {share(p, 'flat_px', 'mask_px'):.0%} "
                     f"| {share(p, 'labels_flat', 'labels'):.0%} |")
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "flattened_labels.md").write_text("\n".join(lines) + "\n")
    (args.out / "flattened_labels.json").write_text(json.dumps({"data": str(args.data), "objects": totals}, indent=1))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
