"""Evaluation of a segmentation network on COCO-format frames: `ssargsim eval ssnet`.

Each frame of the chosen parts (default: every part of the folder but `train`) is segmented as
deployed (`SegmentationNetwork.segment`: the network's window, masks pasted back in frame px) and
compared with its ground truth in frame px (`segmentation_metrics`): mean IoU and recall@0.5 over
the predictions scoring at least the network's score threshold; COCO mask AP and AP50 over every
prediction scoring at least `ap_score_threshold` (0.05, as detectron2 evaluates). Metrics
overall, by arrangement and by split (`grouped_metrics`). A frame's masks are kept cropped to the
box around all its ground-truth and predicted masks (IoU and areas do not change), so memory grows
with the piles, not with the frames. Written: `metrics.json`, `per_image.jsonl` and
`overlays/*.png` for the first frames (image | ground truth | prediction, like the paper's Fig. 7).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ssargsim.datasets.coco import ANNOTATIONS_DIR, CocoSegmentation
from ssargsim.datasets.files import write_image
from ssargsim.errors import ConfigError, MissingDataError
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side
from ssargsim.perception.segmentation.weights import DISPLAY_NAMES, SegmentationNetwork
from ssargsim.training.segmentation_metrics import ImagePrediction, grouped_metrics, matched_ious

OVERLAY_HEIGHT = 360
"""Height (px) of each overlay panel: half a 1280x720 frame."""


@dataclass(frozen=True)
class SegEvalConfig:
    """Which frames are scored, how, and how many overlays are drawn."""

    parts: tuple[str, ...] = ()
    """COCO parts (annotations/<part>.json) to score; () = every part but `train`."""
    overlays: int = 12
    """Overlay PNGs of the first this many frames (0: none)."""
    ap_score_threshold: float = 0.05
    """Predictions scoring at least this enter COCO AP (mean IoU and recall use the network's threshold)."""
    max_images: int | None = None
    """Score at most this many frames of each part (evenly spaced); None: all."""
    threads: int = 2

    def __post_init__(self) -> None:
        for name in ("overlays", "threads"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < (1 if name == "threads" else 0):
                raise ConfigError(f"SegEvalConfig.{name} = {value!r}; it must be an integer >= "
                                  f"{1 if name == 'threads' else 0}")
        if self.max_images is not None and (not isinstance(self.max_images, int) or self.max_images < 1):
            raise ConfigError(f"SegEvalConfig.max_images = {self.max_images!r}; it must be None or an integer >= 1")
        if not 0.0 <= self.ap_score_threshold <= 1.0:
            raise ConfigError(f"SegEvalConfig.ap_score_threshold = {self.ap_score_threshold!r}; it must be in [0, 1]")


def evaluation_parts(data: Path, parts: tuple[str, ...] = ()) -> list[str]:
    """The parts of a COCO folder to score: `parts`, or all but `train`; MissingDataError when the
    folder, a part or any part to score is missing."""
    data = Path(data)
    if not data.is_dir():
        raise MissingDataError(f"--data {data}: no such folder; give a folder of `ssargsim data segmentation`")
    found = sorted(path.stem for path in (data / ANNOTATIONS_DIR).glob("*.json"))
    chosen = list(parts) or [part for part in found if part != "train"]
    missing = [part for part in chosen if part not in found]
    if missing or not chosen:
        raise MissingDataError(f"{data}: no COCO part {missing or 'but train'} to score (parts there: "
                               f"{found or 'none'}); give --part or a folder of `ssargsim data segmentation`")
    return chosen


def _crop(gt: np.ndarray, predicted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Both mask stacks (N, H, W), (M, H, W) cropped to the box around every pixel of either."""
    either = np.zeros(gt.shape[1:], bool)
    for masks in (gt, predicted):
        if len(masks):
            either |= masks.any(axis=0)
    rows, cols = np.flatnonzero(either.any(axis=1)), np.flatnonzero(either.any(axis=0))
    if rows.size == 0:
        rows = cols = np.zeros(1, int)
    box = np.s_[:, rows[0] : rows[-1] + 1, cols[0] : cols[-1] + 1]
    return np.ascontiguousarray(gt[box]), np.ascontiguousarray(predicted[box])


def evaluate_segmentation(network: SegmentationNetwork, data: Path, out: Path,
                          config: SegEvalConfig = SegEvalConfig()) -> dict:
    """Scores the frames of `data`; writes metrics.json, per_image.jsonl and overlays/ to `out`
    (created only once every frame is scored) and returns the metrics."""
    data, out = Path(data), Path(out)
    parts = evaluation_parts(data, config.parts)
    torch.set_num_threads(config.threads)
    threshold = network.config.detector.score_threshold
    name = DISPLAY_NAMES[network.kind]
    start = time.monotonic()
    images: list[ImagePrediction] = []
    records: list[dict] = []
    pictures: dict[str, np.ndarray] = {}
    for part in parts:
        frames = CocoSegmentation(data, part)
        indices = range(len(frames))
        if config.max_images is not None and len(frames) > config.max_images:
            indices = sorted({int(i) for i in np.linspace(0, len(frames) - 1, config.max_images).round()})
        for index in indices:
            sample = frames[index]
            began = time.perf_counter()
            instances = network.segment(sample.rgb, sample.depth, score_threshold=min(threshold, config.ap_score_threshold))
            seconds = time.perf_counter() - began
            keys = {key: str(sample.image.get(key, "unknown")) for key in ("arrangement", "split")}
            gt, predicted = _crop(sample.masks, instances.masks.masks)
            image = ImagePrediction(gt, predicted, instances.scores, keys)
            images.append(image)
            ious = matched_ious(image, threshold)
            kept = instances[instances.scores >= threshold]
            records.append({
                "file_name": sample.image["file_name"], "part": part, **keys, "scene": sample.image.get("scene"),
                "n_ground_truth": len(gt), "n_predicted": len(kept),
                "mean_iou": float(ious.mean()) if len(ious) else None, "ious": [round(float(v), 4) for v in ious],
                "predictions": [{"box": [round(float(v), 1) for v in box], "score": round(float(score), 4)}
                                for box, score in zip(kept.boxes.xyxy, kept.scores)],
                "seconds": seconds,
            })
            if len(pictures) < config.overlays:
                stem = Path(sample.image["file_name"]).stem.removesuffix("_rgb")
                score = f", mean IoU {ious.mean():.2f}" if len(ious) else ""
                pictures[f"{len(pictures):03d}_{part}_{stem}.png"] = side_by_side(
                    [sample.rgb, draw_instances(sample.rgb, sample.masks), draw_instances(sample.rgb, kept.masks.masks)],
                    [f"{part}/{stem} {keys['arrangement']}", f"ground truth: {len(gt)}", f"{name}: {len(kept)}{score}"],
                    height=OVERLAY_HEIGHT)
    if not images:
        raise MissingDataError(f"{data}: the parts {parts} hold no frame to score")
    grouped = grouped_metrics(images, ("arrangement", "split"), threshold)
    seconds = time.monotonic() - start
    metrics = grouped["all"] | {
        "arrangement": grouped["arrangement"], "split": grouped["split"], "model": network.kind,
        "weights": str(network.path), "step": network.step, "parameters": network.parameters, "input": network.input,
        "window_fraction": network.window_fraction, "data": {"path": str(data), "parts": parts},
        "score_threshold": threshold, "ap_score_threshold": config.ap_score_threshold,
        "seconds": seconds, "segment_seconds_median": float(np.median([r["seconds"] for r in records])),
        "threads": config.threads, "train_config": network.training,
    }
    for file_name, picture in pictures.items():
        write_image(out / "overlays" / file_name, picture)
    out.mkdir(parents=True, exist_ok=True)
    (out / "per_image.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1))
    return metrics
