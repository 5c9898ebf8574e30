"""The cascade of `ss-argnet` with the Baseline (ARG-Net without CBAM) fed the target's mask
(`baseline_mask_tools5k`, 70.7 % on the unknown test set) in place of the default `argnet`: the
rival's network, not the paper's method, with the same masks, strategy and 7-DoF pose."""
from ssargsim.planning.ssargnet.planner import SSARGNetPlanner


class BaselineMaskCascade(SSARGNetPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="baseline_mask_tools5k", **kwargs)
