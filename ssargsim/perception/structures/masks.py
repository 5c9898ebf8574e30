"""Binary instance masks of one image, vectorised over N masks.

Frame: image pixels; mask[i, v, u] is pixel (u, v) of the image, row v down, column u right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ssargsim.errors import InputError
from ssargsim.perception.structures.boxes import Boxes


@dataclass(frozen=True)
class BitMasks:
    """N masks (N, H, W) bool of one H x W image; a read-only copy (a read-only bool array is kept
    as it is: frame-sized masks are large)."""

    masks: np.ndarray

    def __post_init__(self) -> None:
        given = self.masks
        if isinstance(given, np.ndarray) and given.dtype == bool and given.ndim == 3 and not given.flags.writeable:
            return
        masks = np.array(given)
        if masks.ndim != 3:
            raise InputError(f"BitMasks: masks must have shape (N, H, W), got {masks.shape}")
        if masks.dtype != bool:
            if not np.isin(masks, (0, 1)).all():
                raise InputError("BitMasks: masks must be boolean (or 0 / 1); threshold probabilities first")
            masks = masks.astype(bool)
        masks.flags.writeable = False
        object.__setattr__(self, "masks", masks)

    def __len__(self) -> int:
        return len(self.masks)

    def __getitem__(self, index: int | slice | np.ndarray) -> BitMasks:
        """The masks selected by an int (kept as one mask), a slice, an index or a boolean array."""
        return BitMasks(self.masks[np.atleast_1d(index) if isinstance(index, int) else index])

    @property
    def image_size(self) -> tuple[int, int]:
        """(H, W) px."""
        return self.masks.shape[1], self.masks.shape[2]

    def area(self) -> np.ndarray:
        """(N,) pixels per mask."""
        return self.masks.sum(axis=(1, 2))

    def iou(self, other: BitMasks) -> np.ndarray:
        """(N, M) intersection over union (pixel counts) with `other`'s M masks of the same image
        size; 0 where both masks are empty."""
        if not isinstance(other, BitMasks):
            raise InputError(f"BitMasks.iou: expected BitMasks, got {type(other).__name__}")
        if other.image_size != self.image_size:
            raise InputError(f"BitMasks.iou: masks of {self.image_size} and {other.image_size} images; "
                             f"compare masks of the same image")
        a = self.masks.reshape(len(self), -1).astype(np.float32)
        b = other.masks.reshape(len(other), -1).astype(np.float32)
        intersection = a @ b.T  # exact: counts below 2**24
        union = self.area()[:, None] + other.area()[None, :] - intersection
        return np.divide(intersection, union, out=np.zeros_like(intersection, dtype=float), where=union > 0)

    def boxes(self) -> Boxes:
        """Tight boxes (x0, y0, x1, y1) px around each mask's pixels; (0, 0, 0, 0) for an empty mask."""
        xyxy = np.zeros((len(self), 4))
        for i, mask in enumerate(self.masks):
            rows, cols = np.flatnonzero(mask.any(axis=1)), np.flatnonzero(mask.any(axis=0))
            if rows.size:
                xyxy[i] = cols[0], rows[0], cols[-1] + 1, rows[-1] + 1
        return Boxes(xyxy)
