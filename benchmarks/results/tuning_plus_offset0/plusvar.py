"""Experiment-only planners (not shipped): ss-argnet-plus on other masks."""
from ssargsim.planning.config import CascadeConfig
from ssargsim.planning.observation import Privilege
from ssargsim.planning.ssargnet.planner import _PLUS, CascadePlanner, GroundTruthSegmenter, _ss_argnet


class PlusOracleMasks(CascadePlanner):
    privileges = frozenset({Privilege.GROUND_TRUTH})
    dof = 4

    def __init__(self, context=None, config=_PLUS, grasp_weights="argnet", network=None):
        super().__init__(GroundTruthSegmenter(), context, config, grasp_weights, network)


PlusRGBD = _ss_argnet(_PLUS, segmentation="ssnet_rgbd")
PlusMaskRCNN = _ss_argnet(_PLUS, segmentation="maskrcnn")
PlusRGBDTools = _ss_argnet(_PLUS, segmentation="/work/data/ssnet_rgbd_tools.pt")
RGBDTools = _ss_argnet(CascadeConfig(), segmentation="/work/data/ssnet_rgbd_tools.pt")
PlusMaskRCNNRGBD = _ss_argnet(_PLUS, segmentation="/work/data/runs/maskrcnn_rgbd.pt")
