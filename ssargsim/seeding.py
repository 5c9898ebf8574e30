"""One seeding helper: independent, named random streams derived from a base seed.

Every random draw in ssargsim comes from `rng(stream, seed, *keys)`. The stream name keeps
draws of different purposes apart (a change in how scenes are generated never shifts the
depth noise), and the integer keys (round, attempt, try...) index within it. Same arguments,
same generator, on any machine and in any process.
"""

from __future__ import annotations

import zlib
from enum import Enum

import numpy as np

from ssargsim.errors import ConfigError


class Stream(str, Enum):
    """The named streams."""

    SCENE = "scene"
    """Pile generation: objects drawn, poses, packing (keys: round, try)."""
    CAPTURE = "capture"
    """Depth noise of a capture (keys: round, attempt)."""
    BOOTSTRAP = "bootstrap"
    """Cluster bootstrap of the metrics' intervals."""
    SNAPSHOT = "snapshot"
    """Depth noise of a scene picture (keys: round)."""
    GRASP_DATA = "grasp_data"
    """Scenes of the simulated grasp data set (keys: scene index)."""
    SEGMENTATION_DATA = "segmentation_data"
    """Scenes of the simulated segmentation data set (keys: scene index, then what is drawn)."""


def rng(stream: Stream, seed: int, *keys: int) -> np.random.Generator:
    """The generator of `stream` for base `seed` and integer `keys` (all >= 0)."""
    values = [int(seed), *(int(k) for k in keys)]
    if any(v < 0 for v in values):
        raise ConfigError(f"seeds and keys must be >= 0, got seed={seed}, keys={keys}")
    tag = zlib.crc32(Stream(stream).value.encode())
    return np.random.default_rng(np.random.SeedSequence([tag, *values]))
