"""The command line: one-line errors before anything is written, MUJOCO_GL default, friction scale; H.264 videos."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import fields
from pathlib import Path

import av
import numpy as np
import pytest

from ssargsim.cli import main
from cli_checks import cli_fails

RUN = ["run", "--scenario", "similar-adjacent", "--planner", "oracle"]


@pytest.fixture(autouse=True)
def _keep_gl(monkeypatch: pytest.MonkeyPatch) -> None:
    """main() may set MUJOCO_GL; undo it after each test."""
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))


_fails = cli_fails


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--rounds", "0"], "--rounds"),
        (["--rounds", "-3"], "--rounds"),
        (["--rounds", "two"], "not an integer"),
        (["--workers", "0"], "--workers"),
        (["--workers", "-1"], "--workers"),
        (["--seed", "-1"], "--seed"),
        (["--friction-scale", "0"], "--friction-scale"),
        (["--friction-scale", "-0.5"], "--friction-scale"),
        (["--friction-scale", "inf"], "--friction-scale"),
        (["--friction-scale", "rough"], "not a number"),
    ],
)
def test_run_rejects_bad_numbers(extra: list[str], message: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert message in _fails([*RUN, *extra, "--out", str(out)], capsys)
    assert not out.exists()


def test_run_rejects_unknown_planner_before_creating_out(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    line = _fails(["run", "--scenario", "similar-adjacent", "--planner", "nope", "--out", str(out)], capsys)
    assert "unknown planner 'nope'" in line
    assert not out.exists()


@pytest.mark.parametrize("command", [["run", "--scenario", "similar-adjacent", "--planner", "ss-argnet"],
                                     ["bench", "table3"], ["bench", "table4"]])
def test_unknown_grasp_weights_are_refused_before_creating_out(command: list[str], tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    line = _fails([*command, "--grasp-weights", "argnet_nope", "--out", str(out)], capsys)
    assert "'argnet_nope' is neither a shipped network (argnet, " in line
    assert not out.exists()


def test_run_rejects_unknown_scenario_before_creating_out(tmp_path: Path, capsys) -> None:
    out = tmp_path / "run"
    assert "unknown scenario" in _fails(["run", "--scenario", "nope", "--planner", "oracle", "--out", str(out)], capsys)
    assert not out.exists()


@pytest.mark.parametrize("command", [RUN, ["scene", "--scenario", "similar-adjacent"], ["demo"]])
def test_out_that_is_a_file(command: list[str], tmp_path: Path, capsys) -> None:
    file = tmp_path / "file"
    file.write_text("keep me")
    assert "is a file" in _fails([*command, "--out", str(file)], capsys)
    assert "is a file" in _fails([*command, "--out", str(file / "below")], capsys)
    assert file.read_text() == "keep me"


def test_demo_rejects_unknown_planner(tmp_path: Path, capsys) -> None:
    out = tmp_path / "demo"
    assert "unknown planner" in _fails(["demo", "--planner", "nope", "--out", str(out)], capsys)
    assert not out.exists()


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--round", "-1"], "--round"),
        (["--seed", "-2"], "--seed"),
        (["--friction-scale", "0"], "--friction-scale"),
    ],
)
def test_scene_rejects_bad_numbers(extra: list[str], message: str, tmp_path: Path, capsys) -> None:
    out = tmp_path / "scene"
    assert message in _fails(["scene", "--scenario", "similar-stacked", *extra, "--out", str(out)], capsys)
    assert not out.exists()


@pytest.mark.parametrize(
    "content, message",
    [
        (None, "does not exist"),
        ("{not json", "JSONDecodeError"),
        (json.dumps({"scenario": "x", "round": 0}), "missing key 'seed'"),
        (json.dumps([1, 2]), "not a scene file"),
    ],
)
def test_scene_rejects_bad_replay(content: str | None, message: str, tmp_path: Path, capsys) -> None:
    replay, out = tmp_path / "scene.json", tmp_path / "out"
    if content is not None:
        replay.write_text(content)
    line = _fails(["scene", "--replay", str(replay), "--out", str(out)], capsys)
    assert message in line and "ssargsim scene" in line
    assert not out.exists()


@pytest.mark.parametrize(
    "args",
    [
        [],
        ["--scenario", "similar-stacked", "--replay", "scene.json"],
        ["--replay", "scene.json", "--seed", "3"],
        ["--replay", "scene.json", "--friction-scale", "2"],
    ],
)
def test_scene_needs_exactly_one_source(args: list[str], tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    _fails(["scene", *args, "--out", str(out)], capsys)
    assert not out.exists()


def test_friction_scale_reaches_the_scenarios(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    from ssargsim.sim.scenario import Scenario

    if "friction_scale" not in {f.name for f in fields(Scenario)}:
        pytest.skip("Scenario has no friction_scale field yet")
    seen = {}

    def fake_run(scenarios, planner, out, **kwargs):
        seen["scales"] = [s.friction_scale for s in scenarios]
        return {"table": ""}

    monkeypatch.setattr("ssargsim.bench.harness.run_benchmark", fake_run)
    assert main([*RUN, "--friction-scale", "0.5", "--out", str(tmp_path / "run")]) == 0
    assert seen["scales"] == [0.5]


def test_mujoco_gl_defaults_to_egl_without_a_display() -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    probe = (
        "import os, sys\n"
        "from ssargsim.cli import main\n"
        "assert 'mujoco' not in sys.modules\n"
        "rc = main(['planners'])\n"
        "import mujoco\n"
        "print(rc, os.environ['MUJOCO_GL'], mujoco.GLContext.__module__)\n"
    )
    result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.split()
    assert "oracle" in lines
    assert lines[-3:] == ["0", "egl", "mujoco.egl"]


def test_mujoco_gl_is_left_alone_when_set() -> None:
    env = {**os.environ, "MUJOCO_GL": "osmesa"}
    env.pop("DISPLAY", None)
    probe = "import os\nfrom ssargsim.cli import _default_gl\n_default_gl()\nprint(os.environ['MUJOCO_GL'])\n"
    result = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, timeout=60)
    assert result.stdout.strip() == "osmesa", result.stderr


def test_round_recorder_writes_h264(tmp_path: Path) -> None:
    from ssargsim.bench.config import HarnessConfig
    from ssargsim.bench.video import RoundRecorder
    from ssargsim.sim.cell import Cell
    from ssargsim.sim.config import CellConfig

    config = HarnessConfig()
    cell = Cell(CellConfig())
    recorder = RoundRecorder(cell, tmp_path, "round", config)
    callback = recorder.frame_callback(0)
    for k in range(6):
        cell.data.time = k / config.video_fps
        callback(cell.data, "grasp" if k == 2 else None)
    recorder.close()
    with av.open(str(tmp_path / "round.mp4")) as container:
        stream = container.streams.video[0]
        assert stream.codec_context.name == "h264"
        assert stream.codec_context.pix_fmt == "yuv420p"
        assert (stream.codec_context.width, stream.codec_context.height) == config.video_size
        frames = [frame.to_ndarray(format="rgb24") for frame in container.decode(stream)]
    assert len(frames) == 6
    assert np.ptp(frames[0]) > 0  # the cell, not a blank picture
    caption_rows = slice(0, 24)  # "round  attempt 0: approach, close", then "...: lift" after the grasp
    assert np.abs(frames[0][caption_rows].astype(int) - frames[5][caption_rows]).max() > 100
    assert np.abs(frames[0][100:].astype(int) - frames[5][100:]).mean() < 2  # the same cell below it
    assert (tmp_path / "round_a00_grasp.png").is_file()
    data = (tmp_path / "round.mp4").read_bytes()
    assert 0 <= data.find(b"moov") < data.find(b"mdat")  # +faststart: playable while it downloads
