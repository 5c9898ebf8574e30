"""Uncovered targets: above-table regions no mask covers, and the cascade's fallback onto them."""

import numpy as np
import pytest

from ssargsim.errors import ConfigError, InputError
from ssargsim.planning.config import CascadeConfig, UncoveredConfig
from ssargsim.planning.ssargnet.cascade import Frame, plan_cascade
from ssargsim.planning.ssargnet.uncovered import uncovered_targets
from test_cascade import K, T_BASE_CAMERA, _network

WORKSPACE = ((0.0, 0.0), (0.2, 0.2))
"""Pile region (base frame, m): the whole 200 x 160 image (0.2 x 0.16 m at 0.5 m) lies inside."""


def _table() -> np.ndarray:
    """The table 0.5 m below the camera (base z = 0)."""
    return np.full((160, 200), 0.5, np.float32)


def _regions(depth: np.ndarray, masks: np.ndarray | None = None, **config: object) -> np.ndarray:
    masks = np.zeros((0, *depth.shape), bool) if masks is None else masks
    return uncovered_targets(depth, K, T_BASE_CAMERA, masks, *WORKSPACE, UncoveredConfig(**config))


def test_an_unmasked_object_is_one_region_of_its_pixels() -> None:
    depth = _table()
    depth[50:80, 60:90] = 0.483  # 17 mm high, 30 x 30 px
    regions = _regions(depth)
    assert regions.shape == (1, 160, 200)
    expected = np.zeros((160, 200), bool)
    expected[50:80, 60:90] = True
    assert np.array_equal(regions[0], expected)


def test_masked_objects_and_their_borders_are_not_targets() -> None:
    depth = _table()
    depth[50:80, 60:90] = 0.47
    masks = np.zeros((1, 160, 200), bool)
    masks[0, 52:78, 62:88] = True  # SS-Net's mask misses a 2 px border
    assert len(_regions(depth, masks)) == 0
    assert len(_regions(depth, masks, mask_margin_px=0)) == 0  # the border alone is too small


def test_the_larger_region_comes_first_and_small_ones_are_dropped() -> None:
    depth = _table()
    depth[20:40, 20:40] = 0.48  # 400 px
    depth[60:100, 100:140] = 0.46  # 1600 px
    depth[130:140, 10:20] = 0.47  # 100 px: below min_pixels
    regions = _regions(depth)
    assert [int(r.sum()) for r in regions] == [1600, 400]


def test_table_noise_and_points_outside_the_workspace_are_not_targets() -> None:
    depth = _table()
    depth[50:80, 60:90] = 0.497  # 3 mm: below min_height
    assert len(_regions(depth)) == 0
    depth = _table()
    depth[50:80, 160:190] = 0.47  # x from 0.056 m on: outside a workspace ending at 0.05 m
    small = uncovered_targets(depth, K, T_BASE_CAMERA, np.zeros((0, 160, 200), bool), (-0.05, 0.0), (0.1, 0.2),
                              UncoveredConfig(workspace_margin=0.0))
    assert len(small) == 0


def test_errors_name_what_to_give() -> None:
    with pytest.raises(InputError, match="workspace_center"):
        uncovered_targets(_table(), K, T_BASE_CAMERA, np.zeros((0, 160, 200), bool), None, None)
    with pytest.raises(ConfigError, match="min_height"):
        UncoveredConfig(min_height=0.0)
    with pytest.raises(ConfigError, match="min_pixels"):
        UncoveredConfig(min_pixels=0)


def test_the_cascade_falls_back_on_uncovered_regions_only_when_the_masks_give_nothing() -> None:
    depth = _table()
    depth[40:120, 40:80] = 0.47  # a box SS-Net found
    depth[60:90, 120:150] = 0.483  # and a small one it missed
    frame = Frame(np.zeros((160, 200, 3), np.uint8), depth, K, T_BASE_CAMERA, *WORKSPACE)
    found = np.zeros((1, 160, 200), bool)
    found[0, 40:120, 40:80] = True
    fallback = CascadeConfig(uncovered=UncoveredConfig())
    with_masks = plan_cascade(frame, found, _network(), fallback)
    assert with_masks and not any(g.info.get("uncovered") for g in with_masks)
    assert all(g.info["mask_index"] == 0 for g in with_masks)

    depth[40:120, 40:80] = 0.5  # the found box taken away: SS-Net now sees nothing
    none = np.zeros((0, 160, 200), bool)
    assert plan_cascade(frame, none, _network(), CascadeConfig()) == []  # the paper's cascade: nothing
    grasps = plan_cascade(frame, none, _network(), fallback)
    assert grasps and all(g.info["uncovered"] and g.info["mask_index"] == 0 for g in grasps)
    x, y = grasps[0].position[:2]
    assert 120 <= 100 + x / 0.5 * 500 <= 150 and 60 <= 80 - y / 0.5 * 500 <= 90  # on the missed box
    assert grasps[0].info["timing"]["segmentation"] > 0.0  # the search counts as segmentation
    with pytest.raises(InputError, match="workspace"):
        plan_cascade(Frame(frame.rgb, depth, K, T_BASE_CAMERA), none, _network(), fallback)
