"""`ssargsim segment`: a segmentation network on any image file, e.g. a real RealSense frame.

Reads a colour image (8-bit PNG or JPEG) and optionally its registered depth (a 16-bit PNG in
units of `depth_scale` m, as RealSense and GraspNet-1Billion store it, or a float32 TIFF in m),
segments it (`SegmentationNetwork.segment`) and writes, in frame px: `masks.png` (16-bit
instance ids, 1 = best score, 0 = background; where masks overlap the better one), `masks.npz`
(`masks` (N, H, W) bool, `boxes` (N, 4) xyxy, `scores` (N,)), `instances.json` and `overlay.png`
(the image beside its coloured masks).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import cv2
import numpy as np

from ssargsim.datasets.files import read_depth, read_rgb, write_image
from ssargsim.errors import InputError, MissingDataError
from ssargsim.perception.segmentation import Window
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side
from ssargsim.perception.segmentation.weights import DISPLAY_NAMES, SegmentationNetwork
from ssargsim.perception.structures import Instances


def read_frame(rgb_path: Path, depth_path: Path | None = None, depth_scale: float = 0.001) -> tuple[np.ndarray, np.ndarray | None]:
    """RGB (H, W, 3) uint8 and depth (H, W) float32 m (0 = invalid) or None; clear errors for a
    missing or unreadable file and for a depth of another size."""
    for flag, path in (("--rgb", rgb_path), ("--depth", depth_path)):
        if path is not None and not Path(path).is_file():
            raise MissingDataError(f"{flag} {path}: no such file")
    rgb = read_rgb(Path(rgb_path))
    if depth_path is None:
        return rgb, None
    raw = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
    if raw is not None and raw.dtype == np.uint16 and raw.ndim == 2:
        depth = raw.astype(np.float32) * np.float32(depth_scale)
    elif raw is not None and raw.dtype == np.float32 and raw.ndim == 2:
        depth = read_depth(Path(depth_path))
    else:
        raise InputError(f"--depth {depth_path}: not a 16-bit single-channel PNG (units of --depth-scale m) or a "
                         "float32 TIFF (m)")
    if depth.shape != rgb.shape[:2]:
        raise InputError(f"--depth {depth_path} is {depth.shape[1]} x {depth.shape[0]} but --rgb {rgb_path} is "
                         f"{rgb.shape[1]} x {rgb.shape[0]}; give the depth registered to the colour image")
    return rgb, depth


def instance_ids(instances: Instances) -> np.ndarray:
    """(H, W) uint16: k + 1 where instance k (best score first) is the best-scoring mask, 0 elsewhere."""
    ids = np.zeros(instances.image_size, np.uint16)
    for k in range(len(instances) - 1, -1, -1):
        ids[instances.masks.masks[k]] = k + 1
    return ids


def segment_file(network: SegmentationNetwork, rgb_path: Path, out: Path, depth_path: Path | None = None,
                 depth_scale: float = 0.001, window: Window | None = None, score_threshold: float | None = None) -> dict:
    """Segments one image file and writes its masks and overlay to `out` (created only after the
    image is segmented); returns what instances.json holds."""
    rgb, depth = read_frame(rgb_path, depth_path, depth_scale)
    began = time.perf_counter()
    instances = network.segment(rgb, depth, window, score_threshold).sorted()
    seconds = time.perf_counter() - began
    used = window or network.window(rgb.shape[1], rgb.shape[0])
    summary = {
        "rgb": str(rgb_path), "depth": str(depth_path) if depth_path else None, "model": network.kind,
        "input": network.input, "weights": str(network.path), "step": network.step,
        "window": {"u0": used.u0, "v0": used.v0, "width": used.width, "height": used.height},
        "score_threshold": network.config.detector.score_threshold if score_threshold is None else score_threshold,
        "seconds": seconds, "frame": "pixels of the colour image, u right, v down",
        "instances": [{"id": k + 1, "score": float(score), "box": [float(v) for v in box], "area": int(area)}
                      for k, (score, box, area) in enumerate(zip(instances.scores, instances.boxes.xyxy,
                                                                 instances.masks.masks.sum(axis=(1, 2))))],
    }
    overlay = side_by_side([rgb, draw_instances(rgb, instances.masks.masks)],
                           [Path(rgb_path).name, f"{DISPLAY_NAMES[network.kind]}: {len(instances)} instances"])
    write_image(out / "masks.png", instance_ids(instances))
    np.savez_compressed(out / "masks.npz", masks=instances.masks.masks, boxes=instances.boxes.xyxy,
                        scores=instances.scores)
    write_image(out / "overlay.png", overlay)
    (out / "instances.json").write_text(json.dumps(summary, indent=1))
    return summary
