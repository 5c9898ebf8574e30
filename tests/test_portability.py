"""Same seed, same pile and same attempts on every host: this host against the reference host's file.

`benchmarks/scene_reference.py` stored a heap and an oracle round as the reference host made them
(`tests/data/scene_reference.json`, with that host's CPU). CI on another CPU checks here that its BLAS
and SIMD kernels do not change them (`ssargsim/sim/portable.py`).
"""

import json

import pytest

from ssargsim.paths import REPO_ROOT
import benchmark_scripts


@pytest.fixture(scope="module")
def stored() -> dict:
    return json.loads((REPO_ROOT / "tests" / "data" / "scene_reference.json").read_text())


@pytest.fixture(scope="module")
def here():
    return benchmark_scripts.load("scene_reference").reference()


def _host(stored: dict) -> str:
    machine = stored["provenance"].get("machine", {})
    return f"{machine.get('cpu')} ({', '.join(machine.get('vector_extensions') or [])})"


def test_the_heap_is_the_reference_hosts(stored, here):
    assert here["heap_objects"] == stored["heap_objects"], (
        f"this host heaps the same seed differently from {_host(stored)}: a number entering the physics is "
        "not snapped (ssargsim/sim/portable.py); if generation changed on purpose, rerun "
        "benchmarks/scene_reference.py"
    )


def test_the_oracle_round_is_the_reference_hosts(stored, here):
    assert here["oracle_attempts"] == stored["oracle_attempts"], (
        f"the oracle's attempts end differently here than on {_host(stored)}; if the executor or the oracle "
        "changed on purpose, rerun benchmarks/scene_reference.py"
    )
