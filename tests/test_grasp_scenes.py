"""Grasp samples from simulated scenes: what the cascade feeds ARG-Net, labelled, seeded."""

import numpy as np
import pytest

from ssargsim.datasets.grasp_scenes import GraspSceneConfig, scene_samples
from ssargsim.errors import ConfigError, InputError
from ssargsim.sim.objects import ObjectLibrary

NAMES = ["tomato_soup_can", "plum", "lemon", "rubiks_cube", "a_lego_duplo"]


@pytest.fixture(scope="module")
def library():
    return ObjectLibrary.load()


def test_a_single_object_sample_is_the_cascade_input_with_grasps(library):
    config = GraspSceneConfig(single_probability=1.0)
    (sample,) = list(scene_samples(library, ["tomato_soup_can"], 0, 5, config))
    assert sample.arrangement == "adjacent" and sample.name == "tomato_soup_can"
    assert sample.perfect_depth.shape == sample.stereo_depth.shape == sample.mask.shape == (240, 240)
    assert sample.rgb.shape == (240, 240, 3) and sample.rgb.dtype == np.uint8
    # Algorithm 1: the background is flat at the target's mean depth, the target nearer than it.
    # (Area resampling blends the view pixels on the target's outline.)
    background = sample.perfect_depth[~sample.mask]
    level = np.median(background)
    assert np.mean(np.abs(background - level) < 1e-6) > 0.97
    assert sample.perfect_depth[sample.mask].min() < level - 0.005
    assert len(sample.grasps) > 0
    x, y = sample.grasps.centers.T
    assert np.all(sample.mask[np.round(y).astype(int), np.round(x).astype(int)])  # centres on the can
    assert 300 < sample.px_per_m < 700  # 240 view pixels over about 0.6 m of table


def test_the_object_view_zooms_on_the_target_with_its_labels(library):
    config = GraspSceneConfig(single_probability=1.0, view="object", object_view_m=0.25)
    (sample,) = list(scene_samples(library, ["tomato_soup_can"], 0, 5, config))
    (paper,) = list(scene_samples(library, ["tomato_soup_can"], 0, 5, GraspSceneConfig(single_probability=1.0)))
    assert sample.view.side < paper.view.side and sample.mask.sum() > 3.5 * paper.mask.sum()  # 2x zoom
    assert sample.px_per_m == pytest.approx(240 / 0.25, rel=0.05)  # 240 view pixels over 0.25 m at the can
    assert len(sample.grasps) > 0
    x, y = sample.grasps.centers.T
    assert np.all(sample.mask[np.round(y).astype(int), np.round(x).astype(int)])
    with pytest.raises(ConfigError, match="view"):
        GraspSceneConfig(view="close")


def test_samples_are_deterministic_and_piles_give_several(library):
    config = GraspSceneConfig(single_probability=0.0, stacked_probability=0.0, pile_counts=(4,))
    first = list(scene_samples(library, NAMES, 1, 7, config))
    again = list(scene_samples(library, NAMES, 1, 7, config))
    assert len(first) >= 2 and [s.name for s in first] == [s.name for s in again]
    for a, b in zip(first, again):
        np.testing.assert_array_equal(a.perfect_depth, b.perfect_depth)
        np.testing.assert_array_equal(a.grasps.centers, b.grasps.centers)


def test_bad_configs_and_inputs_are_refused(library):
    with pytest.raises(ConfigError):
        GraspSceneConfig(pile_counts=(1,))
    with pytest.raises(InputError):
        list(scene_samples(library, [], 0, 0))
