"""Planners by name. A planner is anything with `plan(observation)` returning its grasps best first:
a list, or an iterator that computes each one when the executor draws it (`bench.candidates`).

Register your own without touching the harness:

    from ssargsim.planning.registry import register_planner

    @register_planner("my-planner")
    class MyPlanner:
        def __init__(self, context=None): ...   # optional: the run's PlannerContext
        def plan(self, observation): ...

Planners can also live in your own module: `--planner mypackage.module:ClassName`.
A planner that runs a grasp network loads `context.chosen_grasp_weights(its own)`, so a run's
`--grasp-weights` swaps the network without a new class. Optional members: `privileges` (a
frozenset of `Privilege`; empty by default: the planner sees only what a real robot sees),
`feedback(feedback: Feedback)`, called after every cycle, and `weights` (a mapping of role, e.g.
"segmentation", to the file of a network the planner runs: the harness records each file's digest
and refuses to resume a run with other weights).
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Protocol, runtime_checkable

from ssargsim.errors import UnknownPlannerError
from ssargsim.grasp import Grasp
from ssargsim.planning.context import PlannerContext
from ssargsim.planning.observation import Observation, Privilege


@runtime_checkable
class Planner(Protocol):
    """The planner interface."""

    def plan(self, observation: Observation) -> list[Grasp] | Iterator[Grasp]: ...


_REGISTRY: dict[str, Callable[..., Planner]] = {}
_BUILTIN_MODULES = ("ssargsim.planning.oracle", "ssargsim.planning.ssargnet.planner", "ssargsim.planning.grconvnet")


def register_planner(name: str) -> Callable[[Callable[..., Planner]], Callable[..., Planner]]:
    """Class/factory decorator that registers a planner under `name`."""

    def decorate(factory: Callable[..., Planner]) -> Callable[..., Planner]:
        if name in _REGISTRY and _REGISTRY[name] is not factory:
            raise UnknownPlannerError(f"a planner named {name!r} is already registered ({_REGISTRY[name]})")
        _REGISTRY[name] = factory
        return factory

    return decorate


def _load_builtins() -> None:
    for module in _BUILTIN_MODULES:
        importlib.import_module(module)


def available_planners() -> list[str]:
    _load_builtins()
    return sorted(_REGISTRY)


def planner_factory(name: str) -> Callable[..., Planner]:
    """The registered factory of `name`, or the attribute named by `module:attribute`."""
    _load_builtins()
    if name in _REGISTRY:
        return _REGISTRY[name]
    if ":" in name:
        module_name, attribute = name.split(":", 1)
        try:
            return getattr(importlib.import_module(module_name), attribute)
        except (ImportError, AttributeError) as error:
            raise UnknownPlannerError(f"cannot import planner {name!r}: {error}") from error
    raise UnknownPlannerError(
        f"unknown planner {name!r}; registered: {available_planners()} (or pass module:ClassName)"
    )


def make_planner(name: str, context: PlannerContext | None = None) -> Planner:
    """A planner by registered name or `module:attribute`, built with the run's context when its
    factory accepts a `context` argument."""
    factory = planner_factory(name)
    try:
        accepts_context = "context" in inspect.signature(factory).parameters
    except (TypeError, ValueError):
        accepts_context = False
    planner = factory(context=context or PlannerContext()) if accepts_context else factory()
    if not isinstance(planner, Planner):
        raise UnknownPlannerError(f"{name!r} built {planner!r}, which has no plan(observation) method")
    privileges(planner)  # validates the declaration
    if context is not None and context.grasp_weights is not None:
        _check_grasp_weights(name, planner, context.grasp_weights)
    return planner


def _check_grasp_weights(name: str, planner: Planner, chosen: str) -> None:
    """Refuses a planner that does not run the grasp weights its context names."""
    from ssargsim.perception.grasping.weights import resolve_weights

    expected = resolve_weights(chosen).resolve()
    runs = weights_files(planner).get("grasp")
    if runs is None or Path(runs).resolve() != expected:
        raise UnknownPlannerError(
            f"planner {name!r} does not run the grasp weights asked for ({chosen!r}, {expected}); it runs "
            f"{'no grasp network' if runs is None else runs}. Use a planner that loads "
            "`PlannerContext.chosen_grasp_weights(...)` (the cascades, grconvnet), or drop --grasp-weights"
        )


def degrees_of_freedom(name: str) -> int:
    """The degrees of freedom of a planner's grasps, as its class declares them (`dof`, 4 for
    top-down grasps); 7 when it declares none."""
    dof = getattr(planner_factory(name), "dof", 7)
    if dof not in (4, 6, 7):
        raise UnknownPlannerError(f"planner {name!r} declares dof = {dof!r}; use 4, 6 or 7")
    return dof


def weights_files(planner: object) -> dict[str, Path]:
    """The weights files a planner declares (`weights`: role -> path; empty by default)."""
    declared = getattr(planner, "weights", {})
    try:
        return {str(role): Path(path) for role, path in dict(declared).items()}
    except (TypeError, ValueError) as error:
        raise UnknownPlannerError(
            f"{type(planner).__name__}.weights = {declared!r} is not a mapping of role to file path: {error}"
        ) from None


def privileges(planner: object) -> frozenset[Privilege]:
    """The privileges a planner declares (empty: it sees only what a real robot sees)."""
    declared = getattr(planner, "privileges", frozenset())
    try:
        return frozenset(Privilege(p) for p in declared)
    except (TypeError, ValueError) as error:
        raise UnknownPlannerError(
            f"{type(planner).__name__}.privileges = {declared!r} is not a set of Privilege values "
            f"({[p.value for p in Privilege]}): {error}"
        ) from None
