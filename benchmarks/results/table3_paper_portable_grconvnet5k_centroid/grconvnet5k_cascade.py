"""The paper's cascade with the centroid prior (`ss-argnet-centroid`), its grasp stage the GR-ConvNet
trained on the 5,000-sample tools pool (`grconvnet_tools5k`) in place of ARG-Net: the best grasp
network of the Jacquard-style test set, fed the same single-target maps. Not the paper's method."""
from ssargsim.planning.ssargnet.planner import CentroidPlanner


class GRConvNet5kCascade(CentroidPlanner):
    def __init__(self, context=None, **kwargs):
        super().__init__(context, grasp_weights="grconvnet_tools5k", **kwargs)
