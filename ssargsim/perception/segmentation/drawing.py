"""Pictures of instance masks like the paper's Fig. 7: masks coloured over the image, and panels
(image, ground truth, prediction) side by side. Images are RGB uint8 (H, W, 3), masks frame px."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np

from ssargsim.errors import InputError
from ssargsim.perception.captions import caption

_GOLDEN = 0.618033988749895


def instance_colours(count: int) -> np.ndarray:
    """(count, 3) uint8 RGB colours, hues spaced by the golden ratio so that neighbours in the list differ."""
    if count == 0:
        return np.zeros((0, 3), np.uint8)
    hues = (np.arange(count) * _GOLDEN % 1.0 * 180).astype(np.uint8)  # OpenCV hue: 0..179
    hsv = np.stack([hues, np.full(count, 220, np.uint8), np.full(count, 255, np.uint8)], axis=1)
    return cv2.cvtColor(hsv[None], cv2.COLOR_HSV2RGB)[0]


def draw_instances(rgb: np.ndarray, masks: np.ndarray, alpha: float = 0.55) -> np.ndarray:
    """A copy of `rgb` with each mask (N, H, W) bool blended in its own colour (`alpha` of it) and
    outlined; the first mask is drawn last, on top (pass instances best score first)."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or masks.ndim != 3 or masks.shape[1:] != rgb.shape[:2]:
        raise InputError(f"draw_instances: need an RGB image (H, W, 3) and masks (N, H, W) of its size; got "
                         f"{rgb.shape} and {masks.shape}")
    picture = rgb.astype(np.float32)
    colours = instance_colours(len(masks))
    outlines = []
    for mask, colour in zip(masks[::-1], colours[::-1]):
        picture[mask] = (1.0 - alpha) * picture[mask] + alpha * colour
        contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        outlines.append((contours, colour))
    picture = np.clip(picture, 0, 255).astype(np.uint8)
    thickness = max(1, round(rgb.shape[0] / 360))
    for contours, colour in outlines:
        cv2.drawContours(picture, contours, -1, tuple(int(c) for c in colour), thickness, cv2.LINE_AA)
    return picture


def side_by_side(images: Sequence[np.ndarray], titles: Sequence[str], height: int | None = None) -> np.ndarray:
    """RGB images of one height (px; resized to `height` if given) in a row, each titled at its top left."""
    if not images or len(images) != len(titles):
        raise InputError(f"side_by_side: need one title per image; got {len(images)} images, {len(titles)} titles")
    panels = []
    for image, title in zip(images, titles):
        if height is not None and image.shape[0] != height:
            width = max(round(image.shape[1] * height / image.shape[0]), 1)
            image = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
        panels.append(caption(np.ascontiguousarray(image), title))
    if len({p.shape[0] for p in panels}) != 1:
        raise InputError(f"side_by_side: images of heights {[p.shape[0] for p in panels]}; give `height`")
    return np.concatenate(panels, axis=1)
