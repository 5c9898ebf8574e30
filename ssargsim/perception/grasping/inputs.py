"""The grasp networks' input: a depth map (m) as the (size, size) image they are trained on.

The centred square of the map, resized to `size` x `size`, normalised to [-1, 1] as the paper
states (Sec. III-C): min-max over the valid pixels, nearest -1, farthest +1; invalid pixels +1.
(GR-ConvNet's depth-minus-mean in metres leaves an Algorithm 1 map within a few centimetres of 0:
a 12-minute run learnt nothing from it.)

An option beside the paper's input (`ArgNetConfig.input_channels = 2`): the target's mask as a
second channel, -1 on the mask and +1 off it (the sign of the depth channel: near is -1).
Algorithm 1 flattens every pixel of the target deeper than its mean depth, so a blade, a handle
lower than a tool's head or half of a flat box's noisy top vanish from the depth channel; the
mask channel keeps the target's whole visible outline.
"""

from __future__ import annotations

import cv2
import numpy as np

from ssargsim.errors import InputError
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


def mask_input(mask: np.ndarray, size: int) -> np.ndarray:
    """(size, size) float32 mask channel of an (H, W) bool target mask: -1 on it, +1 off it, in the
    same centred square as `network_input` (pixel centres sampled)."""
    inside = SquareView.centred(mask.shape, size).crop(mask.astype(bool))
    return np.where(inside, -1.0, 1.0).astype(np.float32)


def network_inputs(depth: np.ndarray, size: int, mask: np.ndarray | None = None) -> np.ndarray:
    """(C, size, size) float32 input: the depth channel, and the mask channel when `mask` is given."""
    image, _ = network_input(depth, size)
    if mask is None:
        return image[None]
    if mask.shape != depth.shape:
        raise InputError(f"mask {mask.shape} and depth {depth.shape} must have the same shape")
    return np.stack([image, mask_input(mask, size)])
