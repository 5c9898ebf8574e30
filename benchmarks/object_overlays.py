"""Several grasp networks' top grasps on the same images of one object, side by side.

Picks the first `--n` labelled samples of `--object` in a simulated grasp set (`ssargsim data
grasps`), scores them with each network as `ssargsim eval argnet` does (`--eval ROW=WEIGHTS`,
repeatable: a shipped name or a weights file; `--in-mask` as there) and writes one picture to
--out: a row per image, per network its input with the labels (green) and its top grasp (red),
and its quality map. The accuracy on those images is printed per network.

    python benchmarks/object_overlays.py --data data/grasps_unknown/test --object large_clamp --n 4 \
        --eval argnet_mask=argnet_mask_tools5k --eval baseline_mask=baseline_mask_tools5k \
        --out benchmarks/results/table1_mask_input/seed1/large_clamp.jpg
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from ssargsim.errors import MissingDataError
from ssargsim.perception.captions import caption
from ssargsim.perception.grasping.weights import load_grasp_network, resolve_weights
from ssargsim.training.evaluation import EvalConfig, evaluate_folder, find_samples

sys.path.insert(0, str(Path(__file__).parent))
from table1_per_object import object_of  # noqa: E402

PANELS = 2
"""Of each overlay (input, quality, angle, width), the first this many: the input and the quality."""
TITLE_PX = 40
"""Height of the strip above each network's column that names it."""


def object_subset(data: Path, name: str, n: int, into: Path) -> list[str]:
    """Links the first `n` samples of object `name` under `data` into `into` (with the set's
    dataset.json, so they read as simulated) and returns their names."""
    fmt, prefixes = find_samples(data)
    if fmt != "simulated":
        raise MissingDataError(f"{data}: a simulated grasp set (`ssargsim data grasps`) is needed, got {fmt}")
    chosen = [p for p in prefixes if object_of(p.name) == name][:n]
    if not chosen:
        raise MissingDataError(f"{data}: no sample of object {name!r}")
    marker = next(f / "dataset.json" for f in (data, data.parent) if (f / "dataset.json").is_file())
    shutil.copyfile(marker, into / "dataset.json")
    for prefix in chosen:
        for file in prefix.parent.glob(prefix.name + "_*"):
            (into / file.name).symlink_to(file.resolve())
    return [p.name for p in chosen]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", type=Path, required=True)
    parser.add_argument("--object", required=True)
    parser.add_argument("--n", type=int, default=4)
    parser.add_argument("--eval", action="append", required=True, metavar="ROW=WEIGHTS")
    parser.add_argument("--in-mask", action="store_true")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    columns = []
    with tempfile.TemporaryDirectory() as scratch:
        subset = Path(scratch) / "subset"
        subset.mkdir()
        names = object_subset(args.data, args.object, args.n, subset)
        for item in args.eval:
            row, _, weights = item.partition("=")
            network = load_grasp_network(resolve_weights(weights))
            out = Path(scratch) / row
            metrics = evaluate_folder(network, subset, out, EvalConfig(overlays=len(names), in_mask=args.in_mask))
            print(f"{row}: {metrics['n_correct']} of {metrics['n_images']} right on {args.object}")
            pictures = sorted((out / "overlays").glob("*.png"))
            tiles = []
            for picture in pictures:
                image = cv2.imread(str(picture))
                tiles.append(image[:, : PANELS * image.shape[0]])
            title = caption(np.full((TITLE_PX, tiles[0].shape[1], 3), 255, np.uint8), f"{row}: {metrics['n_correct']} of {metrics['n_images']}")
            columns.append(np.concatenate([title, *tiles], axis=0))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(args.out), np.concatenate(columns, axis=1), [cv2.IMWRITE_JPEG_QUALITY, 85])
    print(f"{len(names)} images of {args.object}: {args.out}")


if __name__ == "__main__":
    main()
