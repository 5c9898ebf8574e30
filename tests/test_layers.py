"""The package grows in layers; a module imports only its own layer and the layers below.

    top level (errors, paths, geometry, grasp, outcomes, seeding, parallel)
    sim, perception          (perception imports neither sim nor control nor bench)
    planning
    control
    datasets, training
    bench
    env                      (the dm_env task, on the harness's episodes)
    cli
"""

import ast
from pathlib import Path

import ssargsim

ROOT = Path(ssargsim.__file__).parent
RANK = {"": 0, "sim": 1, "perception": 1, "planning": 2, "control": 3, "datasets": 4, "training": 4, "bench": 5, "env": 6, "cli": 7}
FORBIDDEN = {"perception": {"sim", "control", "bench", "planning"}, "sim": {"perception"}}


def _layer(module: str) -> str:
    parts = module.split(".")
    if parts[0] != "ssargsim" or len(parts) < 2:
        return ""
    return parts[1] if parts[1] in RANK else ""


def _imports(path: Path) -> list[str]:
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append(node.module)
        elif isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
    return [name for name in found if name.split(".")[0] == "ssargsim"]


def test_no_module_imports_a_higher_layer():
    offences = []
    for path in sorted(ROOT.rglob("*.py")):
        module = "ssargsim." + ".".join(path.relative_to(ROOT).with_suffix("").parts)
        own = _layer(module)
        for imported in _imports(path):
            other = _layer(imported)
            if RANK[other] > RANK[own] or other in FORBIDDEN.get(own, ()):
                offences.append(f"{module} imports {imported}")
    assert not offences, "\n".join(offences)


def test_the_check_sees_a_violation(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("from ssargsim.bench.harness import run_round\nimport ssargsim.control.ik\n")
    assert _imports(bad) == ["ssargsim.bench.harness", "ssargsim.control.ik"]
    assert RANK[_layer("ssargsim.bench.harness")] > RANK[_layer("ssargsim.sim.cell")]

