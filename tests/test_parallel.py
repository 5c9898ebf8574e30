"""`ordered_map` with a pool of local processes: the items' order, an endless stream stopped early,
a task's exception raised in the caller, and bad settings refused."""

from __future__ import annotations

import itertools
import operator

import pytest

from ssargsim.errors import ConfigError
from ssargsim.parallel import ordered_map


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
