"""Planners by name. A planner is anything with `plan(observation) -> list[Grasp]` (best first).

Register your own without touching the harness:

    from ssargsim.planning.registry import register_planner

    @register_planner("my-planner")
    class MyPlanner:
        uses_ground_truth = False
        def plan(self, observation): ...

Planners can also live in your own module: `--planner mypackage.module:ClassName`.
A planner may define `feedback(attempt_record: dict)`: the harness calls it after each attempt.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Protocol, runtime_checkable

from ssargsim.errors import UnknownPlannerError
from ssargsim.planning.grasp import Grasp
from ssargsim.planning.observation import Observation


@runtime_checkable
class Planner(Protocol):
    """The planner interface. `uses_ground_truth` (default False) asks for privileged state."""

    def plan(self, observation: Observation) -> list[Grasp]: ...


_REGISTRY: dict[str, Callable[..., Planner]] = {}
_BUILTIN_MODULES = ("ssargsim.planning.oracle",)


def register_planner(name: str) -> Callable[[Callable[..., Planner]], Callable[..., Planner]]:
    """Class/factory decorator that registers a planner under `name`."""

    def decorate(factory: Callable[..., Planner]) -> Callable[..., Planner]:
        if name in _REGISTRY and _REGISTRY[name] is not factory:
            raise ValueError(f"a planner named {name!r} is already registered ({_REGISTRY[name]})")
        _REGISTRY[name] = factory
        return factory

    return decorate


def _load_builtins() -> None:
    for module in _BUILTIN_MODULES:
        importlib.import_module(module)


def available_planners() -> list[str]:
    _load_builtins()
    return sorted(_REGISTRY)


def make_planner(name: str, **kwargs) -> Planner:
    """A planner by registered name, or by `module:attribute` path."""
    _load_builtins()
    if name in _REGISTRY:
        factory = _REGISTRY[name]
    elif ":" in name:
        module_name, attribute = name.split(":", 1)
        try:
            factory = getattr(importlib.import_module(module_name), attribute)
        except (ImportError, AttributeError) as error:
            raise UnknownPlannerError(f"cannot import planner {name!r}: {error}") from error
    else:
        raise UnknownPlannerError(
            f"unknown planner {name!r}; registered: {available_planners()} (or pass module:ClassName)"
        )
    planner = factory(**kwargs)
    if not isinstance(planner, Planner):
        raise UnknownPlannerError(f"{name!r} built {planner!r}, which has no plan(observation) method")
    return planner
