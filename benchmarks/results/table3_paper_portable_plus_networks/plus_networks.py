"""`ss-argnet-plus` (not the paper's method) with the 5,000-sample grasp networks in place of the
default `argnet`: does a better-trained network lift the variant whose peaks are checked against
the target's geometry, or its ablation that takes the peaks as they come?
`PlusArgNet5k`: `argnet_tools5k` (depth only, the paper's input); `PlusMaskInput`:
`argnet_mask_tools5k` (the target's mask as a second channel); `PlusUnverifiedMaskInput`:
`ss-argnet-plus-unverified` with `argnet_mask_tools5k`."""
from ssargsim.planning.ssargnet.planner import PlusPlanner, PlusUnverifiedPlanner


class PlusArgNet5k(PlusPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_tools5k", **kwargs)


class PlusMaskInput(PlusPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_mask_tools5k", **kwargs)


class PlusUnverifiedMaskInput(PlusUnverifiedPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_mask_tools5k", **kwargs)
