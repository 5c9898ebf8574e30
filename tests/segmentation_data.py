"""Shared test helper: a tiny COCO segmentation data set drawn by hand, and a tiny training config."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from ssargsim.datasets.coco import annotations_path, instance_annotations, write_coco, write_frame
from ssargsim.perception.segmentation import DetectorConfig, SwinConfig
from ssargsim.training.segmentation_config import SegTrainConfig

FRAME = (160, 90)
"""(width, height) px of the tiny frames: the network sees them at 96x54."""
TINY_DETECTOR = DetectorConfig(
    min_size=64, max_size=96, fpn_channels=16, anchor_sizes=(8, 16, 32, 64, 128), rpn_pre_nms_top_n_train=200,
    rpn_post_nms_top_n_train=100, rpn_pre_nms_top_n_test=100, rpn_post_nms_top_n_test=50, rpn_batch_size=64,
    box_head_width=32, box_batch_size=64, mask_head_convs=1, mask_head_channels=16,
)
TINY_SWIN = SwinConfig(embed_dim=16, depths=(2, 1, 1, 1), num_heads=(1, 2, 4, 8), window_size=4, stochastic_depth=0.1)


def tiny_config(**changes) -> SegTrainConfig:
    """A SegTrainConfig of tiny networks that trains in well under a second a step on one thread."""
    values = {"swin": TINY_SWIN, "detector": TINY_DETECTOR, "batch_size": 2, "steps": 4, "warmup_steps": 1,
              "learning_rate": 1e-3, "checkpoint_every": 2, "validate_every": 2, "val_images": 2, "threads": 1,
              "seed": 1} | changes
    return SegTrainConfig(**values)


def frame(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """RGB (H, W, 3) uint8, depth (H, W) m and instance ids (H, W) of 2-4 boxes and discs on a
    textured table; later objects lie on top of earlier ones."""
    rng = np.random.default_rng(seed)
    width, height = FRAME
    rgb = rng.integers(90, 130, (height, width, 3)).astype(np.uint8)
    depth = np.full((height, width), 0.78, np.float32)
    ids = np.zeros((height, width), np.int32)
    for k in range(1, int(rng.integers(2, 5)) + 1):
        mask = np.zeros((height, width), np.uint8)
        cx, cy = int(rng.integers(30, width - 30)), int(rng.integers(22, height - 22))
        if k % 2:
            cv2.rectangle(mask, (cx - 14, cy - 10), (cx + 14, cy + 10), 1, -1)
        else:
            cv2.circle(mask, (cx, cy), int(rng.integers(9, 15)), 1, -1)
        on = mask > 0
        rgb[on] = rng.integers(0, 256, 3)
        depth[on] = depth[on].min() - 0.03
        ids[on] = k
    return rgb, depth, ids


def write_tiny_coco(root: Path, parts: dict[str, int] | None = None) -> Path:
    """A COCO data set folder (ssargsim.datasets.coco's layout) of tiny frames; image records carry
    `arrangement` (adjacent / stacked alternately) and `split` like the simulated data. Returns root."""
    seed = 0
    for part, count in (parts or {"train": 6, "val": 2}).items():
        frames = []
        for k in range(count):
            rgb, depth, ids = frame(seed)
            names = [f"shape_{i}" for i in range(1, int(ids.max()) + 1)]
            image = write_frame(root, part, f"{seed:06d}", rgb, depth) | {
                "scene": seed, "arrangement": ("adjacent", "stacked")[k % 2], "split": "pool", "part": part}
            frames.append((image, instance_annotations(ids, names)))
            seed += 1
        write_coco(annotations_path(root, part), frames)
    return root
