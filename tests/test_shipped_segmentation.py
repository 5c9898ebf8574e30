"""The shipped segmentation networks load and reproduce the prediction stored by
benchmarks/segmentation_reference.py, and each carries its model card."""

import json

import numpy as np
import pytest

from ssargsim.paths import REPO_ROOT
from ssargsim.perception.segmentation.weights import SHIPPED
from ssargsim.perception.weights_file import weights_dir
import benchmark_scripts

REFERENCE = REPO_ROOT / "tests" / "data" / "segmentation_reference"


def _reference_module():
    return benchmark_scripts.load("segmentation_reference")


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_segmentation_reproduces_the_stored_prediction(name):
    assert (weights_dir() / f"{name}.pt").is_file(), f"assets/weights/{name}.pt is missing"
    stored = json.loads((REFERENCE / "predictions.json").read_text())["networks"][name]
    now = _reference_module().reference(REFERENCE / "input_rgb.png", name)
    assert len(now["scores"]) == len(stored["scores"]) >= 5
    np.testing.assert_allclose(now["scores"], stored["scores"], atol=1e-3)
    np.testing.assert_allclose(now["boxes"], stored["boxes"], atol=0.5)  # frame px
    np.testing.assert_allclose(now["areas"], stored["areas"], rtol=0.01)


@pytest.mark.parametrize("name", SHIPPED)
def test_every_shipped_segmentation_network_has_a_model_card(name):
    from ssargsim.perception.segmentation.weights import load_segmentation_network

    network = load_segmentation_network(weights_dir() / f"{name}.pt")
    card = (weights_dir() / f"{name}.md").read_text()
    assert "ssargsim train ssnet" in card and f"--model {network.kind}" in card
    assert f"Input: {network.input.upper()}" in card
