"""The collision-free strategy's height order on constructed point clouds."""

import numpy as np
import pytest

from ssargsim.errors import InputError
from ssargsim.planning.strategy import (height_layers, highest_first, misses_near, near_misses, object_heights,
                                       outside_workspace)


def _scene() -> tuple[np.ndarray, np.ndarray]:
    """A 4 x 6 image: object 1 at 30 mm, object 2 at 80 mm (one stray point at 0.5 m), 3 at 50 mm."""
    points = np.zeros((4, 6, 3))
    labels = np.zeros((4, 6), dtype=int)
    labels[:, 0:2], labels[:, 2:4], labels[:, 4:6] = 1, 2, 3
    points[..., 2] = np.where(labels == 1, 0.03, np.where(labels == 2, 0.08, 0.05))
    points[0, 2, 2] = 0.5  # a stray point: the 95th percentile of 8 points interpolates towards it
    points[3, 5] = np.nan  # an invalid pixel of object 3
    return points, labels


def test_heights_are_the_95th_percentile_of_the_valid_points():
    points, labels = _scene()
    heights = object_heights(points, labels, [1, 2, 3, 4])
    assert heights[1] == pytest.approx(0.03) and heights[3] == pytest.approx(0.05)
    assert heights[2] == pytest.approx(0.08 + 0.65 * (0.5 - 0.08))  # rank 0.95 * 7 = 6.65 of 8
    assert 4 not in heights  # no pixels
    assert 3 not in object_heights(points, labels, [3], min_points=8)  # 7 valid points only


def test_the_highest_goes_first_and_given_up_objects_last():
    heights = {1: 0.03, 2: 0.08, 3: 0.05}
    assert highest_first(heights) == [2, 3, 1]
    assert highest_first(heights, {2: 2, 3: 1}, give_up_after=2) == [3, 1, 2]


def test_height_layers_hold_the_objects_within_the_band_below_the_highest_left():
    heights = {1: 0.100, 2: 0.085, 3: 0.079, 4: 0.060, 5: 0.200}
    assert height_layers(heights, 0.02) == [[5], [1, 2], [3, 4]]  # 3 is 21 mm below 1: the next layer
    assert height_layers(heights, 0.0) == [[5], [1], [2], [3], [4]]
    assert height_layers(heights, 1.0) == [[5, 1, 2, 3, 4]]
    assert height_layers(heights, 1.0, {5: 2, 4: 3}, give_up_after=2) == [[1, 2, 3], [5, 4]]  # given up: last
    assert height_layers({}, 0.02) == []
    with pytest.raises(InputError, match="band"):
        height_layers(heights, -0.01)


def test_failures_count_for_the_objects_near_their_surface_points():
    points, labels = _scene()
    points[..., 0] = np.arange(6)[None, :] * 0.01  # x = 1 cm per column: object 1 at 0-1, 2 at 2-3, 3 at 4-5 cm
    near_2 = np.array([0.025, 0.0, 0.08])  # between object 2's columns, on its top
    on_3 = np.array([0.045, 0.0, 0.05])  # 5 mm from object 3's columns; object 2's nearest point is 3.4 cm away
    assert misses_near(points, labels, [1, 2, 3], [near_2, near_2], radius=0.01) == {2: 2}
    assert misses_near(points, labels, [1, 2, 3], [on_3, near_2], radius=0.01) == {2: 1, 3: 1}
    assert misses_near(points, labels, [1, 2], [on_3], radius=0.03) == {}  # object 2: 3.35 cm
    assert misses_near(points, labels, [1, 2, 3], [], radius=0.01) == {}


def test_objects_outside_the_workspace_by_more_than_the_margin():
    points, labels = _scene()
    points[..., 0] = np.arange(6)[None, :] * 0.01  # medians: object 1 at x = 5 mm, 2 at 25 mm, 3 at 45 mm
    points[..., 1] = 0.0
    # x in [20 - 10 - 4, 20 + 10 + 4] mm: object 1 is 1 mm outside, object 3 11 mm; 4 has no point
    assert outside_workspace(points, labels, [1, 2, 3, 4], (0.02, 0.0), (0.01, 0.5), margin=0.004) == {1, 3}
    assert outside_workspace(points, labels, [1, 2, 3], (0.02, 0.0), (0.01, 0.5), margin=0.03) == set()


def test_shapes_are_checked():
    with pytest.raises(InputError, match="expected"):
        object_heights(np.zeros((4, 6, 3)), np.zeros((4, 5), dtype=int), [1])


def test_near_misses_marks_the_points_within_the_radius_of_a_failed_grasp() -> None:
    points = np.zeros((2, 3, 3))
    points[..., 0] = [[0.00, 0.01, 0.05], [0.02, 0.03, 0.10]]  # x (m) along a row of points
    points[1, 2] = np.nan  # no depth
    near = near_misses(points, [np.array([0.0, 0.0, 0.0])], 0.025)
    assert near.tolist() == [[True, True, False], [True, False, False]]
    assert not near_misses(points, [], 0.025).any()
