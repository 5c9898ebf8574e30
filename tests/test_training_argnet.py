"""Grasp-network training: inputs, targets under the square's symmetries, a few steps, resume."""

import json

import numpy as np
import pytest
import torch
from cli_checks import cli_fails
from interrupted_run import run_whole_and_resumed

from ssargsim.datasets.jacquard import write_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import ConfigError
from ssargsim.perception.grasping.targets import rectangle_maps
from ssargsim.perception.structures import GraspRectangles
from ssargsim.perception.grasping.inputs import network_input
from ssargsim.training import argnet
from ssargsim.training.argnet import _symmetry, resized_grasps, train
from ssargsim.training.config import TrainConfig


def _bar_sample(name: str, angle: float) -> GraspSample:
    depth = np.full((96, 96), 0.78, np.float32)
    depth[40:56, 10:86] = 0.74 if angle else 0.78
    if not angle:
        depth[10:86, 40:56] = 0.74
    grasps = GraspRectangles(np.array([[48.0, 48.0]]), np.array([angle]), np.array([30.0]), np.array([10.0]))
    return GraspSample(name, np.zeros((96, 96, 3), np.uint8), depth, depth < 0.76, grasps)


@pytest.fixture()
def data(tmp_path):
    for part, count in (("train", 4), ("val", 2)):
        for k in range(count):
            sample = _bar_sample(f"bar{k}", np.pi / 2 if k % 2 else 0.0)
            write_jacquard_sample(tmp_path / part / f"{k}_bar{k}", sample, stereo_depth=sample.depth)
    return tmp_path


def test_inputs_are_centred_and_rectangles_follow_the_resize():
    depth = np.full((100, 200), 0.8, np.float32)
    depth[40:60, 90:110] = 0.7  # a 10 cm high block in the middle of the crop
    depth[:, 50:60] = 0.0  # invalid pixels: far
    image, scale = network_input(depth, 40)
    assert image.shape == (40, 40) and scale == pytest.approx(0.4)
    assert image.min() == pytest.approx(-1.0) and image.max() == pytest.approx(1.0)
    assert image[20, 20] == pytest.approx(-1.0) and image[0, 39] == pytest.approx(1.0) and image[0, 2] == 1.0
    moved = resized_grasps(GraspRectangles(np.array([[100.0, 50.0]]), np.zeros(1), np.array([20.0]), np.array([10.0])), (100, 200), 40)
    np.testing.assert_allclose(moved.centers, [[(50 + 0.5) * 0.4 - 0.5, (50 + 0.5) * 0.4 - 0.5]])
    np.testing.assert_allclose(moved.openings, [8.0])


@pytest.mark.parametrize("k", range(8))
def test_a_symmetry_moves_image_and_rectangles_together(k):
    grasps = GraspRectangles(np.array([[20.0, 30.0]]), np.array([0.3]), np.array([24.0]), np.array([8.0]))
    maps = rectangle_maps(grasps, (64, 64))
    turned_quality, turned = _symmetry(maps[0], grasps, k)
    redrawn = rectangle_maps(turned, (64, 64))[0]
    assert np.mean(turned_quality != redrawn) < 0.01  # the same pixels, up to rasterisation at the edges


def test_a_few_steps_train_checkpoint_and_resume(data, tmp_path):
    out = tmp_path / "run"
    config = TrainConfig(channels=8, size=96, batch_size=2, steps=4, checkpoint_every=2, validate_every=2, seed=1)
    first = train(data, out, config, progress=False)
    assert first["step"] == 4 and 0.0 <= first["val_accuracy"] <= 1.0
    state = torch.load(out / "last.pt", weights_only=False)
    assert state["step"] == 4 and state["parameters"] > 0
    log = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    assert [entry["step"] for entry in log] == [2, 4]
    longer = TrainConfig(channels=8, size=96, batch_size=2, steps=4, checkpoint_every=2, validate_every=2, seed=2)
    with pytest.raises(ConfigError, match=r"another configuration \(seed differ"):
        train(data, out, longer, progress=False)
    again = train(data, out, config, progress=False)  # finished: resumes at step 4, does nothing more
    assert again["step"] == 4
    other_threads = TrainConfig(channels=8, size=96, batch_size=2, steps=4, checkpoint_every=2, validate_every=2,
                                seed=1, threads=1)  # how a piece runs may change between pieces
    assert train(data, out, other_threads, progress=False)["step"] == 4


def test_training_configs_are_checked():
    with pytest.raises(ConfigError):
        TrainConfig(model="resnet")
    with pytest.raises(ConfigError):
        TrainConfig(size=100)
    with pytest.raises(ConfigError, match="lr_schedule"):
        TrainConfig(lr_schedule="step")
    with pytest.raises(ConfigError, match="positive_weight"):
        TrainConfig(positive_weight=0.0)


def test_the_cosine_rate_falls_from_the_rate_to_zero_over_the_steps():
    config = TrainConfig(learning_rate=1e-3, steps=100)
    assert config.rate(0) == pytest.approx(1e-3)
    assert config.rate(50) == pytest.approx(0.5e-3)
    assert config.rate(100) == pytest.approx(0.0, abs=1e-12)
    assert TrainConfig(lr_schedule="constant", steps=100).rate(99) == TrainConfig().learning_rate


def test_resuming_from_a_checkpoint_gives_the_uninterrupted_weights(data, tmp_path, monkeypatch):
    config = TrainConfig(channels=8, size=96, batch_size=2, steps=4, checkpoint_every=2, validate_every=4, seed=3)
    whole, resumed = run_whole_and_resumed(argnet, train, data, tmp_path, config, monkeypatch)
    a = torch.load(whole / "last.pt", weights_only=False)["model"]
    b = torch.load(resumed / "last.pt", weights_only=False)["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)


def test_bfloat16_steps_train_float32_weights_and_old_runs_resume(data, tmp_path):
    small = dict(channels=8, size=96, batch_size=2, steps=2, checkpoint_every=2, validate_every=2, seed=4)
    with pytest.raises(ConfigError, match="precision"):
        TrainConfig(precision="float16")
    mixed = train(data, tmp_path / "mixed", TrainConfig(**small, precision="bfloat16"), progress=False)
    exact = train(data, tmp_path / "exact", TrainConfig(**small), progress=False)
    assert mixed["step"] == exact["step"] == 2
    a = torch.load(tmp_path / "mixed" / "last.pt", weights_only=False)
    b = torch.load(tmp_path / "exact" / "last.pt", weights_only=False)
    assert a["config"]["precision"] == "bfloat16" and all(v.dtype == b["model"][k].dtype for k, v in a["model"].items())
    assert not all(torch.equal(v, b["model"][k]) for k, v in a["model"].items())  # the steps ran in bfloat16
    recorded = json.loads((tmp_path / "exact" / "config.json").read_text())
    del recorded["precision"]  # a run recorded before the field existed
    (tmp_path / "exact" / "config.json").write_text(json.dumps(recorded))
    assert train(data, tmp_path / "exact", TrainConfig(**small), progress=False)["step"] == 2
    with pytest.raises(ConfigError, match=r"precision differ"):
        train(data, tmp_path / "exact", TrainConfig(**small, precision="bfloat16"), progress=False)


def test_weight_averaging_keeps_the_average_and_resumes_with_it(data, tmp_path, monkeypatch, capsys):
    from ssargsim.perception.grasping.weights import load_grasp_network

    with pytest.raises(ConfigError, match="ema_decay"):
        TrainConfig(ema_decay=1.0)
    line = cli_fails(["train", "argnet", "--data", str(data), "--ema-decay", "1", "--out", str(tmp_path / "x")], capsys)
    assert "ema_decay" in line and not (tmp_path / "x").exists()  # refused before anything is written
    config = TrainConfig(channels=8, size=96, batch_size=2, steps=4, checkpoint_every=2, validate_every=4, seed=5,
                         ema_decay=0.5)
    whole, resumed = run_whole_and_resumed(argnet, train, data, tmp_path, config, monkeypatch)
    state = torch.load(whole / "last.pt", weights_only=False)
    average, raw = state["model"], state["training"]["model"]
    assert state["training"]["n_averaged"] == 4
    weights = [k for k in raw if raw[k].is_floating_point() and "running" not in k]
    assert not any(torch.equal(average[k], raw[k]) for k in weights)  # the average is not the last step
    b = torch.load(resumed / "last.pt", weights_only=False)
    assert all(torch.equal(average[k], b["model"][k]) for k in average)
    assert all(torch.equal(raw[k], b["training"]["model"][k]) for k in raw)
    network = load_grasp_network(whole / "last.pt")  # inference loads the average
    assert all(torch.equal(v, average[k]) for k, v in network.model.state_dict().items())
