"""The clearing task as a `dm_env.Environment` (`ClearingTask`, configured by `TaskConfig`)."""

from ssargsim.env.config import TaskConfig
from ssargsim.env.task import ClearingTask, action_to_grasp

__all__ = ["ClearingTask", "TaskConfig", "action_to_grasp"]
