"""The cascade's ground-truth-mask ceiling with ARG-Net fed the target's mask (`argnet_mask_tools5k`)
in place of the default `argnet`: the mask channel without SS-Net's errors in it."""
from ssargsim.planning.ssargnet.planner import OracleMasksPlanner


class MaskInputOracleMasks(OracleMasksPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_mask_tools5k", **kwargs)
