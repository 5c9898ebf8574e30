"""The plug-in example (examples/depth_peak_planner.py): a planner from outside the package,
loaded by `module:Class`, its geometry on a constructed blob, and a run on a tiny scene."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
PLUGIN = "examples.depth_peak_planner:DepthPeakPlanner"


@pytest.fixture()
def importable(monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT))  # as PYTHONPATH=. does for the CLI
    yield
    sys.modules.pop("examples.depth_peak_planner", None)


def test_the_blob_closes_across_its_major_axis(importable):
    from examples.depth_peak_planner import DepthPeakConfig, DepthPeakPlanner

    planner = DepthPeakPlanner(config=DepthPeakConfig(stride=1, margin_px=10.0))
    height = np.zeros((60, 80), np.float32)
    height[25:35, 10:70] = 0.05  # a bar 60 px long along u, 10 px across
    angle, opening = planner._blob_grasp(height, 30, 40)
    assert abs(math.sin(angle)) == pytest.approx(1.0, abs=1e-6)  # closing along v, across the bar
    assert opening == pytest.approx(9.0 + 10.0)  # extent between the outer pixel centres + margin


@pytest.mark.slow
def test_the_plugin_runs_by_module_and_class_and_is_not_privileged(importable, tmp_path):
    from ssargsim.bench.harness import RunFolder, run_benchmark
    from ssargsim.sim.scenario import load_scenario_file

    scenes = tmp_path / "tiny.toml"
    scenes.write_text('[groups.tiny]\nsplit = "similar"\narrangement = "adjacent"\ncounts = [2]\nrounds = 1\nseed = 5\n')
    summary = run_benchmark(list(load_scenario_file(scenes).values()), PLUGIN, tmp_path / "run", progress=False)
    attempts = RunFolder(tmp_path / "run").attempts()
    assert attempts and all(a.planner == PLUGIN and not a.privileged for a in attempts)
    assert summary["privileged"] is False
    assert all(a.planner_error is None for a in attempts)
    assert any(a.executed for a in attempts)


def test_table4_reads_each_planners_declared_degrees_of_freedom(importable):
    from ssargsim.errors import UnknownPlannerError
    from ssargsim.planning.registry import degrees_of_freedom

    assert degrees_of_freedom(PLUGIN) == 4  # declared by the class: top-down grasps
    assert degrees_of_freedom("ss-argnet") == 7 and degrees_of_freedom("ss-argnet-4dof") == 4
    assert degrees_of_freedom("grconvnet") == 4 and degrees_of_freedom("oracle") == 7  # 7 when undeclared
    with pytest.raises(UnknownPlannerError, match="unknown planner"):
        degrees_of_freedom("nowhere")
