"""The clearing task as a dm_env.Environment: spec conformance (dm_env's test mix-in), a random
episode, determinism and bad actions."""

from __future__ import annotations

import unittest
from pathlib import Path

import numpy as np
import pytest
from dm_env import test_utils

from ssargsim.env import ClearingTask, TaskConfig, action_to_grasp
from ssargsim.errors import InputError, ScenarioError

TINY = '[groups.tiny]\nsplit = "similar"\narrangement = "adjacent"\ncounts = [2]\nrounds = 1\nseed = 7\n'


def _tiny(tmp: Path) -> str:
    path = tmp / "tiny.toml"
    path.write_text(TINY)
    return f"{path}:tiny"


def _random_actions(rng: np.random.Generator, n: int) -> list[np.ndarray]:
    """Top-down grasps over the work area, random position, spin and width."""
    return [np.array([rng.uniform(0.35, 0.6), rng.uniform(-0.15, 0.15), rng.uniform(0.02, 0.06),
                      np.pi, 0.0, 0.0, rng.uniform(0.02, 0.085)]) for _ in range(n)]


@pytest.mark.slow
class ConformanceTest(test_utils.EnvironmentTestMixin, unittest.TestCase):
    def make_object_under_test(self):
        import tempfile

        self._folder = tempfile.TemporaryDirectory()
        return ClearingTask(TaskConfig(scenario=_tiny(Path(self._folder.name)), ground_truth=True))

    def make_action_sequence(self):
        yield from _random_actions(np.random.default_rng(0), 8)  # 6 attempts end a 2-object round

    def tearDown(self):
        super().tearDown()
        self._folder.cleanup()


@pytest.mark.slow
def test_a_random_episode_ends_and_the_same_seed_repeats_it(tmp_path):
    scenario = _tiny(tmp_path)
    runs = []
    for _ in range(2):
        env = ClearingTask(TaskConfig(scenario=scenario))
        step = env.reset(round_index=0)
        assert step.first() and step.observation["rgb"].shape == (720, 1280, 3)
        assert "segmentation" not in step.observation  # ground truth only when asked for
        steps, records = [], []
        for action in _random_actions(np.random.default_rng(3), 20):
            step = env.step(action)
            steps.append(step)
            records.append(env.last_record)
            if step.last():
                break
        env.close()
        runs.append((steps, records))
    (steps, records), (again, records_again) = runs
    assert steps[-1].last() and len(steps) <= 6  # the attempt budget: 3 per object
    if steps[-1].discount == 0.0:
        assert records[-1].remaining == 0 or records[-1].outcome.value == "physics_error"
    assert [s.reward for s in steps] == [float(r.outcome.value == "success") for r in records]
    assert [s.reward for s in steps] == [s.reward for s in again]
    assert [r.outcome for r in records] == [r.outcome for r in records_again]
    np.testing.assert_array_equal(steps[-1].observation["depth"], again[-1].observation["depth"])


def test_actions_must_be_a_7_vector_within_the_stroke():
    grasp = action_to_grasp([0.5, 0.0, 0.03, np.pi, 0.0, 0.0, 0.05])
    assert grasp.width == 0.05 and np.allclose(grasp.approach, [0.0, 0.0, -1.0])
    with pytest.raises(InputError, match="7"):
        action_to_grasp([0.5, 0.0, 0.03])
    with pytest.raises(InputError, match="stroke"):
        action_to_grasp([0.5, 0.0, 0.03, np.pi, 0.0, 0.0, 0.2])
    with pytest.raises(InputError, match="finite"):
        action_to_grasp([np.nan] * 7)


def test_the_spec_describes_the_d435i_frame_and_the_7_dof_action():
    env = ClearingTask(TaskConfig(ground_truth=True))  # specs need no scene: nothing is built before reset
    assert env.observation_spec()["depth"].shape == (720, 1280)
    assert env.observation_spec()["segmentation"].dtype == np.int32
    spec = env.action_spec()
    assert spec.shape == (7,) and spec.maximum[6] == pytest.approx(0.085)
    assert env.episode is None
    with pytest.raises(ScenarioError, match="unknown scenario 'nowhere'"):
        ClearingTask(TaskConfig(scenario="nowhere"))
