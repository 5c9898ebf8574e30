"""Grasp-network weights on disk: what a training checkpoint holds and a planner loads.

A file (torch.save) holds `network` (`kind`: argnet or grconvnet, `config`: the network's config
fields), `size` (input side, px), `depth` (the depth it learnt from: stereo or perfect), `model`
(the state dict) and anything else its writer adds (a training run's optimiser and `config`).
`export_grasp_network` writes the small shipped form: the state dict in float16 (half the bytes;
it loads into a float32 model) plus the training configuration and metadata.
"""

from __future__ import annotations

import os
import pickle
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
from torch import nn

from ssargsim.errors import InputError, MissingDataError
from ssargsim.paths import ASSETS_DIR
from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.grasping.inputs import network_input
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.networks import build_network, count_parameters

_KINDS = {"argnet": ArgNetConfig, "grconvnet": GRConvNetConfig}
SHIPPED = ("argnet", "baseline", "grconvnet")
"""The networks shipped in assets/weights/ (`<name>.pt`, each with a model card `<name>.md`)."""


def weights_dir() -> Path:
    """The folder of the shipped weights."""
    return ASSETS_DIR / "weights"


def resolve_weights(text: str) -> Path:
    """The file of `--weights`: a shipped name (argnet, baseline, grconvnet; `default` is argnet)
    or a path."""
    name = "argnet" if text == "default" else text
    if name not in SHIPPED:
        return Path(text)
    path = weights_dir() / f"{name}.pt"
    if not path.is_file():
        raise MissingDataError(f"the shipped {name} weights are missing ({path}); restore them from the repository "
                               "or pass --weights <run>/last.pt from `ssargsim train argnet`")
    return path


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
    metadata: dict = field(default_factory=dict)
    """What the exporter added (data, metrics, command)."""

    @property
    def name(self) -> str:
        """`argnet`, `baseline` (ARG-Net without CBAM) or `grconvnet`."""
        if isinstance(self.config, GRConvNetConfig):
            return "grconvnet"
        return "argnet" if self.config.attention else "baseline"

    def predict(self, images: torch.Tensor) -> GraspMaps:
        """The four maps of a batch of network inputs (B, C, size, size), in inference mode."""
        self.model.eval()
        with torch.inference_mode():
            return self.model(images.contiguous(memory_format=torch.channels_last))

    def maps(self, depth: np.ndarray) -> GraspMaps:
        """The maps (1, 1, size, size) of one single-target depth map (m, 0 = invalid)."""
        image, _ = network_input(depth, self.size)
        return self.predict(torch.from_numpy(image)[None, None])


def network_record(config: ArgNetConfig | GRConvNetConfig, size: int, depth: str) -> dict:
    """The `network`, `size` and `depth` entries of a weights file."""
    kind = "grconvnet" if isinstance(config, GRConvNetConfig) else "argnet"
    return {"network": {"kind": kind, "config": asdict(config)}, "size": int(size), "depth": depth}


def _read(path: Path) -> dict:
    if not path.is_file():
        raise MissingDataError(f"{path}: no such weights file; give a last.pt of `ssargsim train argnet` or a "
                               "file under assets/weights/")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except (OSError, EOFError, pickle.UnpicklingError, RuntimeError) as error:
        raise InputError(f"{path} is not a grasp-network file ({type(error).__name__}: "
                         f"{str(error).splitlines()[0]})") from None
    if not isinstance(state, dict) or "network" not in state or "model" not in state:
        raise InputError(f"{path} is not a grasp-network file (no 'network' and 'model' entries)")
    return state


def load_grasp_network(path: Path | str) -> GraspNetwork:
    """The network of a weights file (a training checkpoint or an exported file)."""
    path = Path(path)
    state = _read(path)
    try:
        network = state["network"]
        config = _KINDS[network["kind"]](**network["config"])
        model = build_network(config)
        model.load_state_dict(state["model"])
        size, depth, step = int(state["size"]), str(state["depth"]), int(state.get("step", 0))
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        why = f"missing key {error}" if isinstance(error, KeyError) else f"{type(error).__name__}: {error}"
        raise InputError(f"{path} is not a grasp-network file ({why.splitlines()[0]})") from None
    model = model.eval().to(memory_format=torch.channels_last)
    return GraspNetwork(model, config, size, depth, step, count_parameters(model), path,
                        dict(state.get("config") or {}), dict(state.get("metadata") or {}))


def export_grasp_network(checkpoint: Path | str, out: Path | str, metadata: dict | None = None) -> Path:
    """Writes the shipped form of a checkpoint to `out` (atomically): float16 weights, the network
    record, the step, the training `config` and `metadata`. Returns `out`."""
    checkpoint, out = Path(checkpoint), Path(out)
    state = _read(checkpoint)
    load_grasp_network(checkpoint)  # a file that does not load is not exported
    shipped = {key: state[key] for key in ("network", "size", "depth", "step", "config", "parameters") if key in state}
    shipped["model"] = {k: v.half() if v.is_floating_point() else v for k, v in state["model"].items()}
    shipped["metadata"] = dict(metadata or {})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    torch.save(shipped, tmp)
    os.replace(tmp, out)
    return out
