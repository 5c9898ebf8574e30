"""The Gymnasium adapter: gymnasium's own environment checker, a seeded episode and bad options."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium", reason="the Gymnasium adapter's extra: pip install 'ssargsim[gym]'")
from gymnasium.utils.env_checker import check_env  # noqa: E402

from ssargsim.env import TaskConfig  # noqa: E402
from ssargsim.env.gym import GymClearingEnv  # noqa: E402
from ssargsim.errors import ConfigError  # noqa: E402

TINY = '[groups.tiny]\nsplit = "similar"\narrangement = "adjacent"\ncounts = [2]\nrounds = 1\nseed = 7\n'


def _tiny(tmp: Path) -> str:
    path = tmp / "tiny.toml"
    path.write_text(TINY)
    return f"{path}:tiny"


def test_the_spaces_mirror_the_dm_env_specs():
    env = GymClearingEnv(TaskConfig(ground_truth=True))  # no scene is built before reset
    assert env.observation_space["rgb"].shape == (720, 1280, 3) and env.observation_space["rgb"].dtype == np.uint8
    assert env.observation_space["segmentation"].dtype == np.int32
    assert env.action_space.shape == (7,) and env.action_space.high[6] == pytest.approx(0.085)
    with pytest.raises(ConfigError, match="'count'"):
        env.reset(options={"count": 3})


@pytest.mark.slow
def test_gymnasium_checker_passes_and_a_seed_repeats_the_episode(tmp_path):
    env = GymClearingEnv(TaskConfig(scenario=_tiny(tmp_path)))
    check_env(env, skip_render_check=True)
    action = np.array([0.5, 0.0, 0.03, np.pi, 0.0, 0.0, 0.06])
    runs = []
    for _ in range(2):
        observation, _ = env.reset(seed=11, options={"round_index": 0})
        assert env.observation_space.contains(observation)
        steps = [env.step(action) for _ in range(2)]
        runs.append((observation["depth"], [(reward, info["outcome"]) for _, reward, _, _, info in steps]))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]
    env.close()
