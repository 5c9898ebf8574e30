"""Stores what the shipped segmentation networks predict on one stored frame, for
tests/test_shipped_segmentation.py.

The input is one 1280 x 720 frame of a simulated test set (PNG, lossless): its RGB and the depth
PNG beside it (`<stem>_depth.png`, for a network that takes RGB-D); for each shipped network the
file keeps, at score threshold 0.2, every instance's score, box (frame px) and mask area (px).
Rerun it whenever a shipped weights file changes:

    python benchmarks/segmentation_reference.py --rgb /work/data/seg_test_similar_stacked/test/000000_rgb.png
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

import cv2
import torch

from ssargsim.datasets.coco import read_depth_png
from ssargsim.paths import REPO_ROOT
from ssargsim.perception.segmentation.weights import SHIPPED, load_segmentation_network
from ssargsim.perception.weights_file import weights_dir

REFERENCE = REPO_ROOT / "tests" / "data" / "segmentation_reference"
SCORE_THRESHOLD = 0.2


def reference(rgb_path: Path, name: str) -> dict:
    """The instances one shipped network finds on the frame at `rgb_path` (and its depth, for an
    RGB-D network): scores, boxes (frame px), areas (px)."""
    torch.set_num_threads(1)
    network = load_segmentation_network(weights_dir() / f"{name}.pt")
    rgb = cv2.cvtColor(cv2.imread(str(rgb_path), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    depth = read_depth_png(_depth_path(rgb_path)) if network.input == "rgbd" else None
    instances = network.segment(rgb, depth, score_threshold=SCORE_THRESHOLD)
    return {"scores": instances.scores.tolist(), "boxes": instances.boxes.xyxy.tolist(),
            "areas": [int(m.sum()) for m in instances.masks.masks]}


def _depth_path(rgb_path: Path) -> Path:
    return rgb_path.with_name(rgb_path.name.replace("_rgb.png", "_depth.png"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rgb", type=Path, required=True, help="a 1280 x 720 RGB PNG of a simulated test set")
    args = parser.parse_args()
    REFERENCE.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(args.rgb, REFERENCE / "input_rgb.png")
    shutil.copyfile(_depth_path(args.rgb), REFERENCE / "input_depth.png")
    found = {name: reference(REFERENCE / "input_rgb.png", name) for name in SHIPPED
             if (weights_dir() / f"{name}.pt").is_file()}
    (REFERENCE / "predictions.json").write_text(json.dumps({"frame": str(args.rgb.name), "networks": found}, indent=1))
    print(f"{REFERENCE}: " + ", ".join(f"{k} ({len(v['scores'])} instances)" for k, v in found.items()))


if __name__ == "__main__":
    main()
