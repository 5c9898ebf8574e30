"""The segmentation networks' input: a window of the camera frame, resized to the network size.

Frame: the camera image (1280x720 for the D435i), pixels, u right, v down. The window is cropped
and resized so that its short side is min_size and its long side at most max_size (a 1280x720
frame or a 16:9 window: 512x288); the networks' outputs are in pixels of that network input and
`postprocess.frame_instances` maps them back. A pixel spans [u, u + 1), so network pixel
coordinate x is frame coordinate u0 + x * width / network_width (cv2.resize's convention).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import torch

from ssargsim.errors import InputError
from ssargsim.perception.segmentation.config import DetectorConfig


@dataclass(frozen=True)
class Window:
    """A crop of the frame: columns u0 .. u0 + width - 1 and rows v0 .. v0 + height - 1 (frame px)."""

    u0: int
    v0: int
    width: int
    height: int

    def __post_init__(self) -> None:
        for name, low in (("u0", 0), ("v0", 0), ("width", 1), ("height", 1)):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < low:
                raise InputError(f"Window.{name} = {value!r}: expected an integer >= {low} (frame px)")

    @classmethod
    def full(cls, frame_width: int, frame_height: int) -> Window:
        """The whole frame."""
        return cls(0, 0, frame_width, frame_height)

    @classmethod
    def centred(cls, frame_width: int, frame_height: int, fraction: float) -> Window:
        """The centred crop keeping `fraction` (0, 1] of the frame's width and height (1: the whole frame)."""
        if not 0.0 < fraction <= 1.0:
            raise InputError(f"Window.centred: fraction = {fraction!r}; expected a number in (0, 1]")
        width, height = max(round(frame_width * fraction), 1), max(round(frame_height * fraction), 1)
        return cls((frame_width - width) // 2, (frame_height - height) // 2, width, height)

    def check_inside(self, frame_width: int, frame_height: int) -> None:
        """InputError unless the window lies inside a frame_width x frame_height frame."""
        if self.u0 + self.width > frame_width or self.v0 + self.height > frame_height:
            raise InputError(f"{self} reaches past the {frame_width} x {frame_height} frame; move or shrink it")

    def network_size(self, config: DetectorConfig) -> tuple[int, int]:
        """(width, height) px of the network input: the window scaled, aspect kept, so that its
        short side is min_size and its long side at most max_size."""
        scale = min(config.min_size / min(self.width, self.height), config.max_size / max(self.width, self.height))
        return max(round(self.width * scale), 1), max(round(self.height * scale), 1)


def network_image(rgb: np.ndarray, depth: np.ndarray | None, window: Window, config: DetectorConfig) -> torch.Tensor:
    """(C, H_n, W_n) float32 network input from a frame: RGB (H, W, 3) uint8 as [0, 1], and for
    RGB-D (depth given, m, 0 = invalid, registered to the RGB) a fourth channel of depth minus the
    window's median valid depth (m; 0 where invalid), so that a camera at another height gives the
    same input; the median is taken on every 4th pixel each way (a full-frame median: 17 ms). Cropped to `window` and resized (INTER_AREA when shrinking) to its network size."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise InputError(f"network_image: expected an RGB frame (H, W, 3) uint8, got {rgb.shape} {rgb.dtype}")
    height, width = rgb.shape[:2]
    window.check_inside(width, height)
    rows = slice(window.v0, window.v0 + window.height)
    cols = slice(window.u0, window.u0 + window.width)
    size = window.network_size(config)
    interpolation = cv2.INTER_AREA if size[0] < window.width else cv2.INTER_LINEAR
    channels = [cv2.resize(rgb[rows, cols], size, interpolation=interpolation).astype(np.float32) / 255.0]
    if depth is not None:
        if depth.shape != (height, width):
            raise InputError(f"network_image: depth is {depth.shape}; expected the RGB frame's {(height, width)}")
        crop = np.asarray(depth[rows, cols], dtype=np.float32)
        relative = crop - _median_depth(crop)
        relative[~(crop > 0)] = 0.0
        channels.append(cv2.resize(relative, size, interpolation=interpolation)[..., None])
    return torch.from_numpy(np.concatenate(channels, axis=2).transpose(2, 0, 1).copy())


def _median_depth(depth: np.ndarray) -> float:
    """Median (m) of the valid depths on every 4th pixel each way; 0 if there is none."""
    sample = depth[::4, ::4]
    valid = sample[sample > 0]
    return float(np.median(valid)) if valid.size else 0.0
