"""How a grasp attempt ends: produced by the executor, counted by the metrics."""

from __future__ import annotations

from enum import Enum


class Outcome(str, Enum):
    """How one grasp attempt ended; the values are the strings stored in attempt records."""

    SUCCESS = "success"
    """Exactly the target object was lifted and removed."""
    MISSED = "missed"
    """The gripper closed without holding an object."""
    SLIPPED = "slipped"
    """An object was held but dropped during lift or transport."""
    MULTI_PICK = "multi_pick"
    """More than one object was lifted at once."""
    UNREACHABLE = "unreachable"
    """IK or motion planning found no path; the grasp was not executed."""
    PHYSICS_ERROR = "physics_error"
    """The simulation diverged during the attempt."""
