"""Where work runs: this process, a pool of local processes, or Ray tasks on a local instance or
a cluster (`--executor`, `--workers`).

`ordered_map` applies a module-level function to items in order, in this process, in `workers`
local processes, or as Ray tasks of one CPU each (a sliding window of tasks in flight, so an
endless item stream works), and yields the results in the items' order: a caller that writes
files and logs as results come keeps its on-disk order and its resume logic, whatever the
executor. Ray is optional (`pip install 'ssargsim[ray]'`).
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections import deque
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ProcessPoolExecutor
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


PARENT_POLL_S = 1.0
"""How often (s) a local worker process checks that the process that started it is alive."""


def start_worker_process(workers: int) -> None:
    """The initializer of a local worker process (of `ordered_map` or the benchmark's pool).

    It takes its share of the cores, set before torch is imported (a thread team per worker on all
    cores oversubscribes them and stalls the networks), and it exits within `PARENT_POLL_S` of its
    parent's death: a driver killed by a signal runs no clean-up, and its workers would otherwise
    go on computing for no one.
    """
    threads = max(1, (os.cpu_count() or 1) // workers)
    os.environ["OMP_NUM_THREADS"] = str(threads)
    if "torch" in sys.modules:  # imported already (by a plug-in, say): its thread team is sized now
        sys.modules["torch"].set_num_threads(threads)
    parent = os.getppid()

    def exit_with_parent() -> None:
        while os.getppid() == parent:
            time.sleep(PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=exit_with_parent, name="exit-with-parent", daemon=True).start()


_worker_job: tuple[Callable[[Any, Any], Any], Any] | None = None
"""A local pool worker's function and shared argument, set once by `_start_worker`."""


def _start_worker(function: Callable[[Any, Any], Any], shared: Any, workers: int) -> None:
    global _worker_job
    start_worker_process(workers)
    _worker_job = (function, shared)


def _run_item(item: Any) -> Any:
    assert _worker_job is not None, "a pool worker runs items only after _start_worker"
    function, shared = _worker_job
    return function(shared, item)


def _in_order(submit: Callable[[Any], Any], result: Callable[[Any], Any], cancel: Callable[[Any], Any],
              items: Iterable[Any], window: int) -> Iterator[Any]:
    """The results of `submit(item)` handles, in the items' order, with at most `window` in flight;
    those still in flight when the consumer stops are cancelled."""
    source = iter(items)
    in_flight: deque = deque()
    try:
        while True:
            while len(in_flight) < window:
                try:
                    in_flight.append(submit(next(source)))
                except StopIteration:
                    break
            if not in_flight:
                return
            yield result(in_flight.popleft())
    finally:
        for handle in in_flight:
            cancel(handle)


def ordered_map(function: Callable[[Any, Any], Any], items: Iterable[Any], shared: Any = None,
                executor: str = "local", workers: int = 1, address: str | None = None) -> Iterator[Any]:
    """`function(shared, item)` for each item, results in the items' order.

    `local` runs in this process when `workers` is 1, else in `workers` spawned processes, each
    given `shared` once (`start_worker_process`). With `ray`, `shared` goes once through the
    object store. Either way at most twice as many items as there are workers (or CPUs) are in
    flight, and a consumer that stops early cancels the rest.
    """
    check_executor(executor)
    if workers < 1:
        raise ConfigError(f"--workers {workers}: give at least 1")
    if executor == "local" and workers == 1:
        for item in items:
            yield function(shared, item)
    elif executor == "local":
        context = multiprocessing.get_context("spawn")  # no forked copies of GL contexts or torch threads
        with ProcessPoolExecutor(workers, mp_context=context, initializer=_start_worker,
                                 initargs=(function, shared, workers)) as pool:
            yield from _in_order(lambda item: pool.submit(_run_item, item), Future.result, Future.cancel,
                                 items, 2 * workers)
    else:
        ray = start_ray(address, workers)
        task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(function)
        shared_ref = ray.put(shared)
        yield from _in_order(lambda item: task.remote(shared_ref, item), ray.get, ray.cancel, items,
                             max(2, 2 * int(ray.cluster_resources().get("CPU", workers))))
