"""Perception data structures: grasp rectangles, boxes, instance masks, instances and square views
in the image plane.

The names below load on first use (PEP 562): grasp rectangles need only numpy and OpenCV, so the
simulated grasp data, which renders with EGL, never imports torch through them (boxes do).
"""

from importlib import import_module

_EXPORTS = {
    "Boxes": "boxes", "BitMasks": "masks", "Instances": "instances",
    "GraspRectangles": "grasp_rectangles", "angle_difference": "grasp_rectangles", "iou": "grasp_rectangles",
    "pairwise_iou": "grasp_rectangles", "wrap_angle": "grasp_rectangles", "SquareView": "square_view",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
