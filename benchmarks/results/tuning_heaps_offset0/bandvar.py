"""Experiment-only planners (tuning, not shipped): ss-argnet-plus with height bands of 15, 30 and 50 mm, giving up on a target after one miss, and the fingertips kept off the target's support (seen outside its mask, or in the other masks)."""
from dataclasses import replace

from ssargsim.planning.ssargnet.planner import _PLUS, _ss_argnet

PlusBand15 = _ss_argnet(replace(_PLUS, height_band=0.015))
PlusBand30 = _ss_argnet(replace(_PLUS, height_band=0.03))
PlusBand50 = _ss_argnet(replace(_PLUS, height_band=0.05))
PlusGiveUp1 = _ss_argnet(replace(_PLUS, give_up_after=1))
PlusSupport = _ss_argnet(replace(_PLUS, pose=replace(_PLUS.pose, support_clearance=0.002)))
PlusSupportMargin = _ss_argnet(replace(_PLUS, pose=replace(_PLUS.pose, support_clearance=0.002, support_margin=0.006)))
PlusSupportMasks = _ss_argnet(replace(_PLUS, support_on_masks=True,
                                      pose=replace(_PLUS.pose, support_clearance=0.002, support_margin=0.006)))
