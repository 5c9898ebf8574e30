"""Stores one heap and one oracle attempt as this host makes them, for tests/test_portability.py.

The same seed must give the same pile, and the same attempt, on every host (`ssargsim/sim/portable.py`).
The test regenerates both on the host it runs on and compares them with this file bit for bit, so a
CI run on another CPU checks the claim. Rerun it whenever scene generation, the cell or the executor
changes on purpose (the file records the commit and the CPU that made it):

    python benchmarks/scene_reference.py
"""

from __future__ import annotations

import json
from dataclasses import replace

from ssargsim.bench.harness import run_round
from ssargsim.paths import REPO_ROOT
from ssargsim.provenance import provenance
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario, load_scenario
from ssargsim.sim.scenes import generate_scene

REFERENCE = REPO_ROOT / "tests" / "data" / "scene_reference.json"


def heap_scenario() -> Scenario:
    """Six similar-split objects heaped (round 0 of the group's seed)."""
    return replace(load_scenario("similar-stacked"), counts=(6,), stacking="heap")


def oracle_scenario() -> Scenario:
    """Five similar-split objects in a layered stacked pile, cleared by the oracle (round 0)."""
    return replace(load_scenario("similar-stacked"), counts=(5,))


def reference() -> dict:
    """The heap's objects (poses to the last bit) and how the oracle's attempts on the stacked round
    ended: outcome, target, objects lifted and touched, and how far every other object moved (to
    1e-12 m: the norm's own last bits come from the host's BLAS, any physics difference is far larger)."""
    scene = generate_scene(heap_scenario(), 0, ObjectLibrary.load())
    scenario = oracle_scenario()
    result = run_round(scenario, 0, scenario.seed, "oracle")
    attempts = [
        {"outcome": a.outcome.value, "target": a.target, "lifted": list(a.lifted), "collided": list(a.collided),
         "displacement_m": {str(k): round(v, 12) for k, v in sorted(a.displacement_m.items())}}
        for a in result.attempts
    ]
    return {"heap_objects": scene.to_dict()["objects"], "oracle_attempts": attempts}


def main() -> None:
    data = reference()
    data["provenance"] = provenance()
    REFERENCE.write_text(json.dumps(data, indent=1))
    print(f"{REFERENCE}: {len(data['heap_objects'])} heaped objects, {len(data['oracle_attempts'])} oracle attempts")


if __name__ == "__main__":
    main()
