"""Captions on pictures: white text on a darkened box, legible at any size and on any background
(white depth maps included), where a dark rim of the glyphs' own strokes smears small text."""

from __future__ import annotations

from typing import Literal

import cv2
import numpy as np

from ssargsim.errors import InputError


def caption(image: np.ndarray, text: str, at: Literal["top", "bottom"] = "top") -> np.ndarray:
    """A copy of `image` ((H, W, 3) uint8, RGB or BGR) with `text` at its top or bottom left.

    The font scales with the height (1.1 at 720 px, at least 0.4); the box behind the text is the
    image darkened to 40 %.
    """
    if image.ndim != 3 or image.shape[2] != 3 or image.dtype != np.uint8:
        raise InputError(f"caption: need an (H, W, 3) uint8 image, got {image.shape} {image.dtype}")
    if at not in ("top", "bottom"):
        raise InputError(f"caption: at must be 'top' or 'bottom', got {at!r}")
    picture = image.copy()
    scale = picture.shape[0] / 720
    font_scale, line = max(1.1 * scale, 0.4), max(1, round(2 * scale))
    (width, height), baseline = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, font_scale, line)
    pad = max(2, round(6 * scale))
    box_height = height + baseline + 2 * pad
    top = 0 if at == "top" else max(picture.shape[0] - box_height, 0)
    box = picture[top:top + box_height, :width + 2 * pad]
    box[:] = (0.4 * box).astype(np.uint8)  # a view: darkens the picture in place
    cv2.putText(picture, text, (pad, top + pad + height), cv2.FONT_HERSHEY_SIMPLEX, font_scale, (255, 255, 255),
                line, cv2.LINE_AA)
    return picture
