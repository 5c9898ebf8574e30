"""A cycle's candidate grasps as the executor draws them: a planner's list, or its lazy iterator.

`plan()` returns its grasps best first, as a list or as an iterator (a generator) that computes
each grasp only when the executor asks for it. The executor draws them until one is reachable
(`HarnessConfig.max_candidates` at most), so a lazy planner spends nothing on alternatives it is
not asked for (the cascade: one grasp-network pass per target). Drawing is timed into the cycle's
planning time, and a planner's exception or a non-`Grasp`, whether from `plan()` or while
drawing, becomes the cycle's `planner_error` (a `PrivilegeError` is re-raised: the run must stop).
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Iterable, Iterator, Sized
from pathlib import Path

from ssargsim.errors import PrivilegeError
from ssargsim.grasp import Grasp
from ssargsim.planning.observation import Observation


def _describe(error: Exception) -> str:
    where = traceback.extract_tb(error.__traceback__)[-1]
    return f"{type(error).__name__}: {error} (at {Path(where.filename).name}:{where.lineno})"


class Candidates:
    """The grasps of one cycle, drawn best first; what was drawn, how long it took, what failed."""

    def __init__(self, grasps: Iterable[Grasp] = (), seconds: float = 0.0, error: str | None = None) -> None:
        self._source = iter(grasps)
        self._size = len(grasps) if isinstance(grasps, Sized) else None
        self.drawn: list[Grasp] = []
        self.seconds = seconds
        """Wall time of `plan()` and of every draw from a lazy plan (s)."""
        self.error = error

    @classmethod
    def plan(cls, planner: object, observation: Observation) -> Candidates:
        """`planner.plan(observation)`, timed and checked: a list or tuple of `Grasp`, or an iterator."""
        start = time.perf_counter()
        try:
            grasps = planner.plan(observation)
        except PrivilegeError:
            raise
        except Exception as error:  # a planner's bug is its failed attempt, not the benchmark's crash
            return cls(seconds=time.perf_counter() - start, error=_describe(error))
        seconds = time.perf_counter() - start
        if isinstance(grasps, (list, tuple)) and all(isinstance(g, Grasp) for g in grasps):
            return cls(grasps, seconds)
        if isinstance(grasps, Iterator):
            return cls(grasps, seconds)
        return cls(seconds=seconds, error=f"plan() returned {type(grasps).__name__}, not a list or an iterator of Grasp")

    def draw(self, limit: int) -> Iterator[Grasp]:
        """The grasps not yet drawn, best first, until `limit` are drawn in all; each is kept in `drawn`."""
        while len(self.drawn) < limit and self.error is None:
            start = time.perf_counter()
            try:
                grasp = next(self._source)
            except StopIteration:
                return
            except PrivilegeError:
                raise
            except Exception as error:
                self.error = _describe(error)
                return
            finally:
                self.seconds += time.perf_counter() - start
            if not isinstance(grasp, Grasp):
                self.error = f"plan() yielded {type(grasp).__name__}, not a Grasp"
                return
            self.drawn.append(grasp)
            yield grasp

    @property
    def offered(self) -> int:
        """The grasps the plan held (a list's length; for a lazy plan, the ones drawn)."""
        return self._size if self._size is not None else len(self.drawn)

    def timing(self, index: int) -> dict[str, float]:
        """The stage times (s) the planner reported with drawn grasp `index` (`Grasp.info["timing"]`), if any."""
        if not 0 <= index < len(self.drawn) or not isinstance(self.drawn[index].info, dict):
            return {}
        timing = self.drawn[index].info.get("timing")
        if not isinstance(timing, dict):
            return {}
        return {str(k): float(v) for k, v in timing.items() if isinstance(v, (int, float))}
