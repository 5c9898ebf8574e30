"""Grasp-network weights on disk: what a training checkpoint holds and a planner loads.

A file (torch.save) holds `network` (`kind`: argnet or grconvnet, `config`: the network's config
fields), `size` (input side, px), `depth` (the depth it learnt from: stereo or perfect), `model`
(the state dict) and anything else its writer adds (a training run's optimiser and `config`).
`export_grasp_network` writes the small shipped form (`ssargsim.perception.weights_file`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ssargsim.errors import InputError
from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.grasping.inputs import network_inputs
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.networks import build_network, count_parameters
from ssargsim.perception.precision import as_float32, check_precision, inference
from ssargsim.perception.weights_file import read_network_file, resolve_shipped, write_shipped

_KINDS = {"argnet": ArgNetConfig, "grconvnet": GRConvNetConfig}
SHIPPED = ("argnet", "baseline", "grconvnet", "argnet_object", "argnet_tools5k", "grconvnet_tools5k",
           "argnet_mask_tools5k", "baseline_mask_tools5k")
"""The networks shipped in assets/weights/ (`<name>.pt`, each with a model card `<name>.md`)."""


def resolve_weights(text: str) -> Path:
    """The file of `--weights`: a shipped name (one of SHIPPED, each described by its model card
    assets/weights/<name>.md; `default` is argnet) or a path."""
    return resolve_shipped(text, SHIPPED, "argnet", "ssargsim train argnet")


@dataclass(frozen=True, eq=False)
class GraspNetwork:
    """A trained grasp network in eval mode (channels_last) and how to feed it."""

    model: nn.Module
    config: ArgNetConfig | GRConvNetConfig
    size: int
    """Input side (px): maps are resized to size x size."""
    depth: str
    """The depth it was trained on: `stereo` (D435i noise) or `perfect`."""
    step: int
    parameters: int
    path: Path | None = None
    training: dict = field(default_factory=dict)
    """The training run's configuration (TrainConfig fields), {} if the file does not say."""
    view: str = "workspace"
    """The view it learnt from: `workspace` (the paper's) or `object` (a square around each target)."""
    object_view_m: float | None = None
    """The side of the object view (m), for `view == "object"`."""
    metadata: dict = field(default_factory=dict)
    """What the exporter added (data, metrics, command)."""
    precision: str = "float32"
    """Inference precision (`ssargsim.perception.precision`): float32, or bfloat16 autocast."""

    def __post_init__(self) -> None:
        check_precision(self.precision)

    @property
    def name(self) -> str:
        """`argnet`, `baseline` (ARG-Net without CBAM) or `grconvnet`."""
        if isinstance(self.config, GRConvNetConfig):
            return "grconvnet"
        return "argnet" if self.config.attention else "baseline"

    def predict(self, images: torch.Tensor) -> GraspMaps:
        """The four maps of a batch of network inputs (B, C, size, size), in inference mode."""
        self.model.eval()
        with inference(self.precision):
            maps = self.model(images.contiguous(memory_format=torch.channels_last))
        return GraspMaps(*(as_float32(m) for m in maps))

    @property
    def takes_mask(self) -> bool:
        """Whether the network takes the target's mask as a second input channel."""
        return self.config.input_channels == 2

    def inputs(self, depth: np.ndarray, mask: np.ndarray | None = None) -> np.ndarray:
        """The (C, size, size) input of a single-target depth map (m, 0 = invalid) and, for a
        network that takes it, the target's (H, W) bool mask in the same pixels."""
        if self.config.input_channels not in (1, 2):
            raise InputError(f"{self.path}: a network of {self.config.input_channels} input channels takes "
                             "RGB-D, which this project does not feed; use a depth (1) or depth + mask (2) network")
        if self.takes_mask and mask is None:
            raise InputError(f"{self.path} was trained with the target's mask as a second channel; pass the "
                             "mask (a whole-scene planner cannot use this network)")
        return network_inputs(depth, self.size, mask if self.takes_mask else None)

    def maps(self, depth: np.ndarray, mask: np.ndarray | None = None) -> GraspMaps:
        """The maps (1, 1, size, size) of one single-target depth map (m, 0 = invalid); `mask`,
        the target's (H, W) bool mask, is used by a network that takes it and ignored otherwise."""
        return self.predict(torch.from_numpy(self.inputs(depth, mask))[None])


def network_record(config: ArgNetConfig | GRConvNetConfig, size: int, depth: str, view: str = "workspace",
                   object_view_m: float | None = None) -> dict:
    """The `network`, `size`, `depth` and `view` entries of a weights file."""
    kind = "grconvnet" if isinstance(config, GRConvNetConfig) else "argnet"
    return {"network": {"kind": kind, "config": asdict(config)}, "size": int(size), "depth": depth,
            "view": {"kind": view, "side_m": object_view_m if view == "object" else None}}


def load_grasp_network(path: Path | str, precision: str = "float32") -> GraspNetwork:
    """The network of a weights file (a training checkpoint or an exported file), run at
    `precision` (float32 or bfloat16)."""
    path = Path(path)
    state = read_network_file(path)
    try:
        network = state["network"]
        config = _KINDS[network["kind"]](**network["config"])
        model = build_network(config)
        model.load_state_dict(state["model"])
        size, depth, step = int(state["size"]), str(state["depth"]), int(state.get("step", 0))
        view = dict(state.get("view") or {"kind": "workspace"})  # files before the object view: the paper's
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        why = f"missing key {error}" if isinstance(error, KeyError) else f"{type(error).__name__}: {error}"
        raise InputError(f"{path} is not a grasp-network file ({why.splitlines()[0]})") from None
    model = model.eval().to(memory_format=torch.channels_last)
    return GraspNetwork(model, config, size, depth, step, count_parameters(model), path,
                        dict(state.get("config") or {}), view["kind"], view.get("side_m"),
                        dict(state.get("metadata") or {}), precision)


def export_grasp_network(checkpoint: Path | str, out: Path | str, metadata: dict | None = None) -> Path:
    """Writes the shipped form of a checkpoint to `out` (atomically): the weights (float32), the
    network record, the step, the training `config` and `metadata`. Returns `out`."""
    load_grasp_network(checkpoint)  # a file that does not load is not exported
    return write_shipped(read_network_file(checkpoint), ("network", "size", "depth", "view"), out, metadata)
