"""A square region of an image resampled to a network's input side, and the mapping between the
two pixel grids.

Pixel coordinates are (u, v) = (column, row), x right, y down, with pixel centres at integers.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ssargsim.errors import InputError


@dataclass(frozen=True)
class SquareView:
    """A square region of the frame, `side` px from (u0, v0), resampled to `size` x `size`."""

    u0: int
    v0: int
    side: int
    size: int = 240

    def __post_init__(self) -> None:
        if self.side < 1 or self.size < 1 or self.u0 < 0 or self.v0 < 0:
            raise InputError(f"a view needs side, size >= 1 and a non-negative origin, got {self}")

    @classmethod
    def centred(cls, shape: tuple[int, int], size: int) -> SquareView:
        """The largest square centred in an (H, W) image, resampled to `size` x `size`."""
        h, w = shape
        side = min(h, w)
        return cls((w - side) // 2, (h - side) // 2, side, size)

    @property
    def scale(self) -> float:
        """Frame pixels per view pixel."""
        return self.side / self.size

    def crop(self, image: np.ndarray, interpolation: int = cv2.INTER_AREA) -> np.ndarray:
        """The view of a frame image (H, W[, C]): crop, then resize (area averaging by default;
        cv2.INTER_NEAREST_EXACT, which samples pixel centres, for ids; bool masks use it)."""
        h, w = image.shape[:2]
        if self.u0 + self.side > w or self.v0 + self.side > h:
            raise InputError(f"{self} does not fit a {w} x {h} image")
        patch = image[self.v0 : self.v0 + self.side, self.u0 : self.u0 + self.side]
        if patch.dtype == bool:
            patch = patch.astype(np.uint8)
            return cv2.resize(patch, (self.size, self.size), interpolation=cv2.INTER_NEAREST_EXACT).astype(bool)
        return cv2.resize(patch, (self.size, self.size), interpolation=interpolation)

    def to_frame(self, uv: np.ndarray) -> np.ndarray:
        """View pixels (N, 2) -> frame pixels (N, 2)."""
        uv = np.asarray(uv, dtype=float)
        return (uv + 0.5) * self.scale - 0.5 + np.array([self.u0, self.v0])

    def to_view(self, uv: np.ndarray) -> np.ndarray:
        """Frame pixels (N, 2) -> view pixels (N, 2)."""
        uv = np.asarray(uv, dtype=float)
        return (uv - np.array([self.u0, self.v0]) + 0.5) / self.scale - 0.5
