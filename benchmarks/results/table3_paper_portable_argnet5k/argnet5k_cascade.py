"""The paper's cascade (`ss-argnet`) with the ARG-Net trained on the 5,000-sample tools pool
(`argnet_tools5k`) in place of the default `argnet`: the paper's method, more training data."""
from ssargsim.planning.ssargnet.planner import SSARGNetPlanner


class ArgNet5kCascade(SSARGNetPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="argnet_tools5k", **kwargs)
