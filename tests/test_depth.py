"""Tests of the simulated D435i depth model and the robust depth of Eq. 1."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy import ndimage

from ssargsim.sim.depth import (
    CAMERA_RATE_HZ,
    FRAME_PERIOD_S,
    DepthNoiseConfig,
    apply_depth_noise,
    capture_robust_depth,
    robust_depth,
    stereo_depth_sigma,
)

FX = 910.0
CONFIG = DepthNoiseConfig()


def _plane(z_m: float, shape: tuple[int, int] = (480, 640)) -> np.ndarray:
    return np.full(shape, z_m, dtype=np.float32)


def _step(shape: tuple[int, int] = (240, 320), column: int = 160) -> np.ndarray:
    """Left half at 0.5 m, right half at 0.6 m: one vertical depth edge at `column`."""
    depth = _plane(0.5, shape)
    depth[:, column:] = 0.6
    return depth


def _noise_std(z_m: float, seed: int = 0, n_frames: int = 4) -> float:
    rng = np.random.default_rng(seed)
    truth = _plane(z_m)
    errors = [apply_depth_noise(truth, FX, CONFIG, rng) - truth for _ in range(n_frames)]
    return float(np.std(np.stack(errors), dtype=np.float64))


def _reference_valid_median(frame: np.ndarray, kernel: int) -> np.ndarray:
    """Brute-force median of the valid (> 0) values of each replicate-padded window."""
    half = kernel // 2
    padded = np.pad(frame, half, mode="edge")
    out = np.zeros(frame.shape, dtype=np.float64)
    for r in range(frame.shape[0]):
        for c in range(frame.shape[1]):
            window = padded[r : r + kernel, c : c + kernel]
            values = window[window > 0]
            out[r, c] = np.median(values) if values.size else 0.0
    return out


def test_frame_period_is_30_hz() -> None:
    assert CAMERA_RATE_HZ == 30.0
    assert FRAME_PERIOD_S == pytest.approx(1.0 / 30.0)


def test_stereo_sigma_formula() -> None:
    # sigma_z = z^2 * subpixel / (fx * baseline) = 0.25 * 0.08 / (910 * 0.05)
    assert float(stereo_depth_sigma(0.5, FX, CONFIG)) == pytest.approx(4.3956e-4, rel=1e-4)
    assert float(stereo_depth_sigma(1.0, FX, CONFIG)) == pytest.approx(1.75824e-3, rel=1e-4)


@pytest.mark.parametrize("z_m", [0.5, 1.0])
def test_noise_std_matches_stereo_model_on_flat_plane(z_m: float) -> None:
    expected = z_m**2 * CONFIG.subpixel_rms_px / (FX * CONFIG.baseline_m)
    assert _noise_std(z_m) == pytest.approx(expected, rel=0.10)


def test_noise_is_unbiased_on_flat_plane() -> None:
    rng = np.random.default_rng(3)
    truth = _plane(1.0)
    noisy = apply_depth_noise(truth, FX, CONFIG, rng)
    sigma = float(stereo_depth_sigma(1.0, FX, CONFIG))
    assert abs(float(np.mean(noisy - truth, dtype=np.float64))) < 0.05 * sigma


def test_noise_std_grows_with_distance() -> None:
    stds = [_noise_std(z, n_frames=1) for z in (0.5, 1.0, 2.0, 4.0)]
    assert all(a < b for a, b in zip(stds, stds[1:], strict=False))
    assert stds[1] / stds[0] == pytest.approx(4.0, rel=0.15)  # quadratic in z


def test_focal_length_none_uses_config() -> None:
    truth = _plane(1.0, (64, 64))
    a = apply_depth_noise(truth, None, CONFIG, np.random.default_rng(5))
    b = apply_depth_noise(truth, CONFIG.fx_px, CONFIG, np.random.default_rng(5))
    np.testing.assert_array_equal(a, b)


def test_depth_edges_drop_pixels_and_flat_interior_keeps_them() -> None:
    column = 160
    noisy = apply_depth_noise(_step(column=column), FX, CONFIG, np.random.default_rng(1))
    reach = CONFIG.edge_dilation_px + 1
    band = noisy[:, column - reach : column + reach]
    interior = np.concatenate(
        [noisy[:, : column - reach].ravel(), noisy[:, column + reach :].ravel()]
    )
    assert np.count_nonzero(interior == 0.0) == 0
    assert np.mean(band == 0.0) == pytest.approx(CONFIG.edge_drop_prob, abs=0.05)


def test_no_edge_dropout_below_threshold() -> None:
    depth = _plane(0.5, (64, 64))
    depth[:, 32:] += 0.5 * CONFIG.edge_threshold_m
    noisy = apply_depth_noise(depth, FX, CONFIG, np.random.default_rng(2))
    assert np.count_nonzero(noisy == 0.0) == 0


def test_same_seed_same_frame_other_seed_differs() -> None:
    truth = _step()
    a = apply_depth_noise(truth, FX, CONFIG, np.random.default_rng(42))
    b = apply_depth_noise(truth, FX, CONFIG, np.random.default_rng(42))
    c = apply_depth_noise(truth, FX, CONFIG, np.random.default_rng(43))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    robust_a = capture_robust_depth(truth, FX, 3, CONFIG, np.random.default_rng(7))
    robust_b = capture_robust_depth(truth, FX, 3, CONFIG, np.random.default_rng(7))
    np.testing.assert_array_equal(robust_a, robust_b)


def test_capture_equals_robust_depth_of_sequential_noise_draws() -> None:
    truth = _step()
    rng = np.random.default_rng(9)
    frames = [apply_depth_noise(truth, FX, CONFIG, rng) for _ in range(3)]
    captured = capture_robust_depth(truth, FX, 3, CONFIG, np.random.default_rng(9))
    np.testing.assert_array_equal(captured, robust_depth(frames))


def test_disabled_config_returns_exact_values_with_range_clipping() -> None:
    truth = np.random.default_rng(0).uniform(0.3, 2.0, size=(50, 60)).astype(np.float32)
    truth[0, :4] = [0.1, 12.0, np.nan, np.inf]
    off = DepthNoiseConfig(enabled=False)
    out = apply_depth_noise(truth, FX, off, np.random.default_rng(0))
    np.testing.assert_array_equal(out[0, :4], 0.0)
    np.testing.assert_array_equal(out[1:], truth[1:])
    np.testing.assert_array_equal(out[0, 4:], truth[0, 4:])
    assert out.dtype == np.float32
    assert out is not truth
    assert np.isnan(truth[0, 2])  # the input is left untouched


def test_out_of_range_and_non_finite_pixels_become_zero() -> None:
    truth = _plane(1.0, (32, 32))
    bad = [0.1, 0.19, 10.5, 25.0, np.nan, np.inf, -np.inf, -1.0, 0.0]
    truth[10, : len(bad)] = bad
    out = apply_depth_noise(truth, FX, CONFIG, np.random.default_rng(4))
    np.testing.assert_array_equal(out[10, : len(bad)], 0.0)
    assert np.all(np.isfinite(out))
    assert np.all((out == 0.0) | ((out >= CONFIG.min_range_m) & (out <= CONFIG.max_range_m)))


@pytest.mark.parametrize("kernel", [3, 5, 7])
def test_robust_depth_of_identical_noiseless_frames_is_the_median_filter(kernel: int) -> None:
    image = np.random.default_rng(kernel).uniform(0.4, 1.2, size=(90, 120)).astype(np.float32)
    expected = ndimage.median_filter(image, size=kernel, mode="nearest")
    if kernel in (3, 5):
        np.testing.assert_array_equal(expected, cv2.medianBlur(image, kernel))
    out = robust_depth([image, image, image], kernel=kernel)
    np.testing.assert_array_equal(out, expected)
    np.testing.assert_array_equal(robust_depth(np.stack([image] * 2), kernel=kernel), expected)
    np.testing.assert_array_equal(robust_depth(image, kernel=kernel), expected)


@pytest.mark.parametrize("kernel", [3, 5, 7])
def test_median_leaves_out_invalid_pixels(kernel: int) -> None:
    rng = np.random.default_rng(10 + kernel)
    frame = rng.uniform(0.4, 1.2, size=(14, 17)).astype(np.float32)
    frame[rng.random(frame.shape) < 0.3] = 0.0
    frame[:6, :6] = 0.0  # a hole larger than a 5 x 5 window
    expected = _reference_valid_median(frame, kernel)
    np.testing.assert_allclose(robust_depth(frame, kernel=kernel), expected, rtol=0, atol=1e-6)


def test_mean_over_frames_uses_only_frames_with_valid_medians() -> None:
    valid = _plane(0.8, (10, 10))
    other = _plane(1.0, (10, 10))
    empty = np.zeros((10, 10), dtype=np.float32)
    out = robust_depth([valid, empty, other])
    np.testing.assert_allclose(out, 0.9, rtol=1e-6)
    np.testing.assert_array_equal(robust_depth([empty, empty]), 0.0)


def test_robust_depth_treats_non_finite_as_invalid() -> None:
    frame = _plane(0.8, (12, 12))
    frame[5, 5] = np.nan
    frame[2, 3] = np.inf
    frame[7, 7] = -0.3
    np.testing.assert_allclose(robust_depth(frame), 0.8, rtol=1e-6)


def test_eq1_reduces_noise_versus_a_single_frame() -> None:
    truth = _plane(1.0)
    rng = np.random.default_rng(11)
    single_std = float(np.std(apply_depth_noise(truth, FX, CONFIG, rng) - truth))
    robust_1 = capture_robust_depth(truth, FX, 1, CONFIG, rng)
    robust_5 = capture_robust_depth(truth, FX, 5, CONFIG, rng)
    std_1 = float(np.std(robust_1 - truth))
    std_5 = float(np.std(robust_5 - truth))
    assert std_1 < 0.7 * single_std
    assert std_5 < 0.7 * std_1
    assert std_5 < 0.4 * single_std


def test_eq1_fills_edge_dropout() -> None:
    out = capture_robust_depth(_step(), FX, 5, CONFIG, np.random.default_rng(12))
    assert np.count_nonzero(out == 0.0) == 0


@pytest.mark.parametrize(
    "frames",
    [
        np.zeros(5, dtype=np.float32),
        np.zeros((2, 3, 4, 5), dtype=np.float32),
        [np.ones((4, 4)), np.ones((4, 5))],
        [],
        np.zeros((0, 4, 4), dtype=np.float32),
        [np.ones((2, 4, 4))],
        [np.ones((0, 4))],
    ],
)
def test_robust_depth_rejects_bad_frames(frames: object) -> None:
    with pytest.raises(ValueError, match="frame"):
        robust_depth(frames)  # type: ignore[arg-type]


@pytest.mark.parametrize("kernel", [0, 2, 4, -3])
def test_robust_depth_rejects_even_or_non_positive_kernel(kernel: int) -> None:
    with pytest.raises(ValueError, match="odd"):
        robust_depth(_plane(1.0, (8, 8)), kernel=kernel)


def test_capture_and_noise_reject_bad_arguments() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="n_frames"):
        capture_robust_depth(_plane(1.0, (8, 8)), FX, 0, CONFIG, rng)
    with pytest.raises(ValueError, match="fx"):
        apply_depth_noise(_plane(1.0, (8, 8)), 0.0, CONFIG, rng)
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        apply_depth_noise(np.ones((2, 8, 8)), FX, CONFIG, rng)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"min_range_m": 2.0, "max_range_m": 1.0},
        {"baseline_m": 0.0},
        {"subpixel_rms_px": -0.1},
        {"edge_drop_prob": 1.5},
        {"correlated_variance_fraction": -0.1},
        {"edge_dilation_px": -1},
        {"correlation_length_px": 0},
    ],
)
def test_config_rejects_invalid_values(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError, match="DepthNoiseConfig"):
        DepthNoiseConfig(**kwargs)
