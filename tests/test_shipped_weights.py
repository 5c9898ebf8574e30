"""The shipped grasp networks load and reproduce the prediction stored by benchmarks/grasp_reference.py."""

import json
from dataclasses import replace

import numpy as np
import pytest

from ssargsim.paths import REPO_ROOT
from ssargsim.perception.grasping.weights import SHIPPED, load_grasp_network
from ssargsim.perception.weights_file import weights_dir
import benchmark_scripts

REFERENCE = REPO_ROOT / "tests" / "data" / "grasp_reference"
PRESENT = [name for name in SHIPPED if (weights_dir() / f"{name}.pt").is_file()]
"""The grasp networks shipped so far (benchmarks/table1.py lists the others as not trained)."""
MODEL_AND_VIEW = {"argnet_object": ("argnet", "object"), "argnet_tools5k": ("argnet", "workspace"),
                  "grconvnet_tools5k": ("grconvnet", "workspace"), "argnet_mask_tools5k": ("argnet", "workspace"),
                  "baseline_mask_tools5k": ("baseline", "workspace")}
"""A shipped file's model and input view where its name is not its model's (default: (name, workspace))."""


def _stored() -> dict:
    return json.loads((REFERENCE / "predictions.json").read_text())["networks"]


def _reference_module():
    return benchmark_scripts.load("grasp_reference")


def test_argnet_is_shipped():
    assert "argnet" in PRESENT, "assets/weights/argnet.pt is missing: `--weights default` needs it"


@pytest.mark.parametrize("name", PRESENT)
def test_shipped_weights_reproduce_the_stored_prediction(name):
    stored = _stored()
    assert name in stored, f"no stored prediction for {name}; run benchmarks/grasp_reference.py"
    network = load_grasp_network(weights_dir() / f"{name}.pt")
    model, view = MODEL_AND_VIEW.get(name, (name, "workspace"))
    assert network.name == model and network.view == view and network.size == 240
    now = _reference_module().reference(np.load(REFERENCE / "input_depth.npy"), name,
                                        np.load(REFERENCE / "input_mask.npy"))
    # map sums over 240 x 240 px: 0.1 is 2e-6 a pixel, what other CPUs' vector kernels differ by
    # (grconvnet's angle map on an AVX2-only host: 0.028)
    np.testing.assert_allclose(now["sums"], stored[name]["sums"], rtol=1e-4, atol=0.1)
    np.testing.assert_allclose(now["maxima"], stored[name]["maxima"], rtol=1e-4, atol=1e-4)
    for key, values in stored[name]["grasps"].items():
        np.testing.assert_allclose(now["grasps"][key], values, rtol=1e-4, atol=1e-4, err_msg=key)


@pytest.mark.parametrize("name", PRESENT)
def test_every_shipped_network_has_a_model_card(name):
    card = (weights_dir() / f"{name}.md").read_text()
    assert "## Data" in card and "## Training" in card and "## Measured (Table I)" in card
    assert "ssargsim train argnet" in card


@pytest.mark.skipif("argnet_object" not in PRESENT, reason="assets/weights/argnet_object.pt is not shipped")
def test_the_object_view_planner_is_built_on_the_object_view_network():
    from ssargsim.planning.registry import make_planner

    planner = make_planner("ss-argnet-object-view")
    assert planner.network.view == "object" and planner.network.object_view_m == pytest.approx(0.25)
    assert make_planner("ss-argnet").network.view == "workspace"


@pytest.mark.skipif("argnet" not in PRESENT, reason="assets/weights/argnet.pt is not shipped")
def test_the_verified_planner_is_the_cascade_with_the_check():
    from ssargsim.planning.registry import make_planner

    planner = make_planner("ss-argnet-verified")
    assert planner.config.verify is not None and planner.dof == 7 and not planner.privileges
    assert make_planner("ss-argnet").config.verify is None
    assert make_planner("ss-argnet-verified-4dof").dof == 4
    rgbd = make_planner("ss-argnet-verified-4dof-rgbd")
    assert rgbd.dof == 4 and rgbd.config.verify is not None and rgbd.segmenter.network.input == "rgbd"
    plus_rgbd = make_planner("ss-argnet-plus-rgbd")
    assert plus_rgbd.config == make_planner("ss-argnet-plus").config and plus_rgbd.segmenter.network.input == "rgbd"
    assert {role: path.name for role, path in plus_rgbd.weights.items()} == {"grasp": "argnet.pt",
                                                                             "segmentation": "ssnet_rgbd.pt"}
    assert {role: path.name for role, path in make_planner("grconvnet").weights.items()} == {"grasp": "grconvnet.pt"}
    centroid, plain = make_planner("ss-argnet-centroid").config, make_planner("ss-argnet").config
    assert centroid == replace(plain, decode=replace(plain.decode, centroid_prior=3.0)) and plain.decode.centroid_prior is None
    balanced, plus = make_planner("ss-argnet-plus-balanced").config, make_planner("ss-argnet-plus").config
    assert plus.verify.balance_m is None and balanced == replace(plus, verify=replace(plus.verify, balance_m=0.02))


@pytest.mark.skipif(not {"argnet_tools5k", "grconvnet_tools5k", "baseline"} <= set(PRESENT),
                    reason="the 5,000-sample networks and the Baseline are not all shipped")
def test_a_runs_grasp_weights_replace_the_planners_own_and_nothing_else():
    from ssargsim.errors import ConfigError, UnknownPlannerError
    from ssargsim.planning.context import PlannerContext
    from ssargsim.planning.registry import make_planner

    def grasp_file(name: str, weights: str | None) -> str:
        return make_planner(name, PlannerContext(grasp_weights=weights)).weights["grasp"].name

    plus, swapped = make_planner("ss-argnet-plus"), make_planner("ss-argnet-plus", PlannerContext(grasp_weights="argnet_tools5k"))
    assert swapped.config == plus.config and swapped.weights["segmentation"] == plus.weights["segmentation"]
    assert swapped.weights["grasp"].name == "argnet_tools5k.pt" and plus.weights["grasp"].name == "argnet.pt"
    assert grasp_file("ss-argnet-mask-input", None) == "argnet_mask_tools5k.pt"
    assert grasp_file("ss-argnet-mask-input", "baseline") == "baseline.pt"
    assert grasp_file("ss-argnet-oracle-masks", "argnet_tools5k") == "argnet_tools5k.pt"
    assert grasp_file("grconvnet", "grconvnet_tools5k") == "grconvnet_tools5k.pt"
    assert grasp_file("ss-argnet", str(weights_dir() / "baseline.pt")) == "baseline.pt"  # a file, not a name
    with pytest.raises(UnknownPlannerError, match="runs no grasp network"):
        make_planner("oracle", PlannerContext(grasp_weights="argnet_tools5k"))
    with pytest.raises(ConfigError, match="grasp_weights"):
        PlannerContext(grasp_weights=" ")


@pytest.mark.skipif("argnet" not in PRESENT, reason="assets/weights/argnet.pt is not shipped")
def test_the_uncovered_planners_add_only_the_fallback():
    from ssargsim.planning.registry import make_planner

    plain, fallback = make_planner("ss-argnet"), make_planner("ss-argnet-uncovered")
    assert plain.config.uncovered is None and fallback.config.uncovered is not None
    assert replace(fallback.config, uncovered=None) == plain.config and not fallback.privileges
    verified = make_planner("ss-argnet-verified-4dof-uncovered")
    assert verified.dof == 4 and verified.config.verify is not None and verified.config.uncovered is not None
    assert replace(verified.config, uncovered=None) == make_planner("ss-argnet-verified-4dof").config


@pytest.mark.skipif("argnet" not in PRESENT, reason="assets/weights/argnet.pt is not shipped")
def test_the_oracle_mask_planners_are_their_cascades_on_ground_truth_masks():
    from ssargsim.planning.observation import Privilege
    from ssargsim.planning.registry import degrees_of_freedom, make_planner
    from ssargsim.planning.ssargnet.planner import GroundTruthSegmenter

    for name, cascade in (("ss-argnet-oracle-masks", "ss-argnet"), ("ss-argnet-plus-oracle-masks", "ss-argnet-plus")):
        oracle = make_planner(name)
        assert isinstance(oracle.segmenter, GroundTruthSegmenter) and oracle.privileges == {Privilege.GROUND_TRUTH}
        assert oracle.config == make_planner(cascade).config
        assert degrees_of_freedom(name) == degrees_of_freedom(cascade)
