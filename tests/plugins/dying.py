"""A planner whose process dies at its first plan (os._exit) once per marker file, then plans as
`oracle-geometric`: the killed-worker test of the Ray executor (tests/test_distributed.py)."""

from __future__ import annotations

import os
from pathlib import Path

from ssargsim.planning.registry import make_planner


class DiesOnce:
    def __init__(self, context=None):
        self._inner = make_planner("oracle-geometric", context)
        self.privileges = self._inner.privileges

    def plan(self, observation):
        marker = Path(os.environ["SSARGSIM_TEST_DIE_ONCE"])
        if not marker.exists():
            marker.write_text(str(os.getpid()))
            os._exit(1)  # the worker dies mid-round, as on a lost node
        return self._inner.plan(observation)
