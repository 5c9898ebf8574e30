"""Axis-aligned boxes in the image plane, vectorised over N boxes.

Frame: image pixels, x (u) right, y (v) down; pixel (u, v) covers [u, u + 1) x [v, v + 1), so the
box of a single pixel is (u, v, u + 1, v + 1) and the area counts pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torchvision.ops import box_iou

from ssargsim.errors import InputError


@dataclass(frozen=True)
class Boxes:
    """N boxes (N, 4) as (x0, y0, x1, y1) px, x1 >= x0 and y1 >= y0; a read-only float copy."""

    xyxy: np.ndarray

    def __post_init__(self) -> None:
        xyxy = np.array(self.xyxy, dtype=float)
        if xyxy.size == 0:
            xyxy = xyxy.reshape(0, 4)
        if xyxy.ndim != 2 or xyxy.shape[1] != 4:
            raise InputError(f"Boxes: xyxy must have shape (N, 4), got {np.shape(self.xyxy)}")
        if not np.all(np.isfinite(xyxy)):
            raise InputError("Boxes: xyxy must be finite")
        if np.any(xyxy[:, 2:] < xyxy[:, :2]):
            raise InputError("Boxes: every box needs x1 >= x0 and y1 >= y0; give corners as (x0, y0, x1, y1)")
        xyxy.flags.writeable = False
        object.__setattr__(self, "xyxy", xyxy)

    def __len__(self) -> int:
        return len(self.xyxy)

    def __getitem__(self, index: int | slice | np.ndarray) -> Boxes:
        """The boxes selected by an int (kept as one box), a slice, an index or a boolean array."""
        return Boxes(self.xyxy[np.atleast_1d(index) if isinstance(index, int) else index])

    def area(self) -> np.ndarray:
        """(N,) px^2."""
        return (self.xyxy[:, 2] - self.xyxy[:, 0]) * (self.xyxy[:, 3] - self.xyxy[:, 1])

    def iou(self, other: Boxes) -> np.ndarray:
        """(N, M) intersection over union with `other`'s M boxes (torchvision.ops.box_iou); 0 where
        both boxes are empty."""
        if not isinstance(other, Boxes):
            raise InputError(f"Boxes.iou: expected Boxes, got {type(other).__name__}")
        matrix = box_iou(torch.tensor(self.xyxy), torch.tensor(other.xyxy)).numpy()
        return np.nan_to_num(matrix, nan=0.0)
