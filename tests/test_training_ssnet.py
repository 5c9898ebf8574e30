"""Segmentation training (SS-Net, the Mask R-CNN rival): targets, augmentation, data order, a few
steps, checkpoints, exact resume, time-limited pieces, the configuration and its command line."""

import json
import re

import numpy as np
import pytest
import torch

from cli_checks import cli_fails
from interrupted_run import run_whole_and_resumed
from segmentation_data import TINY_DETECTOR, tiny_config, write_tiny_coco
from ssargsim.cli import build_parser
from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.segmentation import Window
from ssargsim.perception.segmentation.targets import network_targets
from ssargsim.perception.structures import BitMasks
from ssargsim.training import ssnet
from ssargsim.training.segmentation_config import SegTrainConfig
from ssargsim.training.ssnet import augment, batch_indices, train, validation_indices


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return write_tiny_coco(tmp_path_factory.mktemp("coco"))


@pytest.fixture(autouse=True)
def _one_thread():
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


def _weights(path):
    return torch.load(path, weights_only=False)["model"]


def _same(a, b):
    return all(torch.equal(a[k], b[k]) for k in a)


def test_targets_are_the_masks_in_the_window_resized_to_the_network_input():
    masks = np.zeros((3, 90, 160), bool)
    masks[0, 20:40, 40:80] = True  # inside the window
    masks[1, 0:10, 0:10] = True  # outside it: dropped
    masks[2, 85:90, 150:160] = True
    window = Window.centred(160, 90, 0.5)  # (40, 22) 80 x 45 -> 96 x 54: 1.2 network px a frame px
    assert window == Window(40, 22, 80, 45) and window.network_size(TINY_DETECTOR) == (96, 54)
    target = network_targets(masks, window, TINY_DETECTOR)
    assert target["masks"].shape == (1, 54, 96) and target["labels"].tolist() == [1]
    np.testing.assert_allclose(target["boxes"][0].numpy(), [0, 0, 48, 22], atol=1)  # frame (40, 22)-(80, 40) * 1.2
    assert target["masks"].sum() == pytest.approx(48 * 22, rel=0.1)


def test_a_flip_moves_boxes_with_masks_and_jitter_leaves_depth_alone():
    masks = np.zeros((2, 54, 96), bool)
    masks[0, 5:20, 3:30] = True
    masks[1, 30:50, 60:95] = True
    target = {"boxes": torch.tensor(BitMasks(masks).boxes().xyxy, dtype=torch.float32),
              "labels": torch.ones(2, dtype=torch.int64), "masks": torch.from_numpy(masks.astype(np.uint8))}
    image = torch.rand(4, 54, 96)
    flips = 0
    for seed in range(8):
        out, moved = augment(image, target, np.random.default_rng(seed), 0.25)
        flipped = not torch.equal(moved["masks"], target["masks"])
        flips += flipped
        tight = BitMasks(moved["masks"].numpy().astype(bool)).boxes().xyxy
        np.testing.assert_allclose(moved["boxes"].numpy(), tight)
        depth = image[3].flip(-1) if flipped else image[3]
        assert torch.equal(out[3], depth) and not torch.equal(out[:3], image[:3])
    assert 0 < flips < 8
    again, _ = augment(image, target, np.random.default_rng(3), 0.25)
    assert torch.equal(again, augment(image, target, np.random.default_rng(3), 0.25)[0])  # seeded


def test_each_epoch_shows_every_frame_once_in_a_seeded_order():
    order = [i for step in range(6) for i in batch_indices(step, 2, 4, seed=5)]  # three epochs of 4 frames
    assert all(sorted(order[k : k + 4]) == [0, 1, 2, 3] for k in (0, 4, 8))
    assert order == [i for step in range(6) for i in batch_indices(step, 2, 4, seed=5)]
    assert order != [i for step in range(6) for i in batch_indices(step, 2, 4, seed=6)]
    assert validation_indices(100, 5) == [0, 25, 50, 74, 99] and validation_indices(3, 60) == [0, 1, 2]


@pytest.mark.parametrize("model", ["ssnet", "maskrcnn"])
def test_a_few_steps_reduce_the_loss_and_write_a_checkpoint(data, tmp_path, model):
    out = tmp_path / "run"
    steps = 12
    entry = train(data, out, tiny_config(model=model, steps=steps, validate_every=steps // 3,
                                         checkpoint_every=steps // 3), progress=False, command="ssargsim train ssnet")
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [e["step"] for e in log] == [steps // 3, 2 * steps // 3, steps] and entry == log[-1]
    assert log[-1]["loss"] < 0.8 * log[0]["loss"], [e["loss"] for e in log]
    assert all(0.0 <= e["val_mean_iou"] <= 1.0 and e["val_images"] == 2 and e["s_per_step"] > 0 for e in log)
    state = torch.load(out / "last.pt", weights_only=False)
    assert state["step"] == steps and state["network"]["kind"] == model and state["input"] == "rgb"
    assert state["window"] == {"rule": "centred", "fraction": 1.0, "frame_size": [160, 90], "network_size": [96, 54]}
    assert (out / "commands.txt").read_text() == "ssargsim train ssnet\n"
    assert json.loads((out / "data.json").read_text())["path"] == str(data.resolve())
    assert json.loads((out / "config.json").read_text())["model"] == model


def test_resuming_from_a_checkpoint_gives_the_uninterrupted_weights(data, tmp_path, monkeypatch):
    config = tiny_config(steps=4, checkpoint_every=2, validate_every=2)
    whole, resumed = run_whole_and_resumed(ssnet, train, data, tmp_path, config, monkeypatch)
    assert _same(_weights(whole / "last.pt"), _weights(resumed / "last.pt"))
    log = lambda run: [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]  # noqa: E731
    assert log(resumed)[-1]["loss"] == pytest.approx(log(whole)[-1]["loss"])  # the loss sums resume too


def test_a_piece_stops_at_its_time_limit_and_the_same_run_continues(data, tmp_path):
    whole = tmp_path / "whole"
    train(data, whole, tiny_config(steps=4), progress=False)
    pieces = tmp_path / "pieces"
    first = train(data, pieces, tiny_config(steps=4, max_minutes=1e-9), progress=False)
    assert first["step"] == 1 and torch.load(pieces / "last.pt", weights_only=False)["step"] == first["step"]
    done = train(data, pieces, tiny_config(steps=4), progress=False)  # another time limit: the same run
    assert done["step"] == 4 and _same(_weights(whole / "last.pt"), _weights(pieces / "last.pt"))
    assert train(data, pieces, tiny_config(steps=4, threads=2), progress=False) == done  # finished: nothing to do
    with pytest.raises(ConfigError, match="another configuration .*seed"):
        train(data, pieces, tiny_config(steps=4, seed=2), progress=False)
    grown = write_tiny_coco(tmp_path / "grown", {"train": 7, "val": 2})
    with pytest.raises(ConfigError, match="trained on other data"):
        train(grown, pieces, tiny_config(steps=4), progress=False)


def test_a_run_can_start_from_weights_of_the_same_network_and_keeps_its_own_schedule(data, tmp_path):
    train(data, tmp_path / "first", tiny_config(steps=2), progress=False)
    start = tiny_config(steps=2, init=str(tmp_path / "first" / "last.pt"))
    assert _same(ssnet.build_model(start).state_dict(), _weights(tmp_path / "first" / "last.pt"))
    train(data, tmp_path / "tuned", start, progress=False)
    state = torch.load(tmp_path / "tuned" / "last.pt", weights_only=False)
    assert state["step"] == 2 and state["config"]["init"] == start.init
    origin = json.loads((tmp_path / "tuned" / "init.json").read_text())
    assert origin["weights"] == start.init and origin["step"] == 2 and origin["config"]["steps"] == 2
    assert not _same(state["model"], _weights(tmp_path / "first" / "last.pt"))
    with pytest.raises(ConfigError, match="another network than this run's"):
        ssnet.build_model(tiny_config(input="rgbd", init=start.init))
    with pytest.raises(ConfigError, match="another network than this run's"):
        ssnet.build_model(tiny_config(model="maskrcnn", init=start.init))


def test_bfloat16_steps_learn_and_a_run_keeps_its_precision(data, tmp_path):
    out = tmp_path / "bf16"
    steps = 12
    train(data, out, tiny_config(steps=steps, validate_every=steps // 3, checkpoint_every=steps // 3,
                                 precision="bfloat16"), progress=False)
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert log[-1]["loss"] < 0.8 * log[0]["loss"], [e["loss"] for e in log]
    state = torch.load(out / "last.pt", weights_only=False)
    assert state["config"]["precision"] == "bfloat16"
    assert all(v.dtype == torch.float32 for v in state["model"].values() if v.is_floating_point())
    with pytest.raises(ConfigError, match="another configuration .*precision"):
        train(data, out, tiny_config(steps=steps, validate_every=steps // 3, checkpoint_every=steps // 3),
              progress=False)


def test_a_run_recorded_before_a_field_existed_resumes_at_its_default(data, tmp_path):
    out = tmp_path / "old"
    train(data, out, tiny_config(steps=2), progress=False)
    recorded = json.loads((out / "config.json").read_text())
    del recorded["precision"]  # as written before SegTrainConfig.precision existed
    (out / "config.json").write_text(json.dumps(recorded))
    assert train(data, out, tiny_config(steps=2), progress=False)["step"] == 2  # float32: the same run
    with pytest.raises(ConfigError, match="another configuration .*precision"):
        train(data, out, tiny_config(steps=2, precision="bfloat16"), progress=False)


@pytest.mark.parametrize("changes, message", [
    ({"model": "unet"}, "SegTrainConfig.model = 'unet'"),
    ({"input": "depth"}, "SegTrainConfig.input = 'depth'"),
    ({"steps": 100, "warmup_steps": 100}, "give --warmup-steps below --steps"),
    ({"max_minutes": 150.0}, "at most 120 min"),
    ({"window_fraction": 0.0}, "window_fraction"),
    ({"batch_size": 0}, "batch_size"),
    ({"precision": "float16"}, "precision 'float16'"),
])
def test_bad_training_configs_are_refused(changes, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        SegTrainConfig(**changes)


def test_the_rate_warms_up_then_falls_to_zero_on_a_cosine():
    config = SegTrainConfig(learning_rate=1e-3, steps=1100, warmup_steps=100)
    assert config.rate(0) == pytest.approx(1e-6) and config.rate(50) == pytest.approx(0.5e-3, rel=0.01)
    assert config.rate(100) == pytest.approx(1e-3) and config.rate(600) == pytest.approx(0.5e-3)
    assert config.rate(1100) == pytest.approx(0.0, abs=1e-12)
    assert SegTrainConfig(model="maskrcnn").network().detector == SegTrainConfig().network().detector
    assert SegTrainConfig(input="rgbd").network().input_channels == 4


def test_the_command_line_help_states_the_config_defaults():
    parser = build_parser()
    train_parser = parser._subparsers._group_actions[0].choices["train"]
    ssnet_parser = train_parser._subparsers._group_actions[0].choices["ssnet"]
    helps = {a.dest: a.help for a in ssnet_parser._actions}
    defaults = SegTrainConfig()
    for dest, name in (("steps", "steps"), ("batch_size", "batch_size"), ("minutes", "max_minutes"),
                       ("validate_every", "validate_every"), ("checkpoint_every", "checkpoint_every"),
                       ("val_images", "val_images"), ("threads", "threads"), ("seed", "seed"),
                       ("warmup_steps", "warmup_steps")):
        value = getattr(defaults, name)
        assert f"default {value:g}" in helps[dest], (dest, helps[dest])


def test_a_missing_data_folder_fails_in_one_line_and_writes_nothing(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "egl")
    out = tmp_path / "run"
    line = cli_fails(["train", "ssnet", "--data", str(tmp_path / "nope"), "--out", str(out)], capsys)
    assert "no such folder" in line and "ssargsim data segmentation" in line
    (tmp_path / "empty").mkdir()
    assert "no COCO file" in cli_fails(["train", "ssnet", "--data", str(tmp_path / "empty"), "--out", str(out)], capsys)
    assert "--warmup-steps" in cli_fails(["train", "ssnet", "--data", str(tmp_path / "empty"), "--steps", "10",
                                          "--out", str(out)], capsys)
    assert not out.exists()


def test_a_window_outside_the_frame_is_refused():
    with pytest.raises(InputError, match="fraction"):
        Window.centred(160, 90, 1.5)
