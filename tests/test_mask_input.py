"""The grasp networks' optional mask channel: its values, its symmetries, a training run that
uses it, evaluation and the errors when the mask is missing."""

import json

import numpy as np
import pytest
import torch

from ssargsim.datasets.jacquard import write_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import InputError, MissingDataError
from ssargsim.perception.grasping.config import ArgNetConfig, GRConvNetConfig
from ssargsim.perception.grasping.inputs import mask_input, network_input, network_inputs
from ssargsim.perception.grasping.weights import load_grasp_network
from ssargsim.perception.structures import GraspRectangles
from ssargsim.training.argnet import JacquardImages, _symmetry, train
from ssargsim.training.config import TrainConfig
from ssargsim.training.evaluation import EvalConfig, evaluate_folder


def _blade(name: str) -> GraspSample:
    """A 'knife': a handle 4 cm high and a blade 1 cm high; Algorithm 1 would flatten the blade."""
    depth = np.full((96, 96), 0.78, np.float32)
    depth[44:52, 10:40] = 0.74  # handle
    depth[44:52, 40:86] = 0.77  # blade
    mask = depth < 0.78
    grasps = GraspRectangles(np.array([[25.0, 47.5]]), np.array([np.pi / 2]), np.array([20.0]), np.array([8.0]))
    return GraspSample(name, np.zeros((96, 96, 3), np.uint8), depth, mask, grasps)


@pytest.fixture()
def data(tmp_path):
    for part, count in (("train", 3), ("val", 2)):
        for k in range(count):
            sample = _blade(f"blade{k}")
            write_jacquard_sample(tmp_path / part / f"{k}_blade{k}", sample, stereo_depth=sample.depth)
    return tmp_path


def test_the_mask_channel_is_minus_one_on_the_mask_and_follows_the_depths_crop():
    depth = np.full((100, 200), 0.8, np.float32)
    mask = np.zeros((100, 200), bool)
    mask[40:60, 90:110] = True  # in the centred 100 x 100 square: columns 40-60
    channel = mask_input(mask, 50)  # half size
    assert channel.shape == (50, 50) and channel.dtype == np.float32
    assert set(np.unique(channel)) == {-1.0, 1.0}
    assert np.array_equal(np.argwhere(channel == -1.0).min(axis=0), [20, 20])
    assert np.array_equal(np.argwhere(channel == -1.0).max(axis=0), [29, 29])
    stacked = network_inputs(depth, 50, mask)
    assert stacked.shape == (2, 50, 50)
    np.testing.assert_array_equal(stacked[0], network_input(depth, 50)[0])
    np.testing.assert_array_equal(stacked[1], channel)
    assert network_inputs(depth, 50).shape == (1, 50, 50)
    with pytest.raises(InputError, match="same shape"):
        network_inputs(depth, 50, mask[:, :100])


@pytest.mark.parametrize("k", range(8))
def test_a_symmetry_moves_every_channel_alike(k):
    rng = np.random.default_rng(k)
    image = rng.normal(size=(2, 16, 16)).astype(np.float32)
    grasps = GraspRectangles(np.array([[3.0, 5.0]]), np.array([0.3]), np.array([6.0]), np.array([2.0]))
    both, moved = _symmetry(image, grasps, k)
    for c in range(2):
        alone, same = _symmetry(image[c], grasps, k)
        np.testing.assert_array_equal(both[c], alone)
        np.testing.assert_array_equal(moved.centers, same.centers)


def test_a_run_with_the_mask_trains_a_two_channel_network_that_needs_the_mask(data, tmp_path):
    config = TrainConfig(channels=8, size=96, batch_size=2, steps=2, checkpoint_every=2, validate_every=2,
                         threads=1, mask_input=True)
    assert config.network().input_channels == 2
    assert TrainConfig(model="grconvnet", mask_input=True).network() == GRConvNetConfig(input_channels=2)
    images, _ = JacquardImages(data / "train", 96, "stereo", True, 1.0, 0, mask_input=True)[0]
    assert images.shape == (2, 96, 96)
    assert sorted(np.unique(images[1])) == [-1.0, 1.0]
    train(data, tmp_path / "run", config, progress=False)
    network = load_grasp_network(tmp_path / "run" / "last.pt")
    assert network.takes_mask and network.config == ArgNetConfig(input_channels=2, channels=8)
    sample = _blade("probe")
    assert network.maps(sample.depth, sample.mask).quality.shape == (1, 1, 96, 96)
    with pytest.raises(InputError, match="pass the mask"):
        network.maps(sample.depth)
    metrics = evaluate_folder(network, data / "val", tmp_path / "eval", EvalConfig(overlays=1, threads=1))
    assert metrics["n_images"] == 2
    assert json.loads((tmp_path / "eval" / "metrics.json").read_text())["n_images"] == 2
    import benchmark_scripts

    rows = benchmark_scripts.load("table1").table1(tmp_path, {"sim_test": data / "val", "cornell": data / "val"},
                                                   tmp_path / "table1", threads=1, size=96, runs=2, warmup=1)
    row = next(r for r in rows if r.get("checkpoint") == "run")
    assert row["input_channels"] == 2 and row["cornell"] is None and row["sim_test"]["n_images"] == 2
    assert "(depth + mask)" in (tmp_path / "table1" / "table1.md").read_text()


def test_a_depth_network_ignores_a_mask_and_a_mask_network_rejects_a_sample_without_one(data, tmp_path):
    train(data, tmp_path / "depth", TrainConfig(channels=8, size=96, batch_size=2, steps=1, checkpoint_every=1,
                                                validate_every=1, threads=1), progress=False)
    network = load_grasp_network(tmp_path / "depth" / "last.pt")
    sample = _blade("probe")
    assert not network.takes_mask
    torch.testing.assert_close(network.maps(sample.depth, sample.mask).quality, network.maps(sample.depth).quality)
    for name in ("train", "val"):  # samples without a mask file
        for file in (data / name).glob("*_mask.png"):
            file.unlink()
    with pytest.raises(MissingDataError, match="no \\*_mask.png"):
        JacquardImages(data / "train", 96, "stereo", False, 1.0, 0, mask_input=True).load(0)


def test_flattened_labels_counts_the_grasps_algorithm_1_hides(tmp_path):
    import benchmark_scripts
    from ssargsim.planning.ssargnet.separation import separate_target

    script = benchmark_scripts.load("flattened_labels")
    sample = _blade("0_knife")
    mask = sample.mask
    single = separate_target(mask, sample.depth)  # the blade (1 cm) lies below the target's mean depth
    labels = GraspRectangles(np.array([[25.0, 47.5], [60.0, 47.5]]), np.zeros(2), np.full(2, 20.0), np.full(2, 8.0))
    stored = GraspSample("0_knife", sample.rgb, single, mask, labels)
    write_jacquard_sample(tmp_path / "set" / "0_knife", stored, stereo_depth=single)
    counts = script.sample_counts(tmp_path / "set" / "0_knife", "stereo")
    assert counts == {"mask_px": 8 * 76, "flat_px": 8 * 46, "labels": 2, "labels_flat": 1}  # the blade's label
