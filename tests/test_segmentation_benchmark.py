"""benchmarks/segmentation.py end to end on tiny networks and a tiny COCO set."""

import json
import sys

import torch

from segmentation_data import FRAME, TINY_DETECTOR, TINY_SWIN, write_tiny_coco
from ssargsim.perception.segmentation import MaskRCNNConfig, SSNetConfig
from ssargsim.perception.segmentation.config import ResNetConfig
from ssargsim.perception.segmentation.meta_arch import build_maskrcnn, build_ssnet
from ssargsim.perception.segmentation.weights import network_record
import benchmark_scripts


def test_the_benchmark_compares_both_models_on_every_set(tmp_path, monkeypatch):
    torch.manual_seed(0)
    data = write_tiny_coco(tmp_path / "data", {"val": 2})
    files = {}
    for kind, config, build in (("ssnet", SSNetConfig(swin=TINY_SWIN, detector=TINY_DETECTOR), build_ssnet),
                                ("ssnet_rgbd", SSNetConfig(input_channels=4, swin=TINY_SWIN, detector=TINY_DETECTOR),
                                 build_ssnet),
                                ("maskrcnn", MaskRCNNConfig(resnet=ResNetConfig(depth=18), detector=TINY_DETECTOR),
                                 build_maskrcnn)):
        files[kind] = tmp_path / f"{kind}.pt"
        torch.save(network_record(config, 1.0, FRAME) | {"model": build(config).state_dict(), "step": 0}, files[kind])
    module = benchmark_scripts.load("segmentation")
    out = tmp_path / "out"
    monkeypatch.setattr(sys, "argv", ["segmentation.py", "--data", str(data), "--ssnet", str(files["ssnet"]),
                                      "--maskrcnn", str(files["maskrcnn"]), "--also", str(files["ssnet_rgbd"]),
                                      "--threads", "1", "--runs", "1",
                                      "--warmup", "0", "--overlays", "0", "--out", str(out)])
    module.main()
    results = json.loads((out / "segmentation.json").read_text())["results"]
    assert set(results) == {"ssnet", "maskrcnn", "ssnet_rgbd"}
    assert results["ssnet_rgbd"]["input"] == "rgbd" and results["ssnet_rgbd"]["kind"] == "ssnet"
    for model in results.values():
        assert model["latency_ms"]["frame"]["median"] > 0
        metrics = model["sets"]["data"]
        assert metrics["n_images"] == 2 and 0.0 <= metrics["mean_iou"] <= 1.0
    text = (out / "segmentation.md").read_text()
    assert "0.743" in text and "0.718" in text and "SS-Net (RGB-D)" in text
