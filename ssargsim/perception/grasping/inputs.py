"""The grasp networks' input: a depth map (m) as the (size, size) image they are trained on.

The centred square of the map, resized to `size` x `size`, normalised to [-1, 1] as the paper
states (Sec. III-C): min-max over the valid pixels, nearest -1, farthest +1; invalid pixels +1.
(GR-ConvNet's depth-minus-mean in metres leaves an Algorithm 1 map within a few centimetres of 0:
a 12-minute run learnt nothing from it.)
"""

from __future__ import annotations

import cv2
import numpy as np

from ssargsim.perception.structures.square_view import SquareView


def network_input(depth: np.ndarray, size: int) -> tuple[np.ndarray, float]:
    """(size, size) float32 input from a depth map (m, 0 = invalid), and the resize factor."""
    view = SquareView.centred(depth.shape, size)
    scale = 1.0 / view.scale
    resized = view.crop(depth, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_LINEAR)
    valid = resized > 0
    if not valid.any():
        return np.ones((size, size), np.float32), scale
    near, far = float(resized[valid].min()), float(resized[valid].max())
    scaled = 2.0 * (resized - near) / max(far - near, 1e-6) - 1.0  # Sec. III-C: depth normalised to [-1, 1]
    return np.where(valid, scaled, 1.0).astype(np.float32), scale
