"""Where work runs: this process, or Ray tasks on a local instance or a cluster (`--executor`).

`ordered_map` applies a module-level function to items in order, locally or as Ray tasks of one
CPU each (a sliding window of them, so an endless item stream works), and yields the results in
the items' order: a caller that writes files and logs as results come keeps its on-disk order
and its resume logic, whatever the executor. Ray is optional (`pip install 'ssargsim[ray]'`).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from ssargsim.errors import ConfigError, SsargsimError

EXECUTORS = ("local", "ray")
MAX_RETRIES = 3
"""Times Ray reruns a task whose worker died (a system failure, not an exception of the task)."""


def check_executor(executor: str) -> None:
    """ConfigError for an unknown executor; SsargsimError if `ray` is asked for and not installed."""
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor {executor!r}: use one of {EXECUTORS}")
    if executor == "ray":
        import_ray()


def import_ray() -> Any:
    """The `ray` module, or a SsargsimError saying how to install it."""
    try:
        import ray
    except ImportError:
        raise SsargsimError("--executor ray needs Ray: pip install 'ssargsim[ray]' (or pip install ray)") from None
    return ray


def start_ray(address: str | None, workers: int) -> Any:
    """Joins the cluster at `address`, or starts a new local instance of `workers` CPUs (never an
    instance that happens to run on this machine); the `ray` module. A process that has already
    called `ray.init` keeps its instance."""
    ray = import_ray()
    if not ray.is_initialized():
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False)
    return ray


def ordered_map(function: Callable[[Any, Any], Any], items: Iterable[Any], shared: Any = None,
                executor: str = "local", workers: int = 1, address: str | None = None) -> Iterator[Any]:
    """`function(shared, item)` for each item, results in the items' order.

    With `ray`, `shared` goes once through the object store and at most twice as many tasks as
    the instance has CPUs are in flight; a consumer that stops early cancels the rest.
    """
    check_executor(executor)
    if executor == "local":
        for item in items:
            yield function(shared, item)
        return
    ray = start_ray(address, workers)
    window = max(2, 2 * int(ray.cluster_resources().get("CPU", workers)))
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(function)
    shared_ref = ray.put(shared)
    source = iter(items)
    in_flight: deque = deque()
    try:
        while True:
            while len(in_flight) < window:
                try:
                    in_flight.append(task.remote(shared_ref, next(source)))
                except StopIteration:
                    break
            if not in_flight:
                return
            yield ray.get(in_flight.popleft())
    finally:
        for ref in in_flight:
            ray.cancel(ref)
