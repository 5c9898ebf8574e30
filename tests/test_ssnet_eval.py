"""Segmentation networks after training: export and load, `ssargsim eval ssnet`, `ssargsim segment`,
and their one-line errors that write nothing."""

import json
import os
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch

from cli_checks import cli_fails
from segmentation_data import FRAME, frame, tiny_config, write_tiny_coco
from ssargsim.cli import main
from ssargsim.datasets.coco import CocoSegmentation
from ssargsim.errors import ConfigError, InputError, MissingDataError
from ssargsim.paths import REPO_ROOT
from ssargsim.perception.segmentation import SSNetConfig
from ssargsim.perception.segmentation import weights
from ssargsim.perception import weights_file
from ssargsim.perception.segmentation.weights import (
    config_from_dict, export_segmentation_network, load_segmentation_network, resolve_segmentation_weights,
)
from ssargsim.training.ssnet import train

METRICS = ("mean_iou", "recall_50", "ap", "ap50")


@pytest.fixture(autouse=True)
def _keep_gl_and_threads(monkeypatch):
    """main() may set MUJOCO_GL and the thread count; undo both after each test."""
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    threads = torch.get_num_threads()
    yield
    torch.set_num_threads(threads)


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """(data folder with train, val and test parts, the run folder of 30 steps of a tiny SS-Net)."""
    root = tmp_path_factory.mktemp("ssnet")
    data = write_tiny_coco(root / "data", {"train": 6, "val": 2, "test": 3})
    train(data, root / "run", tiny_config(steps=30, validate_every=30, checkpoint_every=30), progress=False,
          command="ssargsim train ssnet --data data --out run")
    torch.set_num_threads(1)
    return data, root / "run"


def test_export_halves_the_file_and_the_loaded_networks_segment_alike(trained, tmp_path):
    data, run = trained
    out = tmp_path / "shipped" / "ssnet.pt"
    assert main(["train", "export", str(run), "--out", str(out)]) == 0  # one export command for both kinds of run
    assert out.stat().st_size < 0.4 * (run / "last.pt").stat().st_size  # float16, no optimiser
    checkpoint, shipped = load_segmentation_network(run / "last.pt"), load_segmentation_network(out)
    assert shipped.kind == "ssnet" and shipped.input == "rgb" and shipped.step == 30
    assert shipped.window(1280, 720).width == 1280 and shipped.parameters == checkpoint.parameters
    assert shipped.metadata["commands"] == ["ssargsim train ssnet --data data --out run"]
    assert [entry["step"] for entry in shipped.metadata["log"]] == [30]
    assert shipped.training == checkpoint.training and shipped.training["steps"] == 30
    assert not shipped.model.training
    sample = CocoSegmentation(data, "test")[0]
    a, b = (network.segment(sample.rgb, score_threshold=0.0) for network in (checkpoint, shipped))
    assert len(a) == len(b) > 0 and a.image_size == (FRAME[1], FRAME[0])
    np.testing.assert_allclose(a.scores, b.scores, atol=2e-3)
    assert np.diag(a.masks.iou(b.masks)).mean() > 0.95


def test_a_fine_tuned_run_ships_the_provenance_of_the_weights_it_started_from(trained, tmp_path, monkeypatch):
    data, run = trained
    first = tmp_path / "first.pt"
    assert main(["train", "export", str(run), "--out", str(first)]) == 0
    train(data, tmp_path / "tuned", tiny_config(steps=2, init=str(first)), progress=False, command="tune")
    shipped = tmp_path / "tuned.pt"
    assert main(["train", "export", str(tmp_path / "tuned"), "--out", str(shipped)]) == 0
    start = load_segmentation_network(shipped).metadata["init"]
    assert start["weights"] == str(first) and start["step"] == 30
    assert start["metadata"]["commands"] == ["ssargsim train ssnet --data data --out run"]
    monkeypatch.syspath_prepend(str(REPO_ROOT / "benchmarks"))
    from segmentation_cards import card
    text = card(shipped, None, tmp_path / "none.json")
    assert "## Started from" in text and "ssargsim train ssnet --data data --out run" in text and "      tune" in text


def test_configs_come_back_from_their_dict_form():
    config = SSNetConfig(input_channels=4)
    as_json = json.loads(json.dumps(weights.network_record(config, 0.8, (1280, 720))["network"]["config"]))
    assert config_from_dict(SSNetConfig, as_json) == config
    with pytest.raises(ConfigError, match="no fields"):
        config_from_dict(SSNetConfig, {"colour": 1})


def test_eval_writes_metrics_per_arrangement_and_split_per_image_results_and_overlays(trained, tmp_path):
    data, run = trained
    out = tmp_path / "eval"
    assert main(["eval", "ssnet", "--weights", str(run / "last.pt"), "--data", str(data), "--overlays", "2",
                 "--threads", "1", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert all(key in metrics for key in METRICS) and metrics["data"]["parts"] == ["test", "val"]
    assert metrics["n_images"] == 5 and set(metrics["arrangement"]) == {"adjacent", "stacked"}
    assert set(metrics["split"]) == {"pool"}
    assert all(key in metrics["arrangement"]["stacked"] for key in METRICS)
    assert all(0.0 <= metrics[key] <= 1.0 for key in METRICS)
    records = [json.loads(line) for line in (out / "per_image.jsonl").read_text().splitlines()]
    assert len(records) == 5 and all(len(r["ious"]) == r["n_ground_truth"] > 0 for r in records)
    overlays = sorted((out / "overlays").glob("*.png"))
    assert [p.name for p in overlays] == ["000_test_000008.png", "001_test_000009.png"]
    picture = cv2.imread(str(overlays[0]))
    assert picture.shape == (360, 3 * 640, 3)  # image | ground truth | prediction, 360 px high

    only = tmp_path / "val_only"
    assert main(["eval", "ssnet", "--weights", str(run / "last.pt"), "--data", str(data), "--part", "val",
                 "--overlays", "0", "--threads", "1", "--out", str(only)]) == 0
    assert json.loads((only / "metrics.json").read_text())["n_images"] == 2 and not list(only.glob("overlays/*"))


def _write_frame_files(folder: Path, depth_size: tuple[int, int] = FRAME) -> tuple[Path, Path]:
    rgb, depth, _ = frame(42)
    folder.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(folder / "color.png"), rgb[..., ::-1])
    millimetres = cv2.resize(np.round(depth * 1000).astype(np.uint16), depth_size, interpolation=cv2.INTER_NEAREST)
    cv2.imwrite(str(folder / "depth.png"), millimetres)
    return folder / "color.png", folder / "depth.png"


def test_segment_writes_masks_and_an_overlay_of_any_image(trained, tmp_path):
    _, run = trained
    rgb, depth = _write_frame_files(tmp_path / "frame")
    out = tmp_path / "seg"
    assert main(["segment", "--rgb", str(rgb), "--depth", str(depth), "--weights", str(run / "last.pt"),
                 "--score-threshold", "0", "--threads", "1", "--out", str(out)]) == 0
    summary = json.loads((out / "instances.json").read_text())
    found = np.load(out / "masks.npz")
    n = len(summary["instances"])
    assert n > 0 and found["masks"].shape == (n, FRAME[1], FRAME[0]) and found["masks"].dtype == bool
    assert found["boxes"].shape == (n, 4) and np.all(np.diff(found["scores"]) <= 0)
    ids = cv2.imread(str(out / "masks.png"), cv2.IMREAD_UNCHANGED)
    assert ids.dtype == np.uint16 and ids.shape == (FRAME[1], FRAME[0]) and ids.max() <= n
    assert np.array_equal(ids == 1, found["masks"][0])  # the best instance lies on top
    assert cv2.imread(str(out / "overlay.png")).shape == (FRAME[1], 2 * FRAME[0], 3)
    assert summary["window"] == {"u0": 0, "v0": 0, "width": FRAME[0], "height": FRAME[1]}
    assert main(["segment", "--rgb", str(rgb), "--weights", str(run / "last.pt"), "--window", "20", "10", "120", "70",
                 "--threads", "1", "--out", str(tmp_path / "window")]) == 0
    assert json.loads((tmp_path / "window" / "instances.json").read_text())["window"]["u0"] == 20


def test_an_rgbd_network_needs_the_depth(tmp_path):
    data = write_tiny_coco(tmp_path / "data", {"train": 2, "val": 1})
    train(data, tmp_path / "rgbd", tiny_config(input="rgbd", steps=2), progress=False)
    network = load_segmentation_network(tmp_path / "rgbd" / "last.pt")
    rgb, depth, _ = frame(3)
    assert network.input == "rgbd" and network.config.input_channels == 4
    assert network.segment(rgb, depth, score_threshold=0.0).image_size == (FRAME[1], FRAME[0])
    with pytest.raises(InputError, match="takes RGB-D; give the depth"):
        network.segment(rgb)


def test_bad_images_fail_in_one_line_and_write_nothing(trained, tmp_path, capsys):
    _, run = trained
    rgb, depth = _write_frame_files(tmp_path / "frame")
    _, small_depth = _write_frame_files(tmp_path / "small", depth_size=(80, 45))
    junk = tmp_path / "junk.png"
    junk.write_text("not an image")
    out = tmp_path / "seg"
    base = ["segment", "--weights", str(run / "last.pt"), "--out", str(out)]
    assert "no such file" in cli_fails([*base, "--rgb", str(tmp_path / "none.png")], capsys)
    assert "not an 8-bit colour image" in cli_fails([*base, "--rgb", str(junk)], capsys)
    assert "not a 16-bit" in cli_fails([*base, "--rgb", str(rgb), "--depth", str(junk)], capsys)
    line = cli_fails([*base, "--rgb", str(rgb), "--depth", str(small_depth)], capsys)
    assert "is 80 x 45 but --rgb" in line and "registered" in line
    assert "reaches past" in cli_fails([*base, "--rgb", str(rgb), "--window", "100", "0", "100", "90"], capsys)
    assert "score threshold" in cli_fails([*base, "--rgb", str(rgb), "--score-threshold", "2"], capsys)
    assert not out.exists()


def test_bad_weights_and_data_fail_in_one_line_and_write_nothing(trained, tmp_path, capsys, monkeypatch):
    data, run = trained
    junk = tmp_path / "junk.pt"
    junk.write_text("not a checkpoint")
    grasp = tmp_path / "grasp.pt"
    torch.save({"network": {"kind": "argnet", "config": {}}, "model": {}}, grasp)
    out = tmp_path / "eval"
    base = ["eval", "ssnet", "--data", str(data), "--out", str(out)]
    assert "is not a network weights file" in cli_fails([*base, "--weights", str(junk)], capsys)
    assert "not a segmentation network" in cli_fails([*base, "--weights", str(grasp)], capsys)
    assert "no such weights file" in cli_fails([*base, "--weights", str(tmp_path / "none.pt")], capsys)
    line = cli_fails(["eval", "ssnet", "--weights", str(run / "last.pt"), "--data", str(tmp_path / "none"),
                      "--out", str(out)], capsys)
    assert "no such folder" in line
    assert "no COCO part ['nope']" in cli_fails([*base, "--weights", str(run / "last.pt"), "--part", "nope"], capsys)
    monkeypatch.setattr(weights_file, "weights_dir", lambda: tmp_path / "no_weights")
    line = cli_fails([*base, "--weights", "default"], capsys)
    assert "shipped ssnet weights are missing" in line and "--weights" in line
    rgb, _ = _write_frame_files(tmp_path / "frame")
    assert "shipped maskrcnn weights are missing" in cli_fails(
        ["segment", "--rgb", str(rgb), "--weights", "maskrcnn", "--out", str(out)], capsys)
    assert "no last.pt" in cli_fails(["train", "export", str(tmp_path), "--out", str(tmp_path / "x.pt")], capsys)
    assert not out.exists() and not (tmp_path / "x.pt").exists()


def test_shipped_names_resolve_under_the_weights_folder(tmp_path, monkeypatch):
    monkeypatch.setattr(weights_file, "weights_dir", lambda: tmp_path)
    (tmp_path / "ssnet.pt").write_bytes(b"")
    assert resolve_segmentation_weights("default") == resolve_segmentation_weights("ssnet") == tmp_path / "ssnet.pt"
    assert resolve_segmentation_weights("runs/last.pt") == Path("runs/last.pt")
    with pytest.raises(MissingDataError, match="shipped maskrcnn"):
        resolve_segmentation_weights("maskrcnn")


def test_export_refuses_a_file_that_does_not_load(tmp_path):
    junk = tmp_path / "last.pt"
    torch.save({"network": {"kind": "ssnet", "config": {"input_channels": 7}}, "model": {}, "window": {}}, junk)
    with pytest.raises(InputError, match="not a segmentation-network file"):
        export_segmentation_network(junk, tmp_path / "out.pt")
    assert not (tmp_path / "out.pt").exists()
