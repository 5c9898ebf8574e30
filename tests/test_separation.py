"""Algorithm 1 (target separation) and the 240 x 240 input view, on constructed images."""

import cv2
import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.planning.ssargnet.separation import separate_target, separate_targets
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.planning.ssargnet.view import workspace_view


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """A table at 0.78 m, a box top at 0.70 m (rows 10-19, cols 10-19) and a deeper neighbour at
    0.75 m right beside it (cols 20-29); the box's mask spills one column onto the neighbour."""
    depth = np.full((40, 40), 0.78, dtype=np.float32)
    depth[10:20, 10:20] = 0.70
    depth[10:20, 20:30] = 0.75
    mask = np.zeros((40, 40), dtype=bool)
    mask[10:20, 10:21] = True  # 100 pixels of the box, 10 of the neighbour
    return depth, mask


def test_a_mask_touching_a_deeper_neighbour():
    depth, mask = _scene()
    single = separate_target(mask, depth)
    mean = np.float32((100 * np.float32(0.70) + 10 * np.float32(0.75)) / 110)  # hand-computed: 0.70454...
    assert single.dtype == np.float32 and single.shape == depth.shape
    np.testing.assert_allclose(single[10:20, 10:20], 0.70)  # nearer than the mean: kept
    np.testing.assert_allclose(single[10:20, 20], mean, rtol=1e-6)  # the neighbour's sliver: the mean
    np.testing.assert_allclose(single[~mask], mean, rtol=1e-6)  # everything outside the mask: the mean
    assert np.isclose(mean, 0.704545, atol=1e-5)


def test_invalid_pixels_inside_the_mask_take_the_mean_and_do_not_count():
    depth, mask = _scene()
    depth[12, 12] = 0.0  # an invalid reading on the box
    single = separate_target(mask, depth)
    mean = (99 * 0.70 + 10 * 0.75) / 109
    assert single[12, 12] == pytest.approx(mean, rel=1e-6)
    assert single[0, 0] == pytest.approx(mean, rel=1e-6)


def test_a_pixel_at_the_mean_is_kept_and_a_flat_target_becomes_flat():
    depth = np.full((8, 8), 0.5, dtype=np.float32)
    mask = np.zeros((8, 8), dtype=bool)
    mask[2:4, 2:4] = True
    np.testing.assert_array_equal(separate_target(mask, depth), np.full((8, 8), 0.5, dtype=np.float32))


def test_the_map_is_algorithm_1_over_the_whole_frame_for_any_mask():
    """Computed inside the mask's bounding box, the map equals lines 3-9 applied to every pixel of
    the frame: masks of scattered pixels, masks on the frame's border, NaN and zero depths."""
    rng = np.random.default_rng(7)
    depth = rng.uniform(0.5, 0.9, (30, 50)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.05] = 0.0
    depth[3, 4] = np.nan
    masks = [rng.random(depth.shape) < p for p in (0.02, 0.3)]
    border = np.zeros(depth.shape, dtype=bool)
    border[-3:, -5:] = True
    border[0, 0] = True
    for mask in [*masks, border]:
        target = np.where(mask, depth, 0.0).astype(np.float32)  # line 3, over the frame
        mean = np.float32(target[target > 0].mean())
        expected = np.where((target > mean) | (target == 0.0), mean, target)  # lines 5-9
        single = separate_target(mask, depth)
        assert single.dtype == np.float32
        np.testing.assert_array_equal(single, expected)


def test_every_mask_gets_its_own_map_and_bad_input_is_refused():
    depth, mask = _scene()
    other = np.zeros_like(mask)
    other[10:20, 22:30] = True
    maps = separate_targets(np.stack([mask, other]), depth)
    assert maps.shape == (2, 40, 40)
    np.testing.assert_allclose(maps[1][10:20, 22:30], 0.75)
    np.testing.assert_allclose(maps[1][0, 0], 0.75)
    assert separate_targets(np.zeros((0, 40, 40), bool), depth).shape == (0, 40, 40)
    with pytest.raises(InputError, match="no valid depth"):
        separate_target(np.zeros_like(mask), depth)
    with pytest.raises(InputError, match="same"):
        separate_target(mask[:10], depth)


def _down_looking_camera() -> tuple[np.ndarray, np.ndarray]:
    """The D435i of the cell: 0.78 m above (0.5, 0), looking down, image up = base -x."""
    K = np.array([[910.0, 0.0, 640.0], [0.0, 910.0, 360.0], [0.0, 0.0, 1.0]])
    T = np.eye(4)
    T[:3, :3] = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])  # columns: x, y, z of the camera
    T[:3, 3] = (0.5, 0.0, 0.78)
    return K, T


def test_the_workspace_view_is_the_square_around_the_table_region():
    K, T = _down_looking_camera()
    view = workspace_view(K, T, (1280, 720), (0.5, 0.0), (0.20, 0.26))
    # Base y spans image u: 2 * 0.26 m * 910 / 0.78 m = 606.7 px (+ 2 x 8 px margin), centred on u = 640.
    assert view.side == 623 and view.size == 240
    assert (view.u0, view.v0) == (328, 48)
    assert view.scale == pytest.approx(623 / 240)
    corners = np.array([[640 - 303.3, 360 - 233.3], [640 + 303.3, 360 + 233.3]])
    inside = view.to_view(corners)
    assert np.all(inside >= 0) and np.all(inside < 240)


def test_view_mapping_round_trips_and_matches_the_crop():
    view = SquareView(u0=328, v0=48, side=623, size=240)
    uv = np.array([[0.0, 0.0], [119.5, 119.5], [239.0, 17.0]])
    np.testing.assert_allclose(view.to_view(view.to_frame(uv)), uv, atol=1e-9)
    # The view's centre, (119.5 + 0.5) x 623/240 - 0.5 = 311 px into the square.
    np.testing.assert_allclose(view.to_frame([[119.5, 119.5]]), [[328 + 311.0, 48 + 311.0]], atol=1e-9)
    columns = np.tile(np.arange(1280, dtype=np.float32), (720, 1))
    expected = view.to_frame(np.stack([np.arange(240), np.zeros(240)], axis=1))[:, 0]
    crop = view.crop(columns)  # area averaging: each view pixel is the mean of the frame pixels it covers
    assert crop.shape == (240, 240) and np.max(np.abs(crop[0] - expected)) < 0.05
    nearest = view.crop(columns, cv2.INTER_NEAREST_EXACT)
    assert np.max(np.abs(nearest[0] - expected)) <= 0.5 + 1e-6  # the frame pixel whose centre is nearest
    mask = np.zeros((720, 1280), bool)
    mask[300:400, 600:700] = True
    assert view.crop(mask).dtype == bool
    with pytest.raises(InputError, match="does not fit"):
        SquareView(u0=900, v0=0, side=623).crop(columns)


def test_the_centred_view_is_the_largest_square_in_the_middle():
    assert SquareView.centred((720, 1280), 240) == SquareView(u0=280, v0=0, side=720, size=240)
    assert SquareView.centred((301, 200), 100) == SquareView(u0=0, v0=50, side=200, size=100)  # (301 - 200) // 2
    assert SquareView.centred((64, 64), 64).scale == 1.0


def test_the_object_view_is_a_metric_square_around_the_target():
    from ssargsim.planning.ssargnet.view import object_view

    K = np.array([[600.0, 0.0, 320.0], [0.0, 600.0, 240.0], [0.0, 0.0, 1.0]])
    depth = np.full((480, 640), 0.8, np.float32)
    mask = np.zeros((480, 640), bool)
    mask[200:260, 300:380] = True
    depth[mask] = 0.6
    view = object_view(mask, depth, K, 0.2, 240)
    assert view.side == 200  # 0.2 m * 600 px / 0.6 m
    assert (view.u0, view.v0) == (240, 130)  # centred on the box (300..379, 200..259)
    corner = np.zeros_like(mask)
    corner[0:10, 630:640] = True
    edge = object_view(corner, depth, K, 0.2, 240)
    assert (edge.u0, edge.v0, edge.side) == (640 - 150, 0, 150)  # 0.2 * 600 / 0.8, inside the frame
    with pytest.raises(InputError, match="valid depth"):
        object_view(np.zeros_like(mask), depth, K, 0.2)
