"""Perception data structures: grasp rectangles, boxes, instance masks and instances in the image plane."""

from ssargsim.perception.structures.boxes import Boxes
from ssargsim.perception.structures.grasp_rectangles import (
    GraspRectangles,
    angle_difference,
    iou,
    pairwise_iou,
    wrap_angle,
)
from ssargsim.perception.structures.instances import Instances
from ssargsim.perception.structures.masks import BitMasks

__all__ = ["BitMasks", "Boxes", "GraspRectangles", "Instances", "angle_difference", "iou", "pairwise_iou",
           "wrap_angle"]
