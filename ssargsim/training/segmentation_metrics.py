"""Instance segmentation metrics: the paper's accuracy (mean IoU), recall at IoU 0.5, COCO AP.

Per image, the ground-truth instances and the predictions (masks in the same pixel grid, with
scores) are matched one to one by mask IoU, maximising the total IoU (Hungarian,
`scipy.optimize.linear_sum_assignment`) over the predictions scoring at least `score_threshold`;
a ground-truth instance left unmatched counts IoU 0. `mean_iou` is the mean matched IoU over all
ground-truth instances, `recall_50` the fraction matched at IoU >= 0.5. `ap` (IoU 0.50:0.95) and
`ap50` are COCO's mask AP (pycocotools `COCOeval`, iouType "segm", every prediction, one class).
A metric with nothing to measure (no ground truth) is None.
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from pycocotools import mask as mask_utils
from pycocotools.coco import COCO
from pycocotools.cocoeval import COCOeval
from scipy.optimize import linear_sum_assignment

from ssargsim.datasets.coco import CATEGORY
from ssargsim.errors import InputError


@dataclass(frozen=True)
class ImagePrediction:
    """One image's ground truth and predictions (pixels of one grid) and its grouping keys."""

    gt_masks: np.ndarray
    """bool (N, H, W)."""
    pred_masks: np.ndarray
    """bool (M, H, W)."""
    scores: np.ndarray
    """(M,) confidence of each prediction."""
    keys: Mapping[str, str] = field(default_factory=dict)
    """What the image is grouped by, e.g. {"arrangement": "stacked", "split": "unknown"}."""

    def __post_init__(self) -> None:
        gt, pred, scores = self.gt_masks, self.pred_masks, np.asarray(self.scores)
        if gt.ndim != 3 or pred.ndim != 3 or gt.shape[1:] != pred.shape[1:]:
            raise InputError(f"masks must be (N, H, W) and (M, H, W) of one size; got gt {gt.shape}, predictions {pred.shape}")
        if scores.shape != (pred.shape[0],):
            raise InputError(f"need one score per predicted mask: {pred.shape[0]} masks, scores {scores.shape}")


def _rles(masks: np.ndarray) -> list[dict]:
    return mask_utils.encode(np.asfortranarray(masks.transpose(1, 2, 0), dtype=np.uint8)) if len(masks) else []


def matched_ious(image: ImagePrediction, score_threshold: float = 0.5) -> np.ndarray:
    """(N,) IoU of each ground-truth instance with its one-to-one matched prediction (0 unmatched)."""
    kept = image.pred_masks[np.asarray(image.scores) >= score_threshold]
    result = np.zeros(len(image.gt_masks))
    if len(kept) == 0 or len(result) == 0:
        return result
    iou = np.asarray(mask_utils.iou(_rles(image.gt_masks), _rles(kept), [0] * len(kept)), dtype=float).reshape(len(result), len(kept))
    rows, cols = linear_sum_assignment(iou, maximize=True)
    result[rows] = iou[rows, cols]
    return result


def coco_ap(images: Sequence[ImagePrediction]) -> tuple[float | None, float | None]:
    """COCO mask AP over IoU 0.50:0.95 and AP at IoU 0.50 (None without ground truth)."""
    gt_annotations, detections = [], []
    for image_id, image in enumerate(images, start=1):
        for rle in _rles(image.gt_masks):
            gt_annotations.append({"id": len(gt_annotations) + 1, "image_id": image_id, "category_id": CATEGORY["id"],
                                   "segmentation": rle, "area": float(mask_utils.area(rle)), "iscrowd": 0,
                                   "bbox": mask_utils.toBbox(rle).tolist()})
        for rle, score in zip(_rles(image.pred_masks), np.asarray(image.scores, dtype=float)):
            detections.append({"image_id": image_id, "category_id": CATEGORY["id"], "segmentation": rle,
                               "score": float(score)})
    if not gt_annotations:
        return None, None
    if not detections:
        return 0.0, 0.0
    with contextlib.redirect_stdout(io.StringIO()):  # pycocotools prints its progress
        truth = COCO()
        truth.dataset = {"images": [{"id": i, "height": int(im.gt_masks.shape[1]), "width": int(im.gt_masks.shape[2])}
                                    for i, im in enumerate(images, start=1)],
                         "annotations": gt_annotations, "categories": [CATEGORY]}
        truth.createIndex()
        evaluation = COCOeval(truth, truth.loadRes(detections), iouType="segm")
        evaluation.evaluate()
        evaluation.accumulate()
        evaluation.summarize()
    return float(evaluation.stats[0]), float(evaluation.stats[1])


def segmentation_metrics(images: Sequence[ImagePrediction], score_threshold: float = 0.5) -> dict:
    """`mean_iou`, `recall_50`, `ap`, `ap50` and the counts of images and instances."""
    ious = np.concatenate([matched_ious(image, score_threshold) for image in images]) if images else np.zeros(0)
    ap, ap50 = coco_ap(images)
    return {
        "mean_iou": float(ious.mean()) if len(ious) else None,
        "recall_50": float(np.mean(ious >= 0.5)) if len(ious) else None,
        "ap": ap, "ap50": ap50, "n_images": len(images), "n_instances": int(len(ious)),
    }


def grouped_metrics(images: Sequence[ImagePrediction], by: Sequence[str] = ("arrangement", "split"),
                    score_threshold: float = 0.5) -> dict:
    """{"all": metrics, key: {value: metrics of the images with that value}} for each key of `by`."""
    result: dict = {"all": segmentation_metrics(images, score_threshold)}
    for key in by:
        values = sorted({image.keys[key] for image in images if key in image.keys})
        result[key] = {value: segmentation_metrics([im for im in images if im.keys.get(key) == value], score_threshold)
                       for value in values}
    return result
