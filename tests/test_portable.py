"""The grid that the numbers entering the physics are snapped to (`ssargsim.sim.portable`)."""

import numpy as np
import pytest

from ssargsim.sim.portable import (
    LENGTH_STEP_M, snap, snap_array, snap_inertia, snap_mass, snap_position, snap_quaternion,
)


def test_last_bits_vanish_and_the_grid_is_kept():
    x = 0.123456789012345
    neighbours = [np.nextafter(x, 1.0), np.nextafter(x, 0.0), x + 1e-15, x - 1e-15]
    assert {snap_position([v])[0] for v in neighbours} == {snap_position([x])[0]}
    assert snap_position([x])[0] == pytest.approx(0.123456789, abs=1e-15)
    assert abs(snap_position([x])[0] - x) <= LENGTH_STEP_M / 2


def test_half_to_even_and_negative_values():
    assert snap([0.5, 1.5, 2.5, -0.5, -1.5], 1.0) == [0.0, 2.0, 2.0, -0.0, -2.0]
    np.testing.assert_array_equal(snap_array(np.array([[0.26, -0.26]]), 0.5), [[0.5, -0.5]])


def test_quaternion_grid():
    q = np.array([np.sqrt(0.5), 0.0, np.sqrt(0.5) + 3e-17, -1e-17])
    assert snap_quaternion(q) == [0.707106781, 0.0, 0.707106781, -0.0]


def test_mass_keeps_nine_significant_digits():
    assert snap_mass(0.1234567891234) == 0.123456789
    assert snap_mass(12345.678912345) == 12345.6789


def test_inertia_on_one_grid_below_its_largest_element():
    inertia = np.array([[2.5e-4, 1e-21, 3.3333333333e-6], [1e-21, 1.25e-4, 0.0], [3.3333333333e-6, 0.0, 4.0e-4]])
    ixx, iyy, izz, ixy, ixz, iyz = snap_inertia(inertia)
    assert (ixx, iyy, izz) == pytest.approx((2.5e-4, 1.25e-4, 4.0e-4), rel=1e-15)
    assert ixy == 0.0 and iyz == 0.0  # round-off around zero becomes zero
    assert ixz == pytest.approx(3.333333e-6, rel=1e-15)  # the grid is 1e-12 (nine digits below 4e-4)
