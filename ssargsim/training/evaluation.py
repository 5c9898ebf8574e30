"""Evaluation of a trained grasp network on a folder of labelled images: `ssargsim eval argnet`.

The folder holds simulated samples (Jacquard's format, `ssargsim data grasps`; a `dataset.json`
beside or above them), real Jacquard samples or Cornell samples, searched recursively; the
format is told by the files present. Each image with at least one ground-truth rectangle is fed
as in training (`GraspNetwork.inputs`: centred square crop, resized to the checkpoint's size,
normalised to [-1, 1]; the object mask as a second channel for a network that takes it), its top-1 decoded grasp (over the view, or with `in_mask` inside the object's
mask, as the cascade decodes) scored by the Jacquard metric in the resized image (IoU
and angle do not change under the crop and the uniform resize). Written: `metrics.json`,
`per_image.jsonl` (rectangles in the original image's pixels) and `overlays/*.png` for the
first images (network input, quality, angle, width; prediction red, ground truth green).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np
import torch

from ssargsim.datasets.cornell import list_cornell_samples, load_cornell_sample
from ssargsim.datasets.jacquard import list_jacquard_samples, load_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import ConfigError, InputError, MissingDataError
from ssargsim.perception.captions import caption
from ssargsim.perception.grasping.config import DecodeConfig
from ssargsim.perception.grasping.decoding import decode_grasps
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.metrics import JacquardCriterion, correct_predictions
from ssargsim.perception.structures import GraspRectangles, iou, pairwise_iou
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.training.argnet import resized_grasps

_PREDICTED = (0, 0, 255)  # BGR red
_TRUTH = (0, 200, 0)  # BGR green


@dataclass(frozen=True)
class EvalConfig:
    """How images are scored and how many overlays are drawn."""

    overlays: int = 12
    """Overlay PNGs for the first this many scored images (0: none)."""
    depth: str | None = None
    """Jacquard-format depth: `stereo`, `perfect`, or None for the checkpoint's training depth."""
    threads: int = 2
    separate: bool = False
    """Apply Algorithm 1 with the sample's object mask before the network (as the cascade feeds it);
    for real Jacquard images, whose background is not flattened. Samples without a mask (Cornell)
    are fed as they are."""
    in_mask: bool = False
    """Take the best grasp inside the sample's object mask (in the network's view), as the
    cascade takes it inside the target's mask; False: over the whole view, as Jacquard's metric
    is usually reported. Samples without a mask (Cornell) are decoded over the whole view."""
    criterion: JacquardCriterion = field(default_factory=JacquardCriterion)
    decode: DecodeConfig = field(default_factory=DecodeConfig)

    def __post_init__(self) -> None:
        if isinstance(self.overlays, bool) or not isinstance(self.overlays, int) or self.overlays < 0:
            raise ConfigError(f"EvalConfig.overlays = {self.overlays!r}; it must be an integer >= 0")
        if isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1:
            raise ConfigError(f"EvalConfig.threads = {self.threads!r}; it must be an integer >= 1")
        if self.depth not in (None, "stereo", "perfect"):
            raise ConfigError(f"EvalConfig.depth = {self.depth!r}; use 'stereo', 'perfect' or None")


def find_samples(data: Path) -> tuple[str, list[Path]]:
    """The format (`simulated`, `jacquard` or `cornell`) and sample prefixes of a folder (recursive)."""
    data = Path(data)
    if not data.is_dir():
        raise MissingDataError(f"{data}: no such data folder")
    jacquard, cornell = list_jacquard_samples(data), list_cornell_samples(data)
    if jacquard and cornell:
        raise InputError(f"{data} holds both Jacquard-format and Cornell samples; give a folder of one kind")
    if cornell:
        return "cornell", cornell
    if not jacquard:
        raise MissingDataError(f"{data}: no Jacquard-format (*_grasps.txt) or Cornell (pcd*cpos.txt) samples")
    simulated = any((folder / "dataset.json").is_file() for folder in (data, data.parent))
    return ("simulated" if simulated else "jacquard"), jacquard


def original_grasps(grasps: GraspRectangles, shape: tuple[int, int], size: int) -> GraspRectangles:
    """Rectangles of the network input (`size` px) back in the (H, W) image: `resized_grasps` inverted."""
    view = SquareView.centred(shape, size)
    return GraspRectangles(view.to_frame(grasps.centers), grasps.angles, grasps.openings * view.scale,
                           grasps.jaw_sizes * view.scale)


def view_mask(mask: np.ndarray, size: int) -> np.ndarray:
    """An (H, W) bool mask in the network's view: the centred square crop resized to `size`
    (pixel centres sampled), as `GraspNetwork.inputs` makes the depth's."""
    return SquareView.centred(mask.shape, size).crop(mask)


def best_iou(prediction: GraspRectangles, truth: GraspRectangles, criterion: JacquardCriterion) -> float:
    """The highest IoU of one prediction with any ground truth, its jaw size drawn by the criterion's rule."""
    if criterion.jaw_rule == "ground_truth":
        repeated = prediction[np.zeros(len(truth), dtype=int)].with_jaw_sizes(truth.jaw_sizes)
        return float(iou(repeated, truth).max())
    drawn = prediction.with_jaw_sizes(prediction.openings / 2) if criterion.jaw_rule == "half_opening" else prediction
    return float(pairwise_iou(drawn, truth).max())


def _load(fmt: str, prefix: Path, depth: str) -> GraspSample:
    return load_cornell_sample(prefix) if fmt == "cornell" else load_jacquard_sample(prefix, depth=depth)


def _rectangle_record(grasps: GraspRectangles, quality: float) -> dict:
    (x, y), = grasps.centers
    return {"x": float(x), "y": float(y), "angle_deg": math.degrees(float(grasps.angles[0])),
            "opening": float(grasps.openings[0]), "jaw_size": float(grasps.jaw_sizes[0]), "quality": quality}


def _colour(values: np.ndarray, low: float, high: float, colormap: int) -> np.ndarray:
    scaled = np.clip((values - low) / max(high - low, 1e-9), 0.0, 1.0)
    return cv2.applyColorMap((255 * scaled).astype(np.uint8), colormap)


def _draw(panel: np.ndarray, grasps: GraspRectangles, colour: tuple[int, int, int], thickness: int) -> None:
    for corners, center in zip(grasps.corners(), grasps.centers):
        cv2.polylines(panel, [np.round(corners).astype(np.int32)], True, colour, thickness, cv2.LINE_AA)
        cv2.circle(panel, tuple(int(v) for v in np.round(center)), thickness, colour, -1, cv2.LINE_AA)


def overlay(image: np.ndarray, maps: GraspMaps, prediction: GraspRectangles, truth: GraspRectangles,
            title: str, criterion: JacquardCriterion, decode: DecodeConfig) -> np.ndarray:
    """(S, 4 S, 3) BGR: network input (min to max), quality [0, 1], angle (-90, 90] deg, width (px), with the
    predicted rectangle (red, jaw by the criterion's rule) on each and the ground truth (green)
    on the input."""
    quality, cos, sin, width = (m[0, 0].numpy() for m in maps)
    width_px = np.clip(width, 0.0, None) * decode.width_scale
    panels = [
        _colour(image, float(image.min()), float(image.max()), cv2.COLORMAP_BONE),
        _colour(quality, 0.0, 1.0, cv2.COLORMAP_VIRIDIS),
        _colour(0.5 * np.arctan2(sin, cos), -math.pi / 2, math.pi / 2, cv2.COLORMAP_TWILIGHT),
        _colour(width_px, 0.0, max(float(width_px.max()), 1.0), cv2.COLORMAP_VIRIDIS),
    ]
    _draw(panels[0], truth, _TRUTH, 1)
    if len(prediction) and criterion.jaw_rule == "half_opening":
        prediction = prediction.with_jaw_sizes(prediction.openings / 2)
    labels = ("depth", "quality", "angle", f"width <= {width_px.max():.0f} px")
    for k, (panel, label) in enumerate(zip(panels, labels)):
        _draw(panel, prediction, _PREDICTED, 2)
        panels[k] = caption(panel, label)
    panels[0] = caption(panels[0], title, at="bottom")
    return np.concatenate(panels, axis=1)


def evaluate_folder(checkpoint: GraspNetwork, data: Path, out: Path, config: EvalConfig = EvalConfig()) -> dict:
    """Scores every labelled image under `data`; writes metrics.json, per_image.jsonl, overlays/ to
    `out` (created only once every image is scored) and returns the metrics."""
    data, out = Path(data), Path(out)
    fmt, prefixes = find_samples(data)
    torch.set_num_threads(config.threads)
    size = checkpoint.size
    depth = config.depth or checkpoint.depth
    start = time.monotonic()
    records: list[dict] = []
    pictures: dict[str, np.ndarray] = {}
    for prefix in prefixes:
        sample = _load(fmt, prefix, depth)
        if len(sample.grasps) == 0:
            continue  # Jacquard's metric needs at least one labelled grasp
        depth_map = sample.depth
        if config.separate and sample.mask is not None and (sample.mask & (sample.depth > 0)).any():
            depth_map = separate_target(sample.mask & (sample.depth > 0), sample.depth)  # Algorithm 1
        if checkpoint.takes_mask and sample.mask is None:
            raise MissingDataError(f"{prefix}: no object mask, and {checkpoint.path} takes the target's mask "
                                   "as a second channel (Cornell samples have none)")
        inputs = checkpoint.inputs(depth_map, sample.mask)
        image = inputs[0]
        truth = resized_grasps(sample.grasps, sample.shape, size)
        maps = checkpoint.predict(torch.from_numpy(inputs)[None])
        mask = view_mask(sample.mask, size) if config.in_mask and sample.mask is not None else None
        peaks = decode_grasps(maps, config.decode, mask=mask if mask is not None and mask.any() else None)
        prediction = peaks.rectangles()[:1]
        correct = bool(correct_predictions(prediction, truth, config.criterion)[0]) if len(prediction) else False
        name = str(prefix.relative_to(data)) if prefix != data else prefix.name
        records.append({
            "name": name, "correct": correct,
            "predicted": _rectangle_record(original_grasps(prediction, sample.shape, size), float(peaks.qualities[0]))
            if len(prediction) else None,
            "best_iou": best_iou(prediction, truth, config.criterion) if len(prediction) else None,
            "n_ground_truth": len(truth),
        })
        if len(pictures) < config.overlays:
            title = f"{sample.name} {'correct' if correct else 'wrong'}"
            pictures[f"{len(pictures):03d}_{sample.name}.png"] = overlay(
                image, maps, prediction, truth, title, config.criterion, config.decode)
    if not records:
        raise MissingDataError(f"{data}: no sample has a ground-truth rectangle to score against")
    hits = sum(r["correct"] for r in records)
    metrics = {
        "accuracy": hits / len(records), "n_images": len(records), "n_correct": hits,
        "n_unlabelled": len(prefixes) - len(records),
        "model": checkpoint.name, "data": {"path": str(data), "format": fmt},
        "weights": str(checkpoint.path), "step": checkpoint.step, "parameters": checkpoint.parameters,
        "size": size, "depth": None if fmt == "cornell" else depth, "separated": config.separate,
        "in_mask": config.in_mask,
        "criterion": asdict(config.criterion) | {"max_angle_difference_deg": math.degrees(
            config.criterion.max_angle_difference)},
        "decode": asdict(config.decode), "train_config": checkpoint.training,
        "seconds": time.monotonic() - start,
    }
    (out / "overlays").mkdir(parents=True, exist_ok=True)
    for file_name, picture in pictures.items():
        if not cv2.imwrite(str(out / "overlays" / file_name), picture):
            raise InputError(f"{out / 'overlays' / file_name}: OpenCV could not write this image")
    (out / "per_image.jsonl").write_text("".join(json.dumps(r) + "\n" for r in records))
    (out / "metrics.json").write_text(json.dumps(metrics, indent=1))
    return metrics
