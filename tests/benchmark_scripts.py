"""The benchmark scripts under benchmarks/, loaded as modules by the tests that exercise them."""

import importlib.util
from types import ModuleType

from ssargsim.paths import REPO_ROOT


def load(name: str) -> ModuleType:
    """benchmarks/<name>.py, executed as a fresh module named `name`."""
    spec = importlib.util.spec_from_file_location(name, REPO_ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
