"""The paper's cascade (`ss-argnet`) with the ARG-Net trained on the tools pool with weight averaging."""
from ssargsim.planning.ssargnet.planner import SSARGNetPlanner

WEIGHTS = "/work/data/runs/argnet_tools_ema/last.pt"


class EmaCascade(SSARGNetPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights=WEIGHTS, **kwargs)
