"""Wall-clock timing shared by the latency benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable

import numpy as np
import torch


def turns_ms(functions: dict[Hashable, Callable[[], object]], count: int, warmup: int) -> dict[Hashable, np.ndarray]:
    """Wall-clock times (ms) of `count` calls of each function after `warmup` untimed ones, under
    torch.inference_mode. The functions take turns, call by call, so that a busy spell of the
    machine hits them alike."""
    times: dict[Hashable, list[float]] = {key: [] for key in functions}
    with torch.inference_mode():
        for run in range(warmup + count):
            for key, function in functions.items():
                start = time.perf_counter()
                function()
                if run >= warmup:
                    times[key].append(1e3 * (time.perf_counter() - start))
    return {key: np.asarray(values) for key, values in times.items()}
