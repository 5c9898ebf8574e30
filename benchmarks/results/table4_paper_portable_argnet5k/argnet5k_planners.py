"""The paper's cascade and its ground-truth-mask ceiling with the ARG-Net trained on the 5,000-sample
tools pool (`argnet_tools5k`) in place of the default `argnet`."""
from ssargsim.planning.ssargnet.planner import OracleMasksPlanner


class ArgNet5kOracleMasks(OracleMasksPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_tools5k", **kwargs)
