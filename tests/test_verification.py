"""The verified variant: network peaks checked against the target's feasible antipodal grasps."""

import numpy as np
import pytest

from ssargsim.errors import ConfigError
from ssargsim.perception.grasping.antipodal import AntipodalConfig
from ssargsim.perception.grasping.decoding import GraspPeaks
from ssargsim.perception.structures import angle_difference
from ssargsim.planning.config import CascadeConfig, VerifyConfig
from ssargsim.planning.pose import Fingers
from ssargsim.planning.ssargnet.cascade import plan_cascade
from ssargsim.planning.ssargnet.verification import lever_arms, verify_peaks

PX_PER_M = 500.0  # 1 px = 2 mm: the 85 mm stroke is 42.5 px


def _box(rows: slice, cols: slice) -> tuple[np.ndarray, np.ndarray]:
    """A 100 x 100 view: the table 0.70 m away, a 50 mm tall box on it."""
    depth = np.full((100, 100), 0.70, np.float32)
    mask = np.zeros((100, 100), bool)
    mask[rows, cols] = True
    depth[mask] = 0.65
    return mask, depth


def _peaks(angle: float) -> GraspPeaks:
    return GraspPeaks(np.array([50.0]), np.array([50.0]), np.array([angle]), np.array([20.0]), np.array([0.9]))


def _bump(row: int, col: int) -> np.ndarray:
    r, c = np.mgrid[:100, :100]
    return np.exp(-((r - row) ** 2 + (c - col) ** 2) / 50.0).astype(np.float32)


def test_a_peak_near_a_feasible_grasp_is_snapped_to_it():
    mask, depth = _box(slice(20, 80), slice(35, 65))  # 60 mm across the columns, 120 mm along the rows
    checked = verify_peaks(_peaks(0.0), _bump(50, 50), mask, depth, PX_PER_M, max_grasps=1)
    assert checked.verified.tolist() == [True]
    assert abs(checked.peaks.rows[0] - 50) <= 6 and abs(checked.peaks.cols[0] - 50) <= 6
    assert angle_difference(checked.peaks.angles[0], 0.0) < np.deg2rad(20)
    assert 30.0 <= checked.peaks.widths[0] <= 42.5  # the box (30 px) and the margins, within the stroke


def test_a_peak_closing_along_the_long_side_gives_way_to_the_best_feasible_grasp():
    mask, depth = _box(slice(20, 80), slice(35, 65))  # 120 mm along the rows: no grasp closes along them
    checked = verify_peaks(_peaks(np.pi / 2), _bump(40, 50), mask, depth, PX_PER_M, max_grasps=3)
    assert checked.verified.all() and len(checked.peaks) == 3
    assert (checked.peaks.rows[0], checked.peaks.cols[0]) == (40.0, 50.0)  # the quality maximum among them
    assert all(angle_difference(a, 0.0) < np.deg2rad(20) for a in checked.peaks.angles)
    centres = np.stack([checked.peaks.rows, checked.peaks.cols], axis=1)
    gaps = [np.abs(a - b).max() for i, a in enumerate(centres) for b in centres[i + 1:]]
    assert min(gaps) >= VerifyConfig().min_distance


def test_a_target_nearly_as_wide_as_the_stroke_is_verified_in_the_relaxed_pass():
    mask, depth = _box(slice(20, 80), slice(31, 69))  # 76 mm across: with 5 mm each side, 86 mm > 85 mm
    peak = _peaks(np.deg2rad(27.0))  # the network's angle off the short side: a chord of 85.3 mm
    loose = verify_peaks(peak, _bump(50, 50), mask, depth, PX_PER_M, max_grasps=1)
    assert loose.verified.tolist() == [False]
    tight = verify_peaks(peak, _bump(50, 50), mask, depth, PX_PER_M, max_grasps=1, config=VerifyConfig(relaxed=AntipodalConfig(opening_margin=0.002)))
    assert tight.verified.tolist() == [True]
    assert angle_difference(tight.peaks.angles[0], 0.0) < np.deg2rad(8)  # across the short side
    assert 38.0 <= tight.peaks.widths[0] <= 42.5  # the box (38 px) within the stroke (42.5 px)
    assert abs(tight.peaks.cols[0] - 49.5) <= 1.0  # centred between the sides


def test_the_after_miss_pass_runs_only_for_a_target_already_failed_on():
    rows, cols = np.mgrid[:100, :100]
    mask = (rows - 50) ** 2 + (cols - 50) ** 2 <= 21.4 ** 2  # 85.6 mm across: no centred grasp fits
    depth = np.where(mask, 0.667, 0.70).astype(np.float32)
    config = VerifyConfig(relaxed=AntipodalConfig(opening_margin=0.002),
                          after_miss=AntipodalConfig(opening_margin=0.002, parallel=0.5))
    first = verify_peaks(_peaks(0.0), _bump(50, 50), mask, depth, PX_PER_M, max_grasps=1, config=config)
    assert first.verified.tolist() == [False]  # the network's own (centred) peak
    retry = verify_peaks(_peaks(0.0), _bump(50, 50), mask, depth, PX_PER_M, max_grasps=1, config=config, failures=1)
    assert retry.verified.tolist() == [True]
    offset = np.hypot(retry.peaks.rows[0] - 50, retry.peaks.cols[0] - 50) / PX_PER_M
    assert 0.015 < offset < 0.035  # an off-centre chord
    assert retry.peaks.widths[0] <= 0.085 * PX_PER_M


def test_with_nothing_feasible_the_network_peaks_stay_unverified():
    mask, depth = _box(slice(20, 80), slice(20, 80))  # 120 mm both ways: wider than the stroke
    peaks = _peaks(0.3)
    checked = verify_peaks(peaks, _bump(50, 50), mask, depth, PX_PER_M, max_grasps=3)
    assert checked.verified.tolist() == [False]
    assert checked.peaks.angles.tolist() == [0.3] and checked.peaks.widths.tolist() == [20.0]


def test_the_verified_cascade_marks_its_grasps_and_closes_to_the_feasible_opening():
    from test_cascade import _frame, _network

    frame, masks = _frame()
    fingers = Fingers(lambda gap: 0.02)
    plain = plan_cascade(frame, masks, _network(), CascadeConfig(), fingers)
    checked = plan_cascade(frame, masks, _network(), CascadeConfig(verify=VerifyConfig()), fingers)
    assert checked[0].info["verified"] and checked[0].info["mask_index"] == 1
    assert not plain[0].info["verified"]
    # the high box is 30 frame px (12 view px) across u: the feasible opening, not the network's 30 view px
    assert checked[0].width < plain[0].width


def test_the_lever_arm_is_the_centroid_offset_across_the_jaws():
    mask = np.zeros((100, 100), bool)
    mask[40:61, 40:61] = True  # centroid (col 50, row 50)
    centers = np.array([[60.0, 50.0], [60.0, 50.0], [50.0, 53.0], [53.0, 54.0]])
    angles = np.array([0.0, np.pi / 2, 0.0, np.pi / 4])
    # closing along +col 10 px right of the centroid: on the axis (0); closing along +row: 10 px off it;
    # 3 px below, closing along +col: 3; (3, 4) px off, closing at 45 degrees: |3 - 4| / sqrt(2)
    np.testing.assert_allclose(lever_arms(centers, angles, mask), [0.0, 10.0, 3.0, 1.0 / np.sqrt(2)], atol=1e-12)


def test_balanced_grasps_of_a_slender_target_come_before_better_ones_near_its_end():
    mask, depth = _box(slice(47, 54), slice(10, 91))  # a 14 x 162 mm bar, centroid at col 50
    end = _bump(50, 85)  # the network prefers the end, and its peak is there
    peak = GraspPeaks(np.array([50.0]), np.array([74.0]), np.array([np.pi / 2]), np.array([20.0]), np.array([0.9]))
    near_end = verify_peaks(peak, end, mask, depth, PX_PER_M, max_grasps=3)
    assert near_end.verified.all() and near_end.peaks.cols[0] == 74  # within max_com_offset (25 px) of the centroid
    balanced = verify_peaks(peak, end, mask, depth, PX_PER_M, max_grasps=3,
                            config=VerifyConfig(balance_m=0.02))  # 10 px
    assert balanced.verified.all() and len(balanced.peaks) == 3
    assert np.all(np.abs(balanced.peaks.cols - 50) <= 10)  # three balanced grasps exist: they come first
    assert balanced.peaks.cols[0] > 55  # of them, the one the network prefers: towards its end
    assert all(angle_difference(a, np.pi / 2) < np.deg2rad(20) for a in balanced.peaks.angles)


def test_verify_config_is_checked():
    with pytest.raises(ConfigError, match="balance_m"):
        VerifyConfig(balance_m=0.0)
    with pytest.raises(ConfigError, match="match_px"):
        VerifyConfig(match_px=0.0)
    with pytest.raises(ConfigError, match="relaxed"):
        VerifyConfig(relaxed=0.002)
    with pytest.raises(ConfigError, match="after_miss"):
        VerifyConfig(after_miss=0.5)
