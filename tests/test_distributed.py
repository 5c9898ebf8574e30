"""The Ray executor on a local 2-CPU instance: attempt for attempt the local executor's records, a
killed worker retried without a duplicate or a lost record, resume after the driver is killed; the
data sets of Ray tasks and of a local process pool equal to the file those of one process."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ssargsim.bench.harness import RunFolder, run_benchmark
from ssargsim.sim.scenario import load_scenario_file

ray = pytest.importorskip("ray", reason="the Ray executor is optional: pip install 'ssargsim[ray]'")
pytestmark = pytest.mark.slow
ROOT = Path(__file__).resolve().parents[1]
TINY = '[groups.tiny]\nsplit = "similar"\narrangement = "stacked"\ncounts = [2]\nrounds = 3\nseed = 42\n'


def _records(folder: Path) -> list[dict]:
    """The run's attempts without wall times or the planner's name, in (scenario, round, attempt) order."""
    rows = []
    for record in RunFolder(folder).attempts():
        data = json.loads(record.to_json())
        rows.append({k: v for k, v in data.items() if k != "planner" and not k.endswith("time_s")
                     or k in ("sim_time_s", "settle_time_s")})
    return sorted(rows, key=lambda r: (r["scenario"], r["round"], r["attempt"]))


@pytest.fixture(scope="module")
def scenes(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("scenes") / "tiny.toml"
    path.write_text(TINY)
    return path


@pytest.fixture(scope="module")
def local_run(scenes, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("local")
    run_benchmark(list(load_scenario_file(scenes).values()), "oracle-geometric", out, progress=False)
    return out


@pytest.fixture(scope="module")
def ray_instance(tmp_path_factory):
    marker = tmp_path_factory.mktemp("marker") / "died"
    env = {"PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "SSARGSIM_TEST_DIE_ONCE": str(marker)}
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, runtime_env={"env_vars": env})
    yield marker
    ray.shutdown()


def test_ray_gives_the_local_executors_attempts(scenes, local_run, ray_instance, tmp_path):
    run_benchmark(list(load_scenario_file(scenes).values()), "oracle-geometric", tmp_path, workers=2,
                  executor="ray", progress=False)
    assert _records(tmp_path) == _records(local_run)
    assert json.loads((tmp_path / "run.json").read_text())["executor"] == "ray"


def test_a_killed_worker_is_retried_without_duplicating_or_losing_a_record(scenes, local_run, ray_instance,
                                                                           tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(ROOT))  # the plug-in planner tests.plugins.dying, in the driver too
    run_benchmark(list(load_scenario_file(scenes).values()), "tests.plugins.dying:DiesOnce", tmp_path, workers=2,
                  executor="ray", progress=False)
    assert ray_instance.exists()  # a worker did die
    assert _records(tmp_path) == _records(local_run)
    assert len(RunFolder(tmp_path).finished_rounds()) == 3


def test_resume_after_the_driver_is_killed(scenes, local_run, tmp_path):
    command = [sys.executable, "-m", "ssargsim.cli", "run", "--scenario", str(scenes), "--planner",
               "oracle-geometric", "--executor", "ray", "--workers", "1", "--quiet", "--out", str(tmp_path)]
    driver = subprocess.Popen(command, cwd=ROOT, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 300
    while time.time() < deadline and len(RunFolder(tmp_path).finished_rounds()) < 1:
        time.sleep(0.5)
    os.killpg(driver.pid, signal.SIGKILL)  # the driver and the Ray instance it started
    driver.wait()
    killed_at = len(RunFolder(tmp_path).finished_rounds())
    assert 1 <= killed_at < 3
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, timeout=600)
    assert _records(tmp_path) == _records(local_run)


def _files(folder: Path) -> dict[str, bytes]:
    """Every data file of a data set (not its card or log, which hold the commit and timings)."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name not in ("dataset.json", "scenes.jsonl")}


def test_data_sets_made_by_ray_tasks_or_local_processes_are_the_single_process_ones(ray_instance, tmp_path):
    from ssargsim.datasets.grasp_dataset import write_grasp_dataset
    from ssargsim.datasets.segmentation_dataset import write_segmentation_dataset

    runs = {"local": ("local", 1), "pool": ("local", 2), "ray": ("ray", 2)}
    for name, (executor, workers) in runs.items():
        write_grasp_dataset(tmp_path / f"grasps_{name}", "unknown", 3, seed=3, progress=False, executor=executor,
                            workers=workers)
        write_segmentation_dataset(tmp_path / f"seg_{name}", "unknown", "stacked", 2, seed=3, progress=False,
                                   executor=executor, workers=workers)
    for kind in ("grasps", "seg"):
        single = _files(tmp_path / f"{kind}_local")
        assert single
        for name in ("pool", "ray"):
            assert _files(tmp_path / f"{kind}_{name}") == single, name
            log = [json.loads(line)["scene"]
                   for line in (tmp_path / f"{kind}_{name}" / "scenes.jsonl").read_text().splitlines()]
            assert log == sorted(log) == list(range(len(log)))  # written in scene order, none twice
