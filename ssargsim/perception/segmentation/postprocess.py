"""From a network's detections at network resolution to instances in full-frame pixels."""

from __future__ import annotations

import cv2
import numpy as np
import torch

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.inputs import Window
from ssargsim.perception.structures import BitMasks, Boxes, Instances


def frame_instances(detections: dict[str, torch.Tensor], window: Window, frame_size: tuple[int, int],
                    score_threshold: float = 0.5, mask_threshold: float = 0.5) -> Instances:
    """One image's detections -> Instances of the frame, best score first.

    detections: what a model returns in eval mode for one network input, i.e. `window` of a
    frame_size = (width, height) frame resized to W_n x H_n: "boxes" (N, 4) xyxy and "masks"
    (N, 1, H_n, W_n) probabilities in network-input px, "scores" (N,), "labels" (N,).
    Kept: scores >= score_threshold. Boxes become frame px; a mask is its probabilities resampled
    bilinearly to the window's frame pixels (as cv2.resize would), > mask_threshold, and False
    outside the window: (N, frame height, frame width) bool.
    """
    missing = {"boxes", "scores", "labels", "masks"} - set(detections)
    if missing:
        raise InputError(f"frame_instances: the detections lack {sorted(missing)}; pass one image's output of "
                         f"a model in eval mode")
    frame_width, frame_height = frame_size
    window.check_inside(frame_width, frame_height)
    scores = detections["scores"].detach().cpu().numpy()
    keep = np.flatnonzero(scores >= score_threshold)
    keep = keep[np.argsort(-scores[keep], kind="stable")]
    probabilities = detections["masks"].detach().cpu().numpy()
    net_height, net_width = probabilities.shape[-2:]
    sx, sy = window.width / net_width, window.height / net_height  # frame px per network px
    boxes = detections["boxes"].detach().cpu().numpy()[keep] * [sx, sy, sx, sy] + [window.u0, window.v0] * 2
    masks = np.zeros((len(keep), frame_height, frame_width), bool)
    for mask, index in zip(masks, keep):
        probability = np.asarray(probabilities[index, 0], dtype=np.float32)
        region = _support(probability, sx, sy, window)
        if region is None:
            continue
        left, top, right, bottom = region
        # window pixel (x, y) samples the network map at ((x + 0.5) / sx - 0.5, (y + 0.5) / sy - 0.5)
        to_network = np.array([[1 / sx, 0, (left + 0.5) / sx - 0.5], [0, 1 / sy, (top + 0.5) / sy - 0.5]])
        patch = cv2.warpAffine(probability, to_network, (right - left, bottom - top),
                               flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)
        mask[window.v0 + top : window.v0 + bottom, window.u0 + left : window.u0 + right] = patch > mask_threshold
    labels = detections["labels"].detach().cpu().numpy()[keep]
    masks.flags.writeable = False  # BitMasks takes a read-only array as it is
    return Instances(BitMasks(masks), Boxes(boxes), scores[keep], labels)


def _support(probability: np.ndarray, sx: float, sy: float, window: Window) -> tuple[int, int, int, int] | None:
    """Window pixels (left, top, right, bottom), exclusive ends, whose samples can be non-zero: the
    non-zero network pixels grown by one, in frame px; None if the map is all zero."""
    rows, cols = np.flatnonzero(probability.any(axis=1)), np.flatnonzero(probability.any(axis=0))
    if rows.size == 0:
        return None
    left, right = max(int(np.floor((cols[0] - 1) * sx)), 0), min(int(np.ceil((cols[-1] + 2) * sx)), window.width)
    top, bottom = max(int(np.floor((rows[0] - 1) * sy)), 0), min(int(np.ceil((rows[-1] + 2) * sy)), window.height)
    return left, top, right, bottom
