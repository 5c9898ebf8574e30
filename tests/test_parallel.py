"""`ordered_map` with a pool of local processes: the items' order, an endless stream stopped early,
a task's exception raised in the caller, bad settings refused, and workers that exit when their
driver is killed."""

from __future__ import annotations

import itertools
import operator
import os
import subprocess
import sys
import time

import pytest

from ssargsim.errors import ConfigError
from ssargsim.parallel import PARENT_POLL_S, ordered_map


def test_a_local_pool_yields_the_single_process_results_in_order():
    items = [5, 1, 4, 2, 3, 0, 7]
    single = list(ordered_map(operator.mul, items, 3))
    assert single == [15, 3, 12, 6, 9, 0, 21]
    assert list(ordered_map(operator.mul, items, 3, workers=2)) == single


def test_a_consumer_may_stop_an_endless_stream():
    results = ordered_map(operator.add, itertools.count(), 10, workers=2)
    assert list(itertools.islice(results, 5)) == [10, 11, 12, 13, 14]
    results.close()  # shuts the pool down, cancelling what was in flight


def test_a_tasks_exception_reaches_the_caller():
    with pytest.raises(ZeroDivisionError):
        list(ordered_map(operator.truediv, [1, 0, 2], 1, workers=2))


@pytest.mark.parametrize("executor, workers", [("threads", 1), ("local", 0)])
def test_bad_settings_are_refused_before_any_work(executor, workers):
    with pytest.raises(ConfigError):
        next(ordered_map(operator.mul, [1], 2, executor=executor, workers=workers))


def _alive(pid: int) -> bool:
    """True while `pid` runs (a zombie left for a reaper counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


DRIVER = """
import itertools, multiprocessing, threading, time
from ssargsim.parallel import ordered_map

def slow(shared, item):
    time.sleep(shared)

def report():
    time.sleep(2.0)
    print(" ".join(str(p.pid) for p in multiprocessing.active_children()), flush=True)

if __name__ == "__main__":
    threading.Thread(target=report, daemon=True).start()
    for _ in ordered_map(slow, itertools.count(), 60.0, workers=2):
        pass
"""


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads /proc")
def test_workers_exit_when_their_driver_is_killed(tmp_path):
    script = tmp_path / "driver.py"
    script.write_text(DRIVER)
    driver = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    try:
        workers = [int(pid) for pid in driver.stdout.readline().split()]
        assert len(workers) == 2 and all(_alive(pid) for pid in workers)
    finally:
        driver.kill()  # SIGKILL: no clean-up runs in the driver
        driver.wait()
    deadline = time.monotonic() + 10 * PARENT_POLL_S
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not any(_alive(pid) for pid in workers)
