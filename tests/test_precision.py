"""Inference precision: float32, or bfloat16 through CPU autocast, for both networks and the planners."""

import warnings

import cv2
import numpy as np
import pytest
import torch

from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.harness import planner_context
from ssargsim.datasets.coco import read_depth_png
from ssargsim.errors import ConfigError
from ssargsim.paths import REPO_ROOT
from ssargsim.perception.grasping.config import ArgNetConfig
from ssargsim.perception.grasping.networks import build_network
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.perception.precision import check_precision
from ssargsim.perception.segmentation.weights import load_segmentation_network
from ssargsim.perception.weights_file import weights_dir
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.registry import make_planner

REFERENCE = REPO_ROOT / "tests" / "data" / "segmentation_reference"


def test_an_unknown_precision_is_refused_everywhere_it_is_set():
    with pytest.raises(ConfigError, match="float32, bfloat16"):
        check_precision("float16")
    with pytest.raises(ConfigError, match="precision"):
        PlannerContext(precision="half")
    with pytest.raises(ConfigError, match="precision"):
        HarnessConfig(precision="half")
    with pytest.raises(ConfigError, match="precision"):
        GraspNetwork(torch.nn.Identity(), ArgNetConfig(), 64, "stereo", 0, 0, precision="int8")


def test_the_run_precision_reaches_the_planners_networks():
    assert planner_context(HarnessConfig(precision="bfloat16")).precision == "bfloat16"
    planner = make_planner("ss-argnet", PlannerContext(precision="bfloat16"))
    assert planner.network.precision == "bfloat16"
    assert planner.segmenter.network.precision == "bfloat16"
    assert make_planner("grconvnet", PlannerContext()).network.precision == "float32"


def test_bfloat16_grasp_maps_are_float32_and_close_to_the_float32_ones():
    torch.manual_seed(0)
    model = build_network(ArgNetConfig()).eval().to(memory_format=torch.channels_last)
    image = torch.rand(1, 1, 64, 64) * 2 - 1
    exact = GraspNetwork(model, ArgNetConfig(), 64, "stereo", 0, 0).predict(image)
    rounded = GraspNetwork(model, ArgNetConfig(), 64, "stereo", 0, 0, precision="bfloat16").predict(image)
    for a, b in zip(exact, rounded):
        assert b.dtype == torch.float32 and b.shape == a.shape
        assert (a - b).abs().max() <= 0.05 * max(float(a.abs().max()), 1e-3)
    assert not all(torch.equal(a, b) for a, b in zip(exact, rounded))  # it did run in bfloat16


def test_bfloat16_segmentation_finds_the_float32_instances_on_the_stored_frame():
    torch.set_num_threads(1)
    rgb = cv2.cvtColor(cv2.imread(str(REFERENCE / "input_rgb.png"), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
    depth = read_depth_png(REFERENCE / "input_depth.png")
    found = {p: load_segmentation_network(weights_dir() / "ssnet_rgbd.pt", p).segment(rgb, depth, score_threshold=0.5)
             for p in ("float32", "bfloat16")}
    exact, rounded = found["float32"].masks.masks, found["bfloat16"].masks.masks
    assert rounded.dtype == bool and rounded.shape[1:] == exact.shape[1:]
    assert found["bfloat16"].scores.dtype == found["float32"].scores.dtype
    assert abs(len(rounded) - len(exact)) <= 1 and len(exact) >= 5
    best = [max((m & r).sum() / (m | r).sum() for r in rounded) for m in exact]  # each float32 mask's match
    assert np.median(best) > 0.9


def test_bfloat16_warns_once_on_a_cpu_without_bfloat16_units(monkeypatch):
    from ssargsim.perception import precision

    assert precision.has_bfloat16_units(["avx2", "fma", "avx512_bf16"]) is True
    assert precision.has_bfloat16_units(["avx2", "amx_bf16"]) is True
    assert precision.has_bfloat16_units(["avx2", "fma"]) is False
    assert precision.has_bfloat16_units(None) is None
    monkeypatch.setattr(precision, "cpu_vector_extensions", lambda: ["avx", "avx2", "fma"])
    precision._warn_if_emulated.cache_clear()
    try:
        with pytest.warns(RuntimeWarning, match="without AVX-512 BF16 or AMX .*avx, avx2, fma.*--precision float32"):
            precision.autocast("bfloat16")
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            precision.autocast("bfloat16")  # once per process
            precision.autocast("float32")
        monkeypatch.setattr(precision, "cpu_vector_extensions", lambda: ["avx2", "avx512_bf16"])
        precision._warn_if_emulated.cache_clear()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            precision.autocast("bfloat16")
    finally:
        precision._warn_if_emulated.cache_clear()
