"""Training of SS-Net and its Mask R-CNN rival on COCO-format piles: `ssargsim train ssnet`.

Data: a folder of `ssargsim data segmentation --objects pool` (annotations/train.json, val.json).
A frame's window (the centred crop of `window_fraction`) is resized to the network input
(`network_image`, 512x288 for a whole 1280x720 frame) and its masks with it (`network_targets`);
training frames are augmented by a horizontal flip and a colour jitter of the RGB. The loss is
Eq. 5-7 (`segmentation_loss`), optimised by AdamW on a warm-up + cosine rate (a function of the
step) with gradient clipping. A run starts from random weights or, with `init`, from weights of
the same network (fine-tuning, on its own schedule).

Determinism: the frames of step s (consecutive items of seeded per-epoch permutations) and their
augmentation (a generator seeded by (seed, s, item)) depend on the seed and s alone; the torch
random state (drop path, the RPN's and heads' sampling) is checkpointed. So a resumed run gives
the weights of an uninterrupted one. `last.pt` (model, optimiser, step, torch random state, loss
sums, wall time, and the weights-file records of `ssargsim.perception.segmentation.weights`) is
written atomically every `checkpoint_every` steps and when a piece ends: a kill loses at most
that many steps and the same command resumes (refused when the configuration or the number of
frames per part changed). Also written: `config.json`, `commands.txt` (each piece's command
line), `data.json` (the data folder, its frames per part and card) and `log.jsonl` (a line per
validation: mean losses since the previous line, rate, seconds a step, and the mean IoU and
recall@0.5 of `val_images` val frames in network-input px); with `init`, `init.json` (the
starting weights' provenance, `init_record`).
"""

from __future__ import annotations

import json
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torchvision.transforms import functional as tvf
from tqdm import tqdm

from ssargsim.datasets.coco import CocoSegmentation
from ssargsim.errors import ConfigError, MissingDataError
from ssargsim.perception.grasping.networks import count_parameters
from ssargsim.perception.precision import autocast
from ssargsim.perception.segmentation import Window, build_maskrcnn, build_ssnet, network_image, segmentation_loss
from ssargsim.perception.segmentation.targets import network_targets
from ssargsim.perception.segmentation.weights import network_record, resolve_segmentation_weights
from ssargsim.perception.weights_file import read_network_file, save_atomic
from ssargsim.training.run_folder import record_data_and_command
from ssargsim.training.segmentation_config import RESUMABLE_CHANGES, SegTrainConfig
from ssargsim.training.segmentation_metrics import ImagePrediction, matched_ious

LOSSES = ("total", "rpn", "mask", "box")
"""The parts of `SegmentationLoss` logged (means since the previous log line)."""


class CocoFrames:
    """The frames of one part of a COCO data set as network inputs and targets (network-input px)."""

    def __init__(self, root: Path, part: str, config: SegTrainConfig) -> None:
        self.coco = CocoSegmentation(root, part)
        self.config = config

    def __len__(self) -> int:
        return len(self.coco)

    def frame_size(self) -> tuple[int, int]:
        """(width, height) px of the first frame."""
        image = self.coco.images[0]
        return int(image["width"]), int(image["height"])

    def item(self, index: int, rng: np.random.Generator | None = None) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """Frame `index` as (C, H_n, W_n) input and its targets; augmented when `rng` is given."""
        sample = self.coco[index]
        height, width = sample.depth.shape
        window = Window.centred(width, height, self.config.window_fraction)
        detector = self.config.detector
        image = network_image(sample.rgb, sample.depth if self.config.input == "rgbd" else None, window, detector)
        target = network_targets(sample.masks, window, detector)
        return augment(image, target, rng, self.config.jitter) if rng is not None else (image, target)


def augment(image: torch.Tensor, target: dict[str, torch.Tensor], rng: np.random.Generator,
            jitter: float) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Colour jitter of the RGB channels (brightness, contrast, saturation factors uniform in
    [1 - jitter, 1 + jitter], hue shifted by up to jitter / 5 of a turn; a depth channel untouched),
    then a horizontal flip (p = 0.5) of image, masks and boxes (network-input px)."""
    brightness, contrast, saturation = rng.uniform(1.0 - jitter, 1.0 + jitter, 3)
    hue, flip = rng.uniform(-jitter / 5, jitter / 5), rng.random() < 0.5
    rgb = tvf.adjust_brightness(image[:3], float(brightness))
    rgb = tvf.adjust_contrast(rgb, float(contrast))
    rgb = tvf.adjust_saturation(rgb, float(saturation))
    image = torch.cat([tvf.adjust_hue(rgb, float(hue)), image[3:]])
    if not flip:
        return image, target
    width = image.shape[-1]
    boxes = target["boxes"][:, [2, 1, 0, 3]] * torch.tensor([-1.0, 1.0, -1.0, 1.0]) + torch.tensor([width, 0, width, 0])
    return image.flip(-1), target | {"boxes": boxes, "masks": target["masks"].flip(-1)}


def batch_indices(step: int, batch_size: int, count: int, seed: int) -> list[int]:
    """The train frames of step `step` (0-based): items step * batch_size ... of the sequence of
    epoch permutations of `count` frames (epoch e drawn by default_rng([seed, e]))."""
    indices = []
    for k in range(step * batch_size, (step + 1) * batch_size):
        epoch, position = divmod(k, count)
        indices.append(int(np.random.default_rng([seed, epoch]).permutation(count)[position]))
    return indices


def validation_indices(count: int, cap: int) -> list[int]:
    """At most `cap` of `count` frames, evenly spaced."""
    return sorted({int(i) for i in np.linspace(0, count - 1, min(cap, count)).round()}) if count else []


def validate(model: nn.Module, frames: CocoFrames, indices: list[int], score_threshold: float) -> dict:
    """Mean IoU and recall@0.5 of the frames (unaugmented) at network-input px (training mode restored
    by the caller)."""
    model.eval()
    ious = []
    with torch.inference_mode():
        for index in indices:
            image, target = frames.item(index)
            detections = model([image])[0]
            ious.append(matched_ious(ImagePrediction(
                target["masks"].numpy().astype(bool), (detections["masks"][:, 0] > 0.5).numpy(),
                detections["scores"].numpy()), score_threshold))
    found = np.concatenate(ious) if ious else np.zeros(0)
    return {"val_mean_iou": float(found.mean()) if found.size else None,
            "val_recall_50": float(np.mean(found >= 0.5)) if found.size else None, "val_images": len(indices)}


def build_model(config: SegTrainConfig, initialise: bool = True) -> nn.Module:
    """The run's network: randomly initialised (after torch.manual_seed), then loaded from
    `config.init` when it names weights and `initialise` (False: a checkpoint will overwrite it)."""
    return _built(config, _start_state(config) if initialise else None)


def _built(config: SegTrainConfig, start: dict | None) -> nn.Module:
    """The run's network, randomly initialised, then loaded from `start` (a weights file's contents)."""
    network = config.network()
    model = build_ssnet(network) if config.model == "ssnet" else build_maskrcnn(network)
    if start is not None:
        model.load_state_dict(start["model"])
    return model


def _start_state(config: SegTrainConfig) -> dict | None:
    """The contents of the `config.init` weights file, checked to hold this run's network; None without `init`."""
    if not config.init:
        return None
    path = resolve_segmentation_weights(config.init)
    state = read_network_file(path)
    if state.get("network") != network_record(config.network(), config.window_fraction, (1, 1))["network"]:
        raise ConfigError(f"--init {config.init}: {path} holds another network than this run's "
                          f"({state.get('network', {}).get('kind')}, input {state.get('input')}); give "
                          "weights of the same --model and --input, trained with the same sizes")
    return state | {"path": str(path)}


def init_record(config: SegTrainConfig, start: dict | None = None) -> dict | None:
    """Where a run with `config.init` starts from, for its export and model card: the file, its
    step and training configuration, and its own metadata (commands, data, log, wall time, and its
    own `init` if it was fine-tuned too). None without `init`. `start`: the file's contents, if
    already read (`_start_state`)."""
    start = start or _start_state(config)
    if start is None:
        return None
    return {"weights": config.init, "path": start["path"], "step": int(start.get("step", 0)),
            "config": start.get("config"), "metadata": start.get("metadata") or {}}


def _optimiser(model: nn.Module, config: SegTrainConfig) -> torch.optim.Optimizer:
    """AdamW; weight decay on weights of rank >= 2 only."""
    decay = [p for p in model.parameters() if p.requires_grad and p.ndim >= 2]
    other = [p for p in model.parameters() if p.requires_grad and p.ndim < 2]
    return torch.optim.AdamW([{"params": decay, "weight_decay": config.weight_decay},
                              {"params": other, "weight_decay": 0.0}], lr=config.learning_rate)


def _run_fields(config: SegTrainConfig) -> dict:
    """The configuration that fixes what a run learns (all but RESUMABLE_CHANGES), JSON-ready."""
    return {k: v for k, v in json.loads(json.dumps(asdict(config))).items() if k not in RESUMABLE_CHANGES}


def _prepare(data: Path, out: Path, config: SegTrainConfig, images: dict[str, int], command: str | None) -> None:
    """Checks that a resumed run has the same configuration and data (`images`: frames per part);
    writes config.json, data.json and the command line."""
    config_path, data_path = out / "config.json", out / "data.json"
    if config_path.exists():
        previous = json.loads(config_path.read_text())
        defaults = _run_fields(SegTrainConfig())  # a run recorded before a field existed ran at its default
        differ = sorted(k for k, v in _run_fields(config).items() if previous.get(k, defaults.get(k)) != v)
        if differ:
            raise ConfigError(f"{out} holds a training run with another configuration ({', '.join(differ)} "
                              "differ); resume it with the same arguments or use another --out")
    if data_path.exists() and json.loads(data_path.read_text()).get("images", images) != images:
        raise ConfigError(f"{out} was trained on other data (there: {json.loads(data_path.read_text())['images']}, "
                          f"now {images} frames): the frames of a step would change; finish the data before "
                          "training, or use another --out")
    out.mkdir(parents=True, exist_ok=True)
    config_path.write_text(json.dumps(asdict(config), indent=1))
    record_data_and_command(out, data, command, images=images)


def train(data: Path, out: Path, config: SegTrainConfig = SegTrainConfig(), progress: bool = True,
          command: str | None = None) -> dict:
    """Trains (or resumes) on `data`'s train part, validating on its val part; returns the last
    log entry. `command`, this piece's command line, is appended to `out/commands.txt`."""
    data, out = Path(data), Path(out)
    if not data.is_dir():
        raise MissingDataError(f"--data {data}: no such folder; make it with `ssargsim data segmentation "
                               f"--objects pool --n N --out {data}`")
    train_set, val_set = CocoFrames(data, "train", config), CocoFrames(data, "val", config)
    if not len(train_set):
        raise MissingDataError(f"{train_set.coco.path} holds no image; make the data with `ssargsim data "
                               "segmentation --objects pool`")
    torch.set_num_threads(config.threads)
    _prepare(data, out, config, {"train": len(train_set), "val": len(val_set)}, command)
    torch.manual_seed(config.seed)
    checkpoint = out / "last.pt"
    start = None if checkpoint.exists() else _start_state(config)  # the --init file, read once
    model = _built(config, start)
    if start is not None:
        (out / "init.json").write_text(json.dumps(init_record(config, start), indent=1))
    optimiser = _optimiser(model, config)
    step, previous = 0, 0.0
    sums, count = dict.fromkeys(LOSSES, 0.0), 0
    if checkpoint.exists():
        state = torch.load(checkpoint, map_location="cpu", weights_only=False)
        model.load_state_dict(state["model"])
        optimiser.load_state_dict(state["optimiser"])
        step, previous = int(state["step"]), float(state["elapsed_s"])
        sums, count = dict(state["loss_sums"]), int(state["loss_count"])
        torch.set_rng_state(state["torch_rng"])
    record = network_record(config.network(), config.window_fraction, train_set.frame_size())
    parameters = count_parameters(model)
    val_indices = validation_indices(len(val_set), config.val_images)
    score_threshold = config.detector.score_threshold

    start = interval_start = time.monotonic()
    interval_steps = 0

    def state() -> dict:
        return {"model": model.state_dict(), "optimiser": optimiser.state_dict(), "step": step,
                "elapsed_s": previous + time.monotonic() - start, "torch_rng": torch.get_rng_state(),
                "loss_sums": sums, "loss_count": count, "config": asdict(config), "parameters": parameters} | record

    def log() -> dict:
        nonlocal sums, count, interval_start, interval_steps
        pace = (time.monotonic() - interval_start) / interval_steps if interval_steps else None
        entry = {"step": step, **{f"loss_{k}" if k != "total" else "loss": (v / count if count else None)
                                  for k, v in sums.items()},
                 "lr": config.rate(max(step - 1, 0)), "s_per_step": pace,
                 **validate(model, val_set, val_indices, score_threshold),
                 "elapsed_s": previous + time.monotonic() - start}
        with (out / "log.jsonl").open("a") as lines:
            lines.write(json.dumps(entry) + "\n")
        sums, count = dict.fromkeys(LOSSES, 0.0), 0
        interval_start, interval_steps = time.monotonic(), 0
        return entry

    first_step = step
    bar = tqdm(total=config.steps, initial=step, unit="step", disable=not progress, desc=config.model)
    entry: dict = {}
    while step < config.steps and (step == first_step or time.monotonic() - start < 60.0 * config.max_minutes):
        model.train()
        rngs = [np.random.default_rng([config.seed, step, item]) for item in range(config.batch_size)]
        images, targets = zip(*(train_set.item(index, rng if config.augment else None) for index, rng in
                                zip(batch_indices(step, config.batch_size, len(train_set), config.seed), rngs)))
        with autocast(config.precision):
            losses = model(list(images), list(targets))
        loss = segmentation_loss({name: value.float() for name, value in losses.items()}, config.loss)
        if not torch.isfinite(loss.total):
            raise ConfigError(f"training diverged at step {step + 1} (loss {loss.total.item()}); the checkpoint in "
                              f"{checkpoint} is from before: train anew with a lower learning rate")
        for group in optimiser.param_groups:
            group["lr"] = config.rate(step)
        optimiser.zero_grad()
        loss.total.backward()
        nn.utils.clip_grad_norm_(model.parameters(), config.clip_norm)
        optimiser.step()
        step, count, interval_steps = step + 1, count + 1, interval_steps + 1
        for name in LOSSES:
            sums[name] += getattr(loss, name).item()
        bar.update(1)
        bar.set_postfix(loss=f"{loss.total.item():.3f}", mask=f"{loss.mask.item():.3f}",
                        val_miou=entry.get("val_mean_iou"))
        if step % config.validate_every == 0 or step == config.steps:
            entry = log()
        if step % config.checkpoint_every == 0 or step == config.steps:
            save_atomic(state(), checkpoint)
    bar.close()
    if step == first_step:  # nothing to do: the run had finished (a piece does at least one step)
        lines = (out / "log.jsonl").read_text().splitlines() if (out / "log.jsonl").is_file() else []
        return json.loads(lines[-1]) if lines else log()
    if entry.get("step") != step:  # the piece ended on its time limit: validate where it stopped
        entry = log()
    save_atomic(state(), checkpoint)
    return entry
