"""Makes the figures of the README and the result pages: `python docs/make_figures.py`.

- docs/cell.png: the `sheet.png` that `ssargsim scene` writes for `CELL_COMMAND`, so the README
  caption can quote the command that reproduces it.
- docs/real_frame_networks.jpg: the three shipped segmentation networks on the real RealSense
  frame of `../shared/graspnet_example`, each from `ssargsim segment` (`REAL_FRAME_WEIGHTS`),
  side by side.
- docs/plan_real.jpg: the cascade's grasps on that frame, the `grasps.png` of `ssargsim plan`
  with the shipped default networks (`plan_command`).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

import cv2
import numpy as np

from ssargsim.cli import main
from ssargsim.paths import SHARED_DIR
from ssargsim.perception.captions import caption
from ssargsim.perception.segmentation.drawing import draw_instances

DOCS = Path(__file__).resolve().parent
CELL_COMMAND = ["scene", "--scenario", "similar-stacked", "--round", "5"]
REAL_FRAME = SHARED_DIR / "graspnet_example"
REAL_FRAME_WEIGHTS = {"ssnet": "SS-Net, RGB", "ssnet_rgbd": "SS-Net, RGB-D", "maskrcnn": "Mask R-CNN, RGB"}


def make_cell_figure(out: Path = DOCS / "cell.png") -> Path:
    """Runs `ssargsim scene` for `CELL_COMMAND` into a scratch folder and copies its sheet.png to `out`."""
    with tempfile.TemporaryDirectory() as scratch:
        _run([*CELL_COMMAND, "--out", scratch])
        shutil.copyfile(Path(scratch) / "sheet.png", out)
    return out


def make_real_frame_figure(out: Path = DOCS / "real_frame_networks.jpg", width: int = 640) -> Path:
    """Runs `ssargsim segment --rgb color.png --depth depth.png --weights W` for each of
    `REAL_FRAME_WEIGHTS` and writes their masks side by side, each `width` px wide, to `out` (JPEG)."""
    rgb_path, depth_path = REAL_FRAME / "color.png", REAL_FRAME / "depth.png"
    if not rgb_path.is_file() or not depth_path.is_file():
        raise SystemExit(f"{REAL_FRAME}: no color.png and depth.png; put ../shared beside the repository")
    rgb = cv2.cvtColor(cv2.imread(str(rgb_path)), cv2.COLOR_BGR2RGB)
    panels = []
    with tempfile.TemporaryDirectory() as scratch:
        for weights, name in REAL_FRAME_WEIGHTS.items():
            folder = Path(scratch) / weights
            _run(["segment", "--rgb", str(rgb_path), "--depth", str(depth_path), "--weights", weights,
                  "--out", str(folder)])
            with np.load(folder / "masks.npz") as saved:
                masks = saved["masks"].astype(bool)
            picture = draw_instances(rgb, masks)
            height = round(picture.shape[0] * width / picture.shape[1])
            picture = cv2.resize(picture, (width, height), interpolation=cv2.INTER_AREA)
            panels.append(caption(picture, f"{name}: {len(masks)} masks"))
    cv2.imwrite(str(out), cv2.cvtColor(np.concatenate(panels, axis=1), cv2.COLOR_RGB2BGR),
                [cv2.IMWRITE_JPEG_QUALITY, 85])
    return out


def plan_command(out: Path) -> list[str]:
    """`ssargsim plan` on the real frame with its intrinsics and workspace mask, writing to `out`."""
    return ["plan", "--rgb", str(REAL_FRAME / "color.png"), "--depth", str(REAL_FRAME / "depth.png"),
            "--intrinsics", str(REAL_FRAME / "meta.mat"), "--workspace-mask", str(REAL_FRAME / "workspace_mask.png"),
            "--out", str(out)]


def make_plan_figure(out: Path = DOCS / "plan_real.jpg") -> Path:
    """Runs `plan_command` into a scratch folder and writes its grasps.png to `out` (JPEG)."""
    with tempfile.TemporaryDirectory() as scratch:
        _run(plan_command(Path(scratch)))
        cv2.imwrite(str(out), cv2.imread(str(Path(scratch) / "grasps.png")), [cv2.IMWRITE_JPEG_QUALITY, 85])
    return out


def _run(command: list[str]) -> None:
    rc = main(command)
    if rc:
        raise SystemExit(f"ssargsim {' '.join(command)} failed (exit {rc}); fix that first")


if __name__ == "__main__":
    for figure in (make_cell_figure, make_real_frame_figure, make_plan_figure):
        print(f"wrote {figure()}", file=sys.stderr)
