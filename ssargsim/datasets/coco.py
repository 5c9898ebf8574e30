"""COCO instance segmentation on disk: colour and depth images, one COCO JSON per part.

A data set folder holds
  <part>/<stem>_rgb.png       8-bit RGB, the full camera frame (pixels)
  <part>/<stem>_depth.png     16-bit depth in millimetres (`DEPTH_SCALE` metres a unit), 0 = invalid
  annotations/<part>.json     COCO: `images`, `annotations`, `categories` (one: "object", id 1)
Each annotation is the visible part of one object: an RLE mask (pycocotools), its `bbox`
[x, y, width, height] and `area` in pixels, `iscrowd` 0, and the object's `object_id` (its id in
the scene) and `object_name`. An image record names its `depth_file` beside `file_name` (both
relative to the folder) and may carry more fields (scene, arrangement, split, K, T_base_camera).
Ids are 1, 2, ... in the order written (pycocotools reads an id 0 as "unmatched").
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from pycocotools import mask as mask_utils

from ssargsim.datasets.files import read_rgb, require, write_image
from ssargsim.errors import InputError, MissingDataError
from ssargsim.sim.meshes import atomic_write

CATEGORY = {"id": 1, "name": "object", "supercategory": "object"}
DEPTH_SCALE = 0.001
"""Metres per unit of the 16-bit depth PNGs."""
ANNOTATIONS_DIR = "annotations"


def encode_mask(mask: np.ndarray) -> dict:
    """COCO RLE of an (H, W) bool mask, its counts as text (JSON-ready)."""
    rle = mask_utils.encode(np.asfortranarray(mask, dtype=np.uint8))
    return {"size": [int(v) for v in rle["size"]], "counts": rle["counts"].decode("ascii")}


def decode_mask(rle: dict) -> np.ndarray:
    """(H, W) bool mask of a COCO RLE (counts as text or bytes)."""
    counts = rle["counts"]
    return mask_utils.decode({"size": rle["size"], "counts": counts.encode("ascii") if isinstance(counts, str) else counts}) > 0


def instance_annotations(segmentation: np.ndarray, names: Sequence[str], min_pixels: int = 1) -> list[dict]:
    """Annotations (without ids) of the visible objects of an instance image: int ids 1..N, where
    object k is `names[k - 1]`, 0 elsewhere; objects showing fewer than `min_pixels` are left out."""
    if segmentation.ndim != 2 or (segmentation.size and (segmentation.min() < 0 or segmentation.max() > len(names))):
        raise InputError(f"segmentation must be (H, W) ids in 0..{len(names)} (one name per object); "
                         f"got shape {segmentation.shape}")
    annotations = []
    for object_id in range(1, len(names) + 1):
        mask = segmentation == object_id
        if int(mask.sum()) < max(1, min_pixels):
            continue
        rle = encode_mask(mask)
        coded = {"size": rle["size"], "counts": rle["counts"].encode("ascii")}
        annotations.append({
            "category_id": CATEGORY["id"], "segmentation": rle, "area": int(mask_utils.area(coded)),
            "bbox": [float(v) for v in mask_utils.toBbox(coded)], "iscrowd": 0,
            "object_id": object_id, "object_name": names[object_id - 1],
        })
    return annotations


def write_depth_png(path: Path, depth: np.ndarray) -> None:
    """(H, W) depth in metres as a 16-bit PNG of millimetres (0 stays invalid, beyond 65.5 m clipped)."""
    units = np.clip(np.round(np.nan_to_num(depth, nan=0.0) / DEPTH_SCALE), 0, np.iinfo(np.uint16).max)
    write_image(path, units.astype(np.uint16))


def read_depth_png(path: Path) -> np.ndarray:
    """(H, W) float32 metres from a 16-bit depth PNG (0 = invalid)."""
    image = cv2.imread(str(require(path)), cv2.IMREAD_UNCHANGED)
    if image is None or image.dtype != np.uint16 or image.ndim != 2:
        raise InputError(f"{path}: not a single-channel 16-bit depth PNG")
    return image.astype(np.float32) * np.float32(DEPTH_SCALE)


def write_frame(root: Path, part: str, stem: str, rgb: np.ndarray, depth: np.ndarray) -> dict:
    """Writes `<part>/<stem>_rgb.png` and `_depth.png` (depth in metres) under `root`; the image
    record's file fields, size (pixels) and depth scale."""
    if rgb.shape[:2] != depth.shape or rgb.ndim != 3:
        raise InputError(f"rgb {rgb.shape} and depth {depth.shape} must be (H, W, 3) and (H, W)")
    files = {"file_name": f"{part}/{stem}_rgb.png", "depth_file": f"{part}/{stem}_depth.png"}
    write_image(Path(root) / files["file_name"], rgb)
    write_depth_png(Path(root) / files["depth_file"], depth)
    return files | {"width": int(rgb.shape[1]), "height": int(rgb.shape[0]), "depth_scale_m": DEPTH_SCALE}


def annotations_path(root: Path, part: str) -> Path:
    return Path(root) / ANNOTATIONS_DIR / f"{part}.json"


def write_coco(path: Path, frames: Sequence[tuple[dict, Sequence[dict]]], info: dict | None = None) -> None:
    """Writes one COCO JSON (atomically) from (image record, its annotations) pairs, giving image
    and annotation ids 1, 2, ... in order."""
    images, annotations = [], []
    for image_id, (image, image_annotations) in enumerate(frames, start=1):
        images.append({"id": image_id, **image})
        for annotation in image_annotations:
            annotations.append({"id": len(annotations) + 1, "image_id": image_id, **annotation})
    coco = {"info": info or {}, "images": images, "annotations": annotations, "categories": [CATEGORY]}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, json.dumps(coco).encode())


@dataclass(frozen=True)
class SegmentationSample:
    """One image for training: the full frame and its instances (pixels, the camera's grid)."""

    rgb: np.ndarray
    """uint8 (H, W, 3)."""
    depth: np.ndarray
    """float32 (H, W) metres, 0 = invalid (the D435i robust depth)."""
    masks: np.ndarray
    """bool (N, H, W): the visible part of each object."""
    boxes: np.ndarray
    """float32 (N, 4) x0, y0, x1, y1 pixels (COCO's x, y, width, height, corner to corner)."""
    image: dict
    """The COCO image record (id, files, scene, arrangement, split, ...)."""
    annotations: tuple[dict, ...]


class CocoSegmentation:
    """The images of one part of a COCO data set folder (`annotations/<part>.json`), read lazily."""

    def __init__(self, root: Path, part: str):
        self.root = Path(root)
        path = annotations_path(self.root, part)
        if not path.is_file():
            found = sorted(p.stem for p in (self.root / ANNOTATIONS_DIR).glob("*.json"))
            raise MissingDataError(f"no COCO file {path} (parts here: {found or 'none'}); make the data with "
                                   "`ssargsim data segmentation ... --out` this folder")
        try:
            coco = json.loads(path.read_text())
            self.images = list(coco["images"])
            by_image: dict[int, list[dict]] = {image["id"]: [] for image in self.images}
            for annotation in coco["annotations"]:
                by_image[annotation["image_id"]].append(annotation)
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise InputError(f"{path}: not a COCO instances file ({type(error).__name__}: {error})") from None
        self.path = path
        self._annotations = by_image

    def __len__(self) -> int:
        return len(self.images)

    def __getitem__(self, index: int) -> SegmentationSample:
        image = self.images[index]
        annotations = tuple(self._annotations[image["id"]])
        rgb = read_rgb(self.root / image["file_name"])
        depth = read_depth_png(self.root / image["depth_file"])
        h, w = depth.shape
        if rgb.shape[:2] != (h, w) or (image["height"], image["width"]) != (h, w):
            raise InputError(f"{self.path}: image {image['id']} is {image['width']} x {image['height']} but its files "
                             f"are {rgb.shape[1]} x {rgb.shape[0]} (rgb) and {w} x {h} (depth)")
        masks = np.stack([decode_mask(a["segmentation"]) for a in annotations]) if annotations else np.zeros((0, h, w), bool)
        xywh = np.array([a["bbox"] for a in annotations], dtype=np.float32).reshape(-1, 4)
        boxes = np.concatenate([xywh[:, :2], xywh[:, :2] + xywh[:, 2:]], axis=1)
        return SegmentationSample(rgb, depth, masks, boxes, image, annotations)
