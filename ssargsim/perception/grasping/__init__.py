"""Grasp detection on a single-target depth map: ARG-Net, its Baseline and GR-ConvNet (Sec. III-C),
their smooth-L1 loss (Eq. 8) and the decoding of their four maps into grasps.

The names below load on first use (PEP 562), so importing the torch-free configuration
(`ssargsim.perception.grasping.config`) does not import torch.
"""

from importlib import import_module

_EXPORTS = {
    "CBAM": "cbam", "ChannelAttention": "cbam", "SpatialAttention": "cbam",
    "ArgNetConfig": "config", "DecodeConfig": "config", "GRConvNetConfig": "config", "LossConfig": "config",
    "GraspPeaks": "decoding", "decode_grasps": "decoding",
    "fold_batch_norm": "inference",
    "GraspLoss": "losses", "grasp_loss": "losses",
    "GraspMaps": "maps",
    "ARGNet": "networks", "GRConvNet": "networks", "build_network": "networks", "count_parameters": "networks",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    if name not in _EXPORTS:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"{__name__}.{_EXPORTS[name]}"), name)
