"""Proposal generation: anchors and the RPN."""

from ssargsim.perception.segmentation.proposal_generator.anchors import build_anchor_generator
from ssargsim.perception.segmentation.proposal_generator.rpn import build_rpn

__all__ = ["build_anchor_generator", "build_rpn"]
