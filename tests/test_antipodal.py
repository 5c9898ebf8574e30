"""Antipodal grasp labels on constructed top views (400 px per metre: 0.4 px per mm)."""

import numpy as np
import pytest

from ssargsim.perception.grasping.antipodal import AntipodalConfig, label_grasps
from ssargsim.errors import ConfigError, InputError

PX_PER_M = 400.0


def _bar(rows=(110, 126), cols=(40, 200)):
    mask = np.zeros((240, 240), bool)
    mask[rows[0] : rows[1], cols[0] : cols[1]] = True
    depth = np.full((240, 240), 0.78, np.float32)
    depth[mask] = 0.74
    return mask, depth


def test_a_bar_is_grasped_across_its_width_near_its_middle():
    mask, depth = _bar()  # 400 x 40 mm, long along x
    grasps = label_grasps(mask, depth, PX_PER_M)
    assert len(grasps) > 0
    assert np.all(np.abs(np.abs(np.degrees(grasps.angles)) - 90.0) <= 15.0 + 1e-9)  # closing across the bar (y)
    assert np.all(grasps.openings >= 16 + 2 * 0.005 * PX_PER_M - 1e-9)  # at least the 16 px width + margins
    assert np.all(grasps.openings <= 0.085 * PX_PER_M)
    assert np.all(np.abs(grasps.centers[:, 0] - 119.5) <= 0.05 * PX_PER_M + 1)  # within 50 mm of the centroid
    assert np.allclose(grasps.jaw_sizes, round(0.022 * PX_PER_M))


def test_wide_objects_have_no_grasp_and_neighbours_block_fingers():
    wide, depth = _bar(rows=(60, 180), cols=(60, 180))  # 300 x 300 mm
    assert len(label_grasps(wide, depth, PX_PER_M)) == 0
    mask, depth = _bar()
    high = depth.copy()
    high[127:140, 40:200] = 0.74  # a neighbour as high as the bar, 1 px away: fingers would land on it
    assert len(label_grasps(mask, high, PX_PER_M)) == 0
    low = depth.copy()
    low[127:140, 40:200] = 0.77  # a neighbour 3 cm lower: below the fingertips
    assert len(label_grasps(mask, low, PX_PER_M)) == len(label_grasps(mask, depth, PX_PER_M))


def test_a_round_object_is_grasped_in_every_direction():
    yy, xx = np.mgrid[0:240, 0:240]
    disc = (xx - 120) ** 2 + (yy - 120) ** 2 <= 10 ** 2  # a 50 mm disc
    depth = np.full((240, 240), 0.78, np.float32)
    depth[disc] = 0.72
    grasps = label_grasps(disc, depth, PX_PER_M)
    assert len(np.unique(np.round(grasps.angles, 6))) == AntipodalConfig().angles


def test_bad_input_is_refused():
    mask, depth = _bar()
    with pytest.raises(InputError):
        label_grasps(mask[:10], depth, PX_PER_M)
    with pytest.raises(InputError):
        label_grasps(np.zeros_like(mask), depth, PX_PER_M)
    with pytest.raises(ConfigError):
        AntipodalConfig(parallel=0.0)


def test_a_disc_wider_than_the_stroke_has_off_centre_grasps_only_with_a_looser_parallel_rule():
    px_per_m = 500.0  # 2 mm per px
    rows, cols = np.mgrid[:100, :100]
    mask = (rows - 50) ** 2 + (cols - 50) ** 2 <= 21.4 ** 2  # 85.6 mm across (a tuna can lying flat)
    depth = np.where(mask, 0.667, 0.70).astype(np.float32)
    assert not len(label_grasps(mask, depth, px_per_m, AntipodalConfig(opening_margin=0.002)))
    tapered = label_grasps(mask, depth, px_per_m, AntipodalConfig(opening_margin=0.002, parallel=0.5))
    assert len(tapered)
    offsets = np.hypot(*(tapered.centers - 50).T) / px_per_m
    assert np.all((offsets > 0.015) & (offsets < 0.035))  # off-centre chords (the oracle's: 24 mm)
    assert np.all(tapered.openings <= 0.085 * px_per_m)
