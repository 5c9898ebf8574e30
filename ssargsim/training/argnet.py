"""Training and evaluation of the grasp networks (ARG-Net, Baseline, GR-ConvNet) on Jacquard-format
data: `ssargsim train argnet` and the accuracy behind `ssargsim eval argnet`.

Inputs are single-target depth maps (and, with `TrainConfig.mask_input`, the target masks) made by
`ssargsim.perception.grasping.inputs.network_inputs`.
Targets are the rectangles drawn as maps (`ssargsim.perception.grasping.targets`); the loss is
Eq. 8. Training is seeded; a checkpoint (`last.pt`: model, optimiser, step, random states) is
written atomically every `checkpoint_every` steps, so a kill loses at most that many steps and
the same command resumes. `log.jsonl` records every validation.

Batch-norm recalibration: before each validation, and in the final weights, the BatchNorm running
averages are replaced by the statistics of `BN_BATCHES` seeded batches of unaugmented training
images under the current weights (`torch.optim.swa_utils.update_bn`). At high learning rates the
running averages lag behind the weights: without this the Baseline's validation accuracy swung
between 77 % and 2 % at one and the same weights. It changes no weight (a training-mode forward
ignores the running averages), only what inference uses.

Weight averaging (`TrainConfig.ema_decay` > 0): the network validated and kept is an exponential
moving average of the weights (`torch.optim.swa_utils.AveragedModel`), its batch norms
recalibrated the same way. The checkpoint's `model` is then the average, the weights inference
loads, and `training` holds the raw weights and the count of averaged steps, so a resumed run
goes on with both.
"""

from __future__ import annotations

import json
import random
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.optim.swa_utils import AveragedModel, get_ema_multi_avg_fn, update_bn
from tqdm import tqdm

from ssargsim.datasets.jacquard import list_jacquard_samples, load_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import ConfigError, MissingDataError
from ssargsim.training.config import RESUMABLE_CHANGES, TrainConfig
from ssargsim.perception.weights_file import save_atomic
from ssargsim.training.run_folder import record_data_and_command
from ssargsim.perception.grasping.config import DecodeConfig, LossConfig
from ssargsim.perception.grasping.decoding import decode_grasps
from ssargsim.perception.grasping.inputs import network_inputs
from ssargsim.perception.grasping.losses import grasp_loss
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.metrics import correct_predictions, jacquard_accuracy
from ssargsim.perception.precision import autocast
from ssargsim.perception.grasping.networks import build_network, count_parameters
from ssargsim.perception.grasping.weights import network_record
from ssargsim.perception.grasping.targets import rectangle_maps
from ssargsim.perception.structures import GraspRectangles
from ssargsim.perception.structures.square_view import SquareView


def resized_grasps(grasps: GraspRectangles, shape: tuple[int, int], size: int) -> GraspRectangles:
    """Rectangles of an (H, W) image in the centred square crop resized to `size`."""
    view = SquareView.centred(shape, size)
    return GraspRectangles(view.to_view(grasps.centers), grasps.angles, grasps.openings / view.scale,
                           grasps.jaw_sizes / view.scale)


def _symmetry(image: np.ndarray, grasps: GraspRectangles, k: int) -> tuple[np.ndarray, GraspRectangles]:
    """Symmetry k (0..7) of the square, on an image (..., S, S): bit 0 flips x, bit 1 flips y,
    bit 2 transposes."""
    n = image.shape[-1] - 1
    centers, angles = grasps.centers.copy(), grasps.angles.copy()
    if k & 1:
        image, centers[:, 0], angles = image[..., ::-1], n - centers[:, 0], -angles
    if k & 2:
        image, centers[:, 1], angles = image[..., ::-1, :], n - centers[:, 1], -angles
    if k & 4:
        image, centers, angles = np.swapaxes(image, -1, -2), centers[:, ::-1], np.pi / 2 - angles
    return np.ascontiguousarray(image), GraspRectangles(centers, angles, grasps.openings, grasps.jaw_sizes)


class JacquardImages(torch.utils.data.Dataset):
    """Network inputs (C, S, S) and target maps (4, S, S) of the samples under a folder: C = 1, the
    depth, or C = 2 with `mask_input`, the depth and the sample's object mask."""

    def __init__(self, root: Path, size: int, depth: str, augment: bool, width_scale: float, seed: int,
                 mask_input: bool = False) -> None:
        self.prefixes = list_jacquard_samples(root)
        if not self.prefixes:
            raise MissingDataError(f"no Jacquard samples under {root}; make some with `ssargsim data grasps`")
        self.size, self.depth, self.augment, self.width_scale = size, depth, augment, width_scale
        self.mask_input = mask_input
        self.rng = np.random.default_rng(seed)

    def __len__(self) -> int:
        return len(self.prefixes)

    def load(self, index: int) -> tuple[np.ndarray, GraspRectangles, GraspSample]:
        sample = load_jacquard_sample(self.prefixes[index], depth=self.depth)
        if self.mask_input and sample.mask is None:
            raise MissingDataError(f"{self.prefixes[index]}: no *_mask.png, and the network takes the mask")
        image = network_inputs(sample.depth, self.size, sample.mask if self.mask_input else None)
        return image, resized_grasps(sample.grasps, sample.depth.shape, self.size), sample

    def __getitem__(self, index: int) -> tuple[torch.Tensor, torch.Tensor]:
        image, grasps, _ = self.load(index)
        if self.augment:
            image, grasps = _symmetry(image, grasps, int(self.rng.integers(8)))
        maps = rectangle_maps(grasps, image.shape[1:], self.width_scale)
        return torch.from_numpy(image), torch.from_numpy(maps)


def predict(model: nn.Module, images: torch.Tensor) -> GraspMaps:
    """The model's maps for a batch (B, 1, S, S), in inference mode."""
    model.eval()
    with torch.inference_mode():
        return model(images.contiguous(memory_format=torch.channels_last))


def evaluate(model: nn.Module, dataset: JacquardImages, decode: DecodeConfig = DecodeConfig()) -> tuple[float, list[bool]]:
    """Top-1 Jacquard accuracy over the dataset (unaugmented), and each image's verdict."""
    predictions, truths = [], []
    for index in range(len(dataset)):
        image, grasps, _ = dataset.load(index)
        if len(grasps) == 0:
            continue  # Jacquard's metric needs at least one labelled grasp
        peaks = decode_grasps(predict(model, torch.from_numpy(image)[None]), decode)
        predictions.append(peaks.rectangles())
        truths.append(grasps)
    if not truths:
        return 0.0, []
    verdicts = [bool(len(p) and correct_predictions(p[:1], t)[0]) for p, t in zip(predictions, truths)]
    return jacquard_accuracy(predictions, truths), verdicts


BN_BATCHES = 32
"""Batches whose statistics recalibrate the batch norms."""


def recalibrate_batch_norm(model: nn.Module, dataset: JacquardImages, batch_size: int, seed: int, step: int) -> None:
    """Replaces every BatchNorm's running mean and variance by the statistics of BN_BATCHES seeded
    batches of `dataset` (seeded by (seed, step): deterministic, and no draw from the training data)."""
    rng = np.random.default_rng([seed, step, 1])
    batches = [torch.stack([dataset[int(i)][0] for i in rng.choice(len(dataset), size=batch_size)])
               .contiguous(memory_format=torch.channels_last) for _ in range(BN_BATCHES)]
    update_bn(batches, model)


def train(data: Path, out: Path, config: TrainConfig = TrainConfig(), progress: bool = True,
          command: str | None = None) -> dict:
    """Trains (or resumes) on `data/train`, validating on `data/val`; returns the last log entry.
    `command`, the command line of this piece, is appended to `out/commands.txt`; `out/data.json`
    names the data and holds its data card."""
    data, out = Path(data), Path(out)
    torch.set_num_threads(config.threads)
    decode = DecodeConfig()
    images = dict(size=config.size, depth=config.depth, width_scale=decode.width_scale, seed=config.seed,
                  mask_input=config.mask_input)
    train_set = JacquardImages(data / "train", augment=config.augment, **images)
    val_set = JacquardImages(data / "val", augment=False, **images)
    bn_set = JacquardImages(data / "train", augment=False, **images)
    out.mkdir(parents=True, exist_ok=True)
    config_path = out / "config.json"
    if config_path.exists():
        previous = json.loads(config_path.read_text())
        defaults = asdict(TrainConfig())  # a run recorded before a field existed ran at its default
        differ = sorted(k for k, v in asdict(config).items()
                        if k not in RESUMABLE_CHANGES and previous.get(k, defaults[k]) != v)
        if differ:
            raise ConfigError(f"{out} holds a training run with another configuration ({', '.join(differ)} differ); "
                              "resume it with the same arguments or use another --out")
    config_path.write_text(json.dumps(asdict(config), indent=1))
    card = record_data_and_command(out, data, command)
    scenes = (card or {}).get("config", {})  # the data's view is the network's (the paper's by default)
    record = network_record(config.network(), config.size, config.depth, scenes.get("view", "workspace"),
                            scenes.get("object_view_m"))
    torch.manual_seed(config.seed)
    random.seed(config.seed)
    model = build_network(config.network()).to(memory_format=torch.channels_last)
    average = (AveragedModel(model, multi_avg_fn=get_ema_multi_avg_fn(config.ema_decay), use_buffers=True)
               if config.ema_decay else None)
    network = average.module if average is not None else model  # what validation and inference use
    optimiser = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    loss_config = LossConfig(positive_weight=config.positive_weight)
    step, checkpoint, previous, finished_before = 0, out / "last.pt", 0.0, False
    if checkpoint.exists():
        state = torch.load(checkpoint, weights_only=False)
        network.load_state_dict(state["model"])
        if average is not None:
            model.load_state_dict(state["training"]["model"])
            average.n_averaged.fill_(state["training"]["n_averaged"])
        optimiser.load_state_dict(state["optimiser"])
        step = state["step"]
        previous = float(state.get("elapsed_s", 0.0))
        finished_before = step == config.steps and bool(state.get("bn_recalibrated"))
        torch.set_rng_state(state["torch_rng"])
        train_set.rng = state["data_rng"]
    loader_rng = np.random.default_rng([config.seed, step])

    def state() -> dict:
        raw = {} if average is None else {"training": {"model": model.state_dict(),
                                                       "n_averaged": int(average.n_averaged)}}
        return raw | {"model": network.state_dict(), "optimiser": optimiser.state_dict(), "step": step,
                "elapsed_s": previous + time.monotonic() - start,
                "torch_rng": torch.get_rng_state(), "data_rng": train_set.rng, "config": asdict(config),
                "parameters": count_parameters(model)} | record

    start = time.monotonic()
    bar = tqdm(total=config.steps, initial=step, unit="step", disable=not progress, desc=config.model)
    entry: dict = {}
    while step < config.steps and time.monotonic() - start < 60.0 * config.max_minutes:
        model.train()
        batch = loader_rng.choice(len(train_set), size=config.batch_size, replace=len(train_set) < config.batch_size)
        images, targets = zip(*(train_set[int(i)] for i in batch))
        x = torch.stack(images).contiguous(memory_format=torch.channels_last)
        y = GraspMaps(*torch.stack(targets).split(1, dim=1))
        with autocast(config.precision):
            prediction = model(x)
        loss = grasp_loss(GraspMaps(*(m.float() for m in prediction)), y, loss_config)
        for group in optimiser.param_groups:
            group["lr"] = config.rate(step)
        optimiser.zero_grad()
        loss.total.backward()
        optimiser.step()
        if average is not None:
            average.update_parameters(model)
        step += 1
        bar.update(1)
        bar.set_postfix(loss=f"{loss.total.item():.4f}", val=entry.get("val_accuracy"))
        if step % config.validate_every == 0 or step == config.steps:
            recalibrate_batch_norm(network, bn_set, config.batch_size, config.seed, step)
            accuracy, _ = evaluate(network, val_set, decode)
            entry = {"step": step, "loss": loss.total.item(), "val_accuracy": accuracy,
                     "elapsed_s": previous + time.monotonic() - start, "bn_recalibrated": True}
            with (out / "log.jsonl").open("a") as log:
                log.write(json.dumps(entry) + "\n")
        if step % config.checkpoint_every == 0 or step == config.steps:
            save_atomic(state(), checkpoint)
            loader_rng = np.random.default_rng([config.seed, step])
    bar.close()
    if entry.get("step") != step and not finished_before:  # validate where this piece stopped
        recalibrate_batch_norm(network, bn_set, config.batch_size, config.seed, step)
        accuracy, _ = evaluate(network, val_set, decode)
        entry = {"step": step, "loss": None, "val_accuracy": accuracy, "elapsed_s": previous + time.monotonic() - start,
                 "bn_recalibrated": True}
        with (out / "log.jsonl").open("a") as log:
            log.write(json.dumps(entry) + "\n")
    save_atomic(state() | {"bn_recalibrated": True}, checkpoint)
    return entry | {"step": step}
