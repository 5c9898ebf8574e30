"""`ssargsim eval argnet` and benchmarks/table1.py: a tiny trained checkpoint scored on constructed,
Jacquard and Cornell samples; a perfect model scores 100 %; one-line errors, nothing written."""

import json
import os
import shutil
import sys
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from torch import nn

from ssargsim.cli import main
from ssargsim.datasets.jacquard import write_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import ConfigError, InputError, MissingDataError
from ssargsim.paths import SHARED_DIR
from ssargsim.perception.grasping.maps import GraspMaps
from ssargsim.perception.grasping.targets import rectangle_maps
from ssargsim.perception.structures import GraspRectangles
from ssargsim.training.argnet import resized_grasps, train
from ssargsim.training.config import TrainConfig
from ssargsim.perception.grasping import ArgNetConfig
from ssargsim.perception.grasping.networks import ARGNet
from ssargsim.perception.grasping import weights
from ssargsim.perception import weights_file
from ssargsim.perception.grasping.weights import GraspNetwork, export_grasp_network, load_grasp_network
from ssargsim.training.evaluation import EvalConfig, evaluate_folder, original_grasps
from cli_checks import cli_fails
import benchmark_scripts

JACQUARD = SHARED_DIR / "jacquard_samples"
CORNELL = SHARED_DIR / "cornell_samples"
KEYS = {"accuracy", "n_images", "model", "data", "weights", "step", "criterion"}


@pytest.fixture(autouse=True)
def _keep_gl(monkeypatch: pytest.MonkeyPatch) -> None:
    """main() may set MUJOCO_GL; undo it after each test."""
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


def _bar_sample(name: str, angle: float, shape: tuple[int, int] = (96, 96)) -> GraspSample:
    h, w = shape
    depth = np.full(shape, 0.78, np.float32)
    cy, cx = h // 2, w // 2
    if angle:
        depth[cy - 8 : cy + 8, cx - 38 : cx + 38] = 0.74
    else:
        depth[cy - 38 : cy + 38, cx - 8 : cx + 8] = 0.74
    grasps = GraspRectangles(np.array([[cx - 0.5, cy - 0.5]]), np.array([angle]), np.array([30.0]), np.array([10.0]))
    return GraspSample(name, np.zeros((h, w, 3), np.uint8), depth, depth < 0.76, grasps)


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> tuple[Path, Path]:
    """(data folder with train/ val/ and a dataset.json, checkpoint of a 2-step tiny ARG-Net)."""
    root = tmp_path_factory.mktemp("eval")
    data = root / "data"
    for part, count in (("train", 2), ("val", 3)):
        for k in range(count):
            sample = _bar_sample(f"bar{k}", np.pi / 2 if k % 2 else 0.0)
            write_jacquard_sample(data / part / f"{k}_bar{k}", sample, stereo_depth=sample.depth)
    empty = _bar_sample("empty", 0.0)
    write_jacquard_sample(data / "val" / "9_empty", GraspSample("empty", empty.rgb, empty.depth, empty.mask,
                                                                 GraspRectangles.empty()), stereo_depth=empty.depth)
    (data / "dataset.json").write_text("{}")
    torch.set_num_threads(1)
    config = TrainConfig(channels=8, size=96, batch_size=2, steps=2, checkpoint_every=2, validate_every=2, threads=1)
    train(data, root / "run", config, progress=False)
    return data, root / "run" / "last.pt"


@pytest.fixture(scope="module")
def real(tmp_path_factory) -> tuple[Path, Path]:
    """Two shared Jacquard samples and two Cornell samples, linked into folders of their own."""
    root = tmp_path_factory.mktemp("real")
    if not (JACQUARD.is_dir() and CORNELL.is_dir()):
        pytest.skip("no shared Jacquard / Cornell samples")
    for prefix in sorted(JACQUARD.rglob("*_grasps.txt"))[:2]:
        for file in prefix.parent.glob(prefix.name.removesuffix("_grasps.txt") + "_*"):
            (root / "jacquard").mkdir(exist_ok=True)
            os.symlink(file, root / "jacquard" / file.name)
    for prefix in sorted(CORNELL.glob("pcd*cpos.txt"))[:2]:
        for file in CORNELL.glob(prefix.name.removesuffix("cpos.txt") + "*"):
            (root / "cornell").mkdir(exist_ok=True)
            os.symlink(file, root / "cornell" / file.name)
    return root / "jacquard", root / "cornell"


_fails = cli_fails


def _read(out: Path) -> tuple[dict, list[dict], list[Path]]:
    metrics = json.loads((out / "metrics.json").read_text())
    per_image = [json.loads(line) for line in (out / "per_image.jsonl").read_text().splitlines()]
    return metrics, per_image, sorted((out / "overlays").glob("*.png"))


def test_the_cli_scores_a_simulated_set(trained, tmp_path, capsys):
    data, weights = trained
    out = tmp_path / "eval"
    assert main(["eval", "argnet", "--weights", str(weights), "--data", str(data / "val"), "--out", str(out),
                 "--overlays", "2", "--threads", "1"]) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 1 and "accuracy" in printed[0]
    metrics, per_image, overlays = _read(out)
    assert KEYS <= set(metrics) and metrics["model"] == "argnet" and metrics["step"] == 2
    assert metrics["data"]["format"] == "simulated" and metrics["n_unlabelled"] == 1
    assert metrics["n_images"] == len(per_image) == 3 and 0.0 <= metrics["accuracy"] <= 1.0
    assert metrics["accuracy"] == sum(r["correct"] for r in per_image) / 3
    assert {"name", "correct", "predicted", "best_iou"} <= set(per_image[0])
    assert len(overlays) == 2 and cv2.imread(str(overlays[0])).shape == (96, 4 * 96, 3)


def test_real_jacquard_and_cornell_folders_are_recognised_and_scored(trained, real, tmp_path):
    checkpoint = load_grasp_network(trained[1])
    for folder, fmt in zip(real, ("jacquard", "cornell")):
        evaluate_folder(checkpoint, folder, tmp_path / fmt, EvalConfig(overlays=12, threads=1))
        metrics, per_image, overlays = _read(tmp_path / fmt)
        assert metrics["data"]["format"] == fmt and metrics["n_images"] == len(per_image) == 2
        assert len(overlays) == 2 and KEYS <= set(metrics)


class _Oracle(nn.Module):
    """Returns the maps the ground truth draws, whatever the input."""

    def __init__(self, maps: np.ndarray) -> None:
        super().__init__()
        self.maps = torch.from_numpy(maps)[:, None]

    def forward(self, images: torch.Tensor) -> GraspMaps:
        return GraspMaps(*(m[None] for m in self.maps))


def test_a_model_that_draws_the_ground_truth_scores_everything(tmp_path):
    sample = _bar_sample("bar", np.pi / 2, shape=(120, 160))  # cropped to 120 x 120, resized to 96
    write_jacquard_sample(tmp_path / "data" / "0_bar", sample, stereo_depth=sample.depth)
    truth = resized_grasps(sample.grasps, sample.shape, 96)
    model = _Oracle(rectangle_maps(truth, (96, 96)))
    checkpoint = GraspNetwork(model, ArgNetConfig(), 96, "stereo", 0, 0)
    metrics = evaluate_folder(checkpoint, tmp_path / "data", tmp_path / "out", EvalConfig(overlays=0, threads=1))
    assert metrics["accuracy"] == 1.0
    [record] = [json.loads(line) for line in (tmp_path / "out" / "per_image.jsonl").read_text().splitlines()]
    assert record["best_iou"] > 0.5
    assert abs(record["predicted"]["x"] - sample.grasps.centers[0, 0]) < 2.5
    assert abs(record["predicted"]["y"] - sample.grasps.centers[0, 1]) < 2.5


def test_in_mask_takes_the_best_grasp_on_the_object_not_a_brighter_peak_beside_it(tmp_path):
    sample = _bar_sample("bar", np.pi / 2, shape=(120, 160))  # cropped to 120 x 120, resized to 96
    write_jacquard_sample(tmp_path / "data" / "0_bar", sample, stereo_depth=sample.depth)
    maps = rectangle_maps(resized_grasps(sample.grasps, sample.shape, 96), (96, 96)).copy()
    maps[0, 4:12, 4:12] = 2.0  # a stronger quality peak on the table, off the bar's mask
    checkpoint = GraspNetwork(_Oracle(maps), ArgNetConfig(), 96, "stereo", 0, 0)
    scored = {in_mask: evaluate_folder(checkpoint, tmp_path / "data", tmp_path / f"out{in_mask}",
                                       EvalConfig(overlays=0, threads=1, in_mask=in_mask))
              for in_mask in (False, True)}
    assert scored[False]["accuracy"] == 0.0 and scored[True]["accuracy"] == 1.0
    assert scored[True]["in_mask"] is True and scored[False]["in_mask"] is False


def test_the_centroid_prior_needs_the_mask(tmp_path, capsys):
    line = cli_fails(["eval", "argnet", "--weights", "default", "--data", str(tmp_path), "--centroid-prior", "3",
                      "--out", str(tmp_path / "out")], capsys)
    assert "give --in-mask too" in line and not (tmp_path / "out").exists()


def test_separation_flattens_a_tilted_background_before_the_network(tmp_path):
    sample = _bar_sample("bar", 0.0, shape=(96, 96))
    depth = sample.depth + np.linspace(-0.05, 0.05, 96, dtype=np.float32)[None, :] * ~sample.mask
    tilted = GraspSample(sample.name, sample.rgb, depth.astype(np.float32), sample.mask, sample.grasps)
    write_jacquard_sample(tmp_path / "data" / "0_bar", tilted, stereo_depth=tilted.depth)
    seen = []

    class _Recorder(nn.Module):
        def forward(self, images):
            seen.append(images.clone())
            return GraspMaps(*(torch.zeros_like(images) for _ in range(4)))

    network = GraspNetwork(_Recorder(), ArgNetConfig(), 96, "stereo", 0, 0)
    for separate in (False, True):
        metrics = evaluate_folder(network, tmp_path / "data", tmp_path / f"out{separate}",
                                  EvalConfig(overlays=0, threads=1, separate=separate))
        assert metrics["separated"] is separate
    raw, flat = (x[0, 0].numpy() for x in seen)
    background = ~sample.mask
    assert np.ptp(raw[background]) > 1.0 and np.ptp(flat[background]) == 0.0  # Algorithm 1: one flat level


def test_rectangles_map_back_to_the_original_image():
    grasps = GraspRectangles(np.array([[100.0, 50.0]]), np.array([0.4]), np.array([20.0]), np.array([10.0]))
    back = original_grasps(resized_grasps(grasps, (100, 200), 40), (100, 200), 40)
    np.testing.assert_allclose(back.centers, grasps.centers)
    np.testing.assert_allclose(back.openings, grasps.openings)


def test_missing_shipped_weights_say_what_to_do(trained, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(weights_file, "weights_dir", lambda: tmp_path / "assets")
    out = tmp_path / "eval"
    line = _fails(["eval", "argnet", "--weights", "default", "--data", str(trained[0]), "--out", str(out)], capsys)
    assert "shipped argnet weights are missing" in line and "--weights" in line
    assert not out.exists()
    with pytest.raises(MissingDataError, match="shipped grconvnet"):
        weights.resolve_weights("grconvnet")
    assert weights.resolve_weights("runs/last.pt") == Path("runs/last.pt")


def test_train_export_ships_the_run_with_its_provenance(trained, tmp_path, capsys):
    out = tmp_path / "shipped" / "argnet.pt"
    assert main(["train", "export", str(trained[1].parent), "--out", str(out)]) == 0
    network = load_grasp_network(out)
    assert network.name == "argnet" and network.step == 2
    assert network.metadata["data"]["path"] == str(trained[0].resolve())
    assert [entry["step"] for entry in network.metadata["log"]] == [2]
    assert "no last.pt" in _fails(["train", "export", str(tmp_path), "--out", str(tmp_path / "x.pt")], capsys)
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "last.pt").write_text("not a checkpoint")
    assert "not a network weights file" in _fails(["train", "export", str(tmp_path / "junk"), "--out",
                                                 str(tmp_path / "x.pt")], capsys)
    assert not (tmp_path / "x.pt").exists()


def test_exported_weights_are_small_and_predict_the_same(trained, tmp_path):
    shipped = export_grasp_network(trained[1], tmp_path / "argnet.pt", {"note": "test"})
    assert shipped.stat().st_size < 0.6 * trained[1].stat().st_size  # no optimiser state
    full, small = load_grasp_network(trained[1]), load_grasp_network(shipped)
    assert small.metadata == {"note": "test"} and small.training == full.training and small.step == full.step
    depth = np.full((96, 96), 0.5, np.float32)
    depth[30:60, 40:50] = 0.45
    a, b = full.maps(depth), small.maps(depth)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x.numpy(), y.numpy())


def test_bad_data_or_weights_fail_in_one_line_and_write_nothing(trained, tmp_path, capsys):
    out = tmp_path / "eval"
    assert "no such data folder" in _fails(["eval", "argnet", "--weights", str(trained[1]), "--data",
                                            str(tmp_path / "nowhere"), "--out", str(out)], capsys)
    (tmp_path / "empty").mkdir()
    assert "no Jacquard-format" in _fails(["eval", "argnet", "--weights", str(trained[1]), "--data",
                                           str(tmp_path / "empty"), "--out", str(out)], capsys)
    (tmp_path / "junk.pt").write_text("not a checkpoint")
    assert "not a network weights file" in _fails(["eval", "argnet", "--weights", str(tmp_path / "junk.pt"),
                                                       "--data", str(trained[0]), "--out", str(out)], capsys)
    assert not out.exists()
    with pytest.raises(ConfigError):
        EvalConfig(overlays=-1)


def test_table1_lists_missing_checkpoints_as_not_trained(trained, real, tmp_path):
    table1 = benchmark_scripts.load("table1")
    (tmp_path / "weights" / "tiny").mkdir(parents=True)
    shutil.copy(trained[1], tmp_path / "weights" / "tiny" / "last.pt")
    out = tmp_path / "table"
    rows = table1.table1(tmp_path / "weights", {"sim_test": trained[0] / "val", "jacquard": real[0], "cornell": None},
                         out, threads=1, size=96, runs=2, warmup=1)
    assert [(r["model"], r["checkpoint"]) for r in rows] == [("argnet", "tiny"), ("baseline", None),
                                                            ("grconvnet", None)]
    text = (out / "table1.md").read_text()
    assert text.count("not trained") == 2 and "(96.2)" in text and "| n/a |" in text
    saved = json.loads((out / "table1.json").read_text())
    assert saved["rows"][0]["jacquard"]["n_images"] == 2 and saved["rows"][0]["ms"]["folded"] > 0
    assert (out / "evals" / "tiny" / "sim_test" / "metrics.json").is_file()


def test_table1_only_measures_the_named_rows_and_keeps_the_others(trained, real, tmp_path):
    table1 = benchmark_scripts.load("table1")
    for name in ("a", "b"):
        (tmp_path / "weights" / name).mkdir(parents=True)
        shutil.copy(trained[1], tmp_path / "weights" / name / "last.pt")
    out, sets = tmp_path / "table", {"sim_test": trained[0] / "val", "jacquard": None, "cornell": None}
    with pytest.raises(table1.InputError, match="run without --only first"):
        table1.table1(tmp_path / "weights", sets, out, threads=1, size=96, runs=2, warmup=1, only=["b"])
    table1.table1(tmp_path / "weights", sets, out, threads=1, size=96, runs=2, warmup=1)
    before = {r["checkpoint"]: r for r in json.loads((out / "table1.json").read_text())["rows"]}
    with pytest.raises(table1.InputError, match="no such checkpoint"):
        table1.table1(tmp_path / "weights", sets, out, threads=1, size=96, runs=2, warmup=1, only=["c"])
    rows = table1.table1(tmp_path / "weights", sets, out, threads=1, size=96, runs=2, warmup=1, only=["b"])
    assert [r["checkpoint"] for r in rows] == ["a", "b", None, None]
    after = {r["checkpoint"]: r for r in json.loads((out / "table1.json").read_text())["rows"]}
    assert after["a"] == before["a"]  # kept as it was, latency and all
    assert after["b"]["sim_test"]["n_images"] == before["b"]["sim_test"]["n_images"]
    assert "| ARG-Net | a |" in (out / "table1.md").read_text()


def test_object_overlays_draws_each_network_on_the_named_objects_images(trained, tmp_path, monkeypatch, capsys):
    data, checkpoint = trained
    overlays = benchmark_scripts.load("object_overlays")
    out = tmp_path / "bar1.jpg"
    monkeypatch.setattr(sys, "argv", ["object_overlays", "--data", str(data / "val"), "--object", "bar1",
                                      "--eval", f"a={checkpoint}", "--eval", f"b={checkpoint}", "--out", str(out)])
    overlays.main()
    picture = cv2.imread(str(out))
    size = 96  # the tiny network's view
    assert picture.shape == (overlays.TITLE_PX + size, 2 * overlays.PANELS * size, 3)  # one image, two networks
    assert "a: " in capsys.readouterr().out
    with pytest.raises(MissingDataError, match="no sample of object 'spoon'"):
        overlays.object_subset(data / "val", "spoon", 4, tmp_path)


def test_attention_split_by_radius_on_a_disc_weighted_in_its_middle():
    attention = benchmark_scripts.load("attention_maps")
    rows, cols = np.mgrid[0:41, 0:41]
    r = np.hypot(rows - 20, cols - 20)
    mask = r <= 20
    rms = np.sqrt((r[mask] ** 2).mean())  # 20 / sqrt(2) for a uniform disc, about 14.1 px
    weights = np.where(r < 0.5 * rms, 1.0, 0.25)
    middle, outer, correlation = attention.split_by_radius(weights, mask)
    assert (middle, outer) == (1.0, 0.25)
    assert correlation < -0.5


def test_attention_maps_need_a_network_with_cbam():
    attention = benchmark_scripts.load("attention_maps")
    baseline = GraspNetwork(ARGNet(ArgNetConfig(channels=8, attention=False)).eval(), ArgNetConfig(channels=8, attention=False),
                            64, "stereo", 0, 0)
    with pytest.raises(InputError, match="no CBAM"):
        attention.spatial_weights(baseline, np.zeros((1, 64, 64), np.float32))
    argnet = GraspNetwork(ARGNet(ArgNetConfig(channels=8)).eval(), ArgNetConfig(channels=8), 64, "stereo", 0, 0)
    maps = attention.spatial_weights(argnet, np.zeros((1, 64, 64), np.float32))
    assert len(maps) == ArgNetConfig().residual_modules and maps[0].shape == (64, 64)
    assert all(((m > 0) & (m < 1)).all() for m in maps)
