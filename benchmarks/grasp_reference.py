"""Stores what the shipped grasp networks predict on one stored input, for tests/test_shipped_weights.py.

The input is the Algorithm 1 depth map (stereo) of one sample of a simulated test set, saved as
float32, and, for a network that takes the target's mask, the sample's mask (`input_mask.npy`;
for the input stored before masks were, the pixels Algorithm 1 left nearer than the fill depth);
for each shipped network the file keeps the four maps' sums and maxima and the top-3
decoded grasps. Rerun it whenever a shipped weights file changes; without --sample it keeps the
stored input (so a network shipped later is stored on the same one):

    python benchmarks/grasp_reference.py [--sample /work/data/grasps_unknown/test/<prefix>]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from ssargsim.datasets.jacquard import load_jacquard_sample
from ssargsim.paths import REPO_ROOT
from ssargsim.perception.grasping.config import DecodeConfig
from ssargsim.perception.grasping.decoding import decode_grasps
from ssargsim.perception.grasping.weights import SHIPPED, load_grasp_network
from ssargsim.perception.weights_file import weights_dir

REFERENCE = REPO_ROOT / "tests" / "data" / "grasp_reference"
DECODE = DecodeConfig(max_grasps=3)


def reference(depth: np.ndarray, name: str, mask: np.ndarray | None = None) -> dict:
    """The summary of one shipped network's prediction on `depth` (m) and, for a network that
    takes it, the target's (H, W) bool `mask`."""
    torch.set_num_threads(1)
    network = load_grasp_network(weights_dir() / f"{name}.pt")
    maps = network.maps(depth, mask)
    peaks = decode_grasps(maps, DECODE)
    return {
        "sums": [float(m.sum()) for m in maps], "maxima": [float(m.max()) for m in maps],
        "grasps": {"rows": peaks.rows.tolist(), "cols": peaks.cols.tolist(), "angles": peaks.angles.tolist(),
                   "widths": peaks.widths.tolist(), "qualities": peaks.qualities.tolist()},
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--sample", type=Path, default=None,
                        help="a Jacquard-format sample prefix (default: the stored input)")
    args = parser.parse_args()
    if args.sample is None:
        if not (REFERENCE / "input_depth.npy").is_file():
            raise SystemExit(f"no stored input in {REFERENCE}; give --sample <prefix>")
        depth = np.load(REFERENCE / "input_depth.npy")
        sample = json.loads((REFERENCE / "predictions.json").read_text())["sample"]
    else:
        loaded = load_jacquard_sample(args.sample, depth="stereo")
        depth, sample = loaded.depth.astype(np.float32), args.sample.name
        REFERENCE.mkdir(parents=True, exist_ok=True)
        np.save(REFERENCE / "input_depth.npy", depth)
        np.save(REFERENCE / "input_mask.npy", loaded.mask)
    mask = np.load(REFERENCE / "input_mask.npy")
    found = {name: reference(depth, name, mask) for name in SHIPPED if (weights_dir() / f"{name}.pt").is_file()}
    (REFERENCE / "predictions.json").write_text(json.dumps({"sample": sample, "networks": found}, indent=1))
    print(f"{REFERENCE}: {', '.join(found)}")


if __name__ == "__main__":
    main()
