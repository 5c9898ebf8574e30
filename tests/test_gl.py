"""Rendering contexts next to torch (ssargsim.sim.gl)."""


def test_torch_training_after_egl_rendering_does_not_crash():
    """MuJoCo's EGL context and a later `import triton` (torch.optim imports it) segfault together;
    sim.gl guards every context. Run in a subprocess: a crash must fail this test, not the suite."""
    import subprocess
    import sys

    code = (
        "import os; os.environ['MUJOCO_GL'] = 'egl'\n"
        "import mujoco\n"
        "from ssargsim.sim.overview import OverviewRenderer\n"
        "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><camera name=\"overview\"/><geom size=\".1\"/></worldbody></mujoco>')\n"
        "r = OverviewRenderer(m, 32, 32); r.render(mujoco.MjData(m))\n"
        "import torch\n"
        "torch.optim.Adam([torch.zeros(1, requires_grad=True)])\n"
        "print('ok')\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0 and "ok" in result.stdout, result.stderr[-2000:]


def test_the_rendering_data_paths_do_not_import_torch():
    """The grasp and segmentation data render with EGL; they must not pull torch (and with it triton)
    in through the perception structures. Run in a fresh interpreter."""
    import subprocess
    import sys

    code = ("import sys; import ssargsim.datasets.grasp_dataset, ssargsim.datasets.segmentation_dataset; "
            "print('torch' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"


def test_a_benchmark_worker_loads_the_harness_without_torch():
    """A pool worker unpickles the harness before its initializer sets OMP_NUM_THREADS; torch must
    not start its thread team first (two workers of two threads each stall the networks 5x here).
    Run in a fresh interpreter."""
    import subprocess
    import sys

    code = ("import sys; import ssargsim.bench.harness, ssargsim.planning.registry, ssargsim.cli; "
            "print('torch' in sys.modules)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "False"
