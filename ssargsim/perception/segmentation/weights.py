"""Segmentation-network weights on disk: what `ssargsim train ssnet` checkpoints and a planner loads.

A file (torch.save) holds `network` (`kind`: ssnet or maskrcnn, `config`: the network's config
fields, nested configs as dicts), `window` (the rule picking the frame window the network sees:
`rule` "centred", `fraction` of the frame's width and height kept, and for information the
`frame_size` it was trained on and the `network_size` that gives, px), `input` (rgb or rgbd),
`model` (the state dict), `step`, and what its writer adds (a training run's optimiser and
`config`; an export's `metadata`). `export_segmentation_network` writes the small shipped form:
the state dict in float16 (half the bytes; it loads into a float32 model).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, asdict, dataclass, field, fields, is_dataclass
from pathlib import Path
from typing import TypeVar

import numpy as np
import torch
from torch import nn

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.grasping.networks import count_parameters
from ssargsim.perception.precision import as_float32, check_precision, inference
from ssargsim.perception.segmentation.config import MaskRCNNConfig, SSNetConfig
from ssargsim.perception.segmentation.inputs import Window, network_image
from ssargsim.perception.segmentation.meta_arch import build_maskrcnn, build_ssnet
from ssargsim.perception.segmentation.postprocess import frame_instances
from ssargsim.perception.structures import Instances
from ssargsim.perception.weights_file import read_network_file, resolve_shipped, write_shipped

KINDS = {"ssnet": (SSNetConfig, build_ssnet), "maskrcnn": (MaskRCNNConfig, build_maskrcnn)}
"""The segmentation networks a file can hold: kind -> (config class, builder)."""
SHIPPED = ("ssnet", "maskrcnn", "ssnet_rgbd")
"""The networks shipped in assets/weights/ (`<name>.pt`, each with a model card `<name>.md`):
SS-Net and its Mask R-CNN rival on RGB (the paper's input), and SS-Net on RGB-D."""
DISPLAY_NAMES = {"ssnet": "SS-Net", "maskrcnn": "Mask R-CNN"}

Config = TypeVar("Config")


def resolve_segmentation_weights(text: str) -> Path:
    """The file of `--weights`: a shipped name (ssnet, maskrcnn, ssnet_rgbd; `default` is ssnet) or a path."""
    return resolve_shipped(text, SHIPPED, "ssnet", "ssargsim train ssnet")


def config_from_dict(cls: type[Config], values: Mapping) -> Config:
    """A frozen config from its `asdict` form, e.g. read back from JSON: nested configs from dicts,
    lists as tuples. ConfigError for a field the class does not have."""
    names = {f.name: f for f in fields(cls)}
    unknown = sorted(set(values) - set(names))
    if unknown:
        raise ConfigError(f"{cls.__name__} has no fields {unknown}; the file was written by another version")
    kwargs = {}
    for name, value in values.items():
        nested = names[name].default_factory
        if nested is not MISSING and is_dataclass(nested) and isinstance(value, Mapping):
            value = config_from_dict(nested, value)
        elif isinstance(value, list):
            value = tuple(value)
        kwargs[name] = value
    return cls(**kwargs)


def network_record(config: SSNetConfig | MaskRCNNConfig, window_fraction: float, frame_size: tuple[int, int]) -> dict:
    """The `network`, `window` and `input` entries of a weights file; frame_size = (width, height) px
    of the frames it learns from."""
    kind = "ssnet" if isinstance(config, SSNetConfig) else "maskrcnn"
    window = Window.centred(*frame_size, window_fraction)
    return {"network": {"kind": kind, "config": asdict(config)},
            "window": {"rule": "centred", "fraction": float(window_fraction), "frame_size": list(frame_size),
                       "network_size": list(window.network_size(config.detector))},
            "input": "rgbd" if config.input_channels == 4 else "rgb"}


@dataclass(frozen=True, eq=False)
class SegmentationNetwork:
    """A trained segmentation network in eval mode and how to feed it."""

    model: nn.Module
    config: SSNetConfig | MaskRCNNConfig
    window_fraction: float
    """The default window: the centred crop keeping this fraction of a frame's width and height."""
    step: int
    parameters: int
    path: Path | None = None
    training: dict = field(default_factory=dict)
    """The training run's configuration (SegTrainConfig fields), {} if the file does not say."""
    metadata: dict = field(default_factory=dict)
    """What the exporter added (data, log, commands)."""
    precision: str = "float32"
    """Inference precision (`ssargsim.perception.precision`): float32, or bfloat16 autocast."""

    def __post_init__(self) -> None:
        check_precision(self.precision)

    @property
    def kind(self) -> str:
        """`ssnet` or `maskrcnn`."""
        return "ssnet" if isinstance(self.config, SSNetConfig) else "maskrcnn"

    @property
    def input(self) -> str:
        """`rgb` or `rgbd`: what it takes."""
        return "rgbd" if self.config.input_channels == 4 else "rgb"

    def window(self, frame_width: int, frame_height: int) -> Window:
        """The window of a frame (px) the network sees unless told otherwise."""
        return Window.centred(frame_width, frame_height, self.window_fraction)

    def detect(self, image: torch.Tensor, score_threshold: float | None = None) -> dict[str, torch.Tensor]:
        """The model's detections of one network input (C, H_n, W_n) (see inputs.network_image), in
        network-input px, keeping scores >= score_threshold (default: the config's)."""
        threshold = self.config.detector.score_threshold if score_threshold is None else score_threshold
        if not 0.0 <= threshold <= 1.0:
            raise InputError(f"score threshold {threshold!r}: expected a number in [0, 1]")
        heads = self.model.roi_heads
        kept = heads.score_thresh
        heads.score_thresh = threshold
        try:
            with inference(self.precision):
                detections = self.model([image])[0]
            return {key: as_float32(value) for key, value in detections.items()}
        finally:
            heads.score_thresh = kept

    def segment(self, rgb: np.ndarray, depth: np.ndarray | None = None, window: Window | None = None,
                score_threshold: float | None = None) -> Instances:
        """Instances of a frame in FRAME px, best score first: RGB (H, W, 3) uint8 and, for an RGB-D
        network, depth (H, W) m (0 = invalid; ignored by an RGB network); `window` (frame px) defaults
        to `self.window`; scores >= score_threshold (default: the config's)."""
        if self.input == "rgbd" and depth is None:
            raise InputError(f"this {DISPLAY_NAMES[self.kind]} takes RGB-D; give the depth image too")
        height, width = np.shape(rgb)[:2]
        window = window or self.window(width, height)
        threshold = self.config.detector.score_threshold if score_threshold is None else score_threshold
        image = network_image(rgb, depth if self.input == "rgbd" else None, window, self.config.detector)
        return frame_instances(self.detect(image, threshold), window, (width, height), threshold)


def load_segmentation_network(path: Path | str, precision: str = "float32") -> SegmentationNetwork:
    """The network of a weights file (a training checkpoint or an exported file), in eval mode, run
    at `precision` (float32 or bfloat16)."""
    path = Path(path)
    state = read_network_file(path)
    kind = state["network"].get("kind")
    if kind not in KINDS:
        raise InputError(f"{path} holds a {kind!r} network, not a segmentation network ({', '.join(KINDS)}); "
                         "give weights of `ssargsim train ssnet`")
    config_class, build = KINDS[kind]
    try:
        config = config_from_dict(config_class, state["network"]["config"])
        model = build(config)
        model.load_state_dict(state["model"])
        window = state["window"]
        if window["rule"] != "centred":
            raise ValueError(f"unknown window rule {window['rule']!r}")
        fraction, step = float(window["fraction"]), int(state.get("step", 0))
    except (KeyError, TypeError, ValueError, RuntimeError) as error:
        why = f"missing key {error}" if isinstance(error, KeyError) else f"{type(error).__name__}: {error}"
        raise InputError(f"{path} is not a segmentation-network file ({why.splitlines()[0]})") from None
    return SegmentationNetwork(model.eval(), config, fraction, step, count_parameters(model), path,
                               dict(state.get("config") or {}), dict(state.get("metadata") or {}), precision)


def export_segmentation_network(checkpoint: Path | str, out: Path | str, metadata: dict | None = None) -> Path:
    """Writes the shipped form of a checkpoint to `out` (atomically): float16 weights, the network,
    window and input records, the step, the training `config` and `metadata`. Returns `out`."""
    load_segmentation_network(checkpoint)  # a file that does not load is not exported
    return write_shipped(read_network_file(checkpoint), ("network", "window", "input"), out, metadata, half=True)
