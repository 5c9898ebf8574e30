"""The 7-DoF conversion (Eq. 9–16) against hand-computed poses on constructed depth images."""

import math

import numpy as np
import pytest

from ssargsim.errors import ConfigError, GeometryError, InputError
from ssargsim.planning.config import PoseConfig
from ssargsim.planning.pose import Fingers, grasp_pose

FX = 500.0
K = np.array([[FX, 0.0, 100.0], [0.0, FX, 80.0], [0.0, 0.0, 1.0]])
# Camera 0.5 m above the base origin looking straight down: x_cam = x, y_cam = -y, z_cam = -z.
T_BASE_CAMERA = np.eye(4)
T_BASE_CAMERA[:3, :3] = np.diag([1.0, -1.0, -1.0])
T_BASE_CAMERA[:3, 3] = [0.0, 0.0, 0.5]


REACH_20MM = Fingers(lambda gap: 0.02)
"""Fingertips 20 mm beyond the TCP at every gap."""


def _plane(height: float, slope_deg: float = 0.0) -> np.ndarray:
    """Depth (m) of the surface z = height + tan(slope) * x seen by the camera (200 x 160 px)."""
    v, u = np.mgrid[0:160, 0:200].astype(float)
    rx, t = (u - K[0, 2]) / FX, math.tan(math.radians(slope_deg))
    # A ray (rx, ry, 1) * d meets z_base = 0.5 - d = height + t * rx * d.
    return (0.5 - height) / (1.0 + t * rx)


def test_a_flat_top_gives_a_top_down_grasp_at_the_hand_computed_point():
    grasp = grasp_pose([100.0, 80.0], 0.0, 80.0, _plane(0.05), K, T_BASE_CAMERA, fingers=REACH_20MM)
    # Surface point (0, 0, 0.05); TCP 25 mm below along straight down; width 80 px at 0.45 m.
    np.testing.assert_allclose(grasp.position, [0.0, 0.0, 0.025], atol=1e-9)
    np.testing.assert_allclose(grasp.approach, [0.0, 0.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(abs(grasp.rotation[:, 0] @ [1.0, 0.0, 0.0]), 1.0, atol=1e-9)
    assert grasp.width == pytest.approx(80.0 * 0.45 / FX)
    unchanged = grasp_pose([100.0, 80.0], 0.0, 80.0, _plane(0.05), K, T_BASE_CAMERA, PoseConfig(min_width=0.06))
    assert unchanged.width == pytest.approx(80.0 * 0.45 / FX)  # 72 mm: above the floor
    narrow = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.05), K, T_BASE_CAMERA, PoseConfig(min_width=0.06))
    assert narrow.width == pytest.approx(0.06)  # 40 px at 0.45 m is 36 mm, raised to the floor


def test_a_tilted_low_grasp_clears_the_table_over_the_whole_closing_sweep():
    # The 2F-85-like sweep: tips 11 mm beyond the TCP fully open (85 mm), 23 mm closed.
    fingers = Fingers(lambda gap: 0.023 - 0.012 * gap / 0.085, opening_margin=0.015)
    grasp = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.01, 20.0), K, T_BASE_CAMERA, fingers=fingers)
    tilt = math.radians(20.0)
    assert math.degrees(math.acos(-grasp.approach[2])) == pytest.approx(20.0, abs=1e-4)
    # 40 px at ~0.49 m is ~39 mm; the executor opens 15 mm more. Open, a tip is 0.023 - 0.012 * opening
    # / 0.085 along the approach and opening / 2 aside along the tilted closing axis; closed, 23 mm
    # along and nothing aside. The open state is the lower one here, and it sits 2 mm above the table.
    assert grasp.width == pytest.approx(40.0 * 0.49 / FX, rel=0.02)
    opening = grasp.width + 0.015
    open_drop = (0.023 - 0.012 * opening / 0.085) * math.cos(tilt) + opening / 2 * math.sin(tilt)
    assert open_drop > 0.023 * math.cos(tilt)
    assert grasp.position[2] == pytest.approx(0.002 + open_drop, abs=1e-9)


def test_with_a_contact_slack_the_tips_clear_the_table_only_down_to_the_contact_gap():
    fingers = Fingers(lambda gap: 0.023 - 0.012 * gap / 0.085)  # 23 mm closed, 11 mm open
    thin = _plane(0.015)  # a 15 mm plate: 25 mm below its top would be under the table
    closed = grasp_pose([100.0, 80.0], 0.0, 70.0, thin, K, T_BASE_CAMERA, fingers=fingers)
    width = 70.0 * 0.485 / FX  # 68 mm
    assert closed.width == pytest.approx(width)
    assert closed.position[2] == pytest.approx(0.002 + 0.023)  # closed tips 2 mm above the table
    slack = 0.01
    contact = grasp_pose([100.0, 80.0], 0.0, 70.0, thin, K, T_BASE_CAMERA, PoseConfig(contact_slack=slack),
                         fingers=fingers)
    # Top-down, the tips are lowest at the smallest gap of the sweep: the width less the slack.
    assert contact.position[2] == pytest.approx(0.002 + 0.023 - 0.012 * (width - slack) / 0.085)
    assert contact.position[2] < closed.position[2] - 0.005
    with pytest.raises(ConfigError, match="contact_slack"):
        PoseConfig(contact_slack=-0.01)


def test_a_tilt_floor_slack_tilts_a_low_grasp_back_until_the_table_costs_no_more_than_the_slack():
    # Tips 20 mm beyond the TCP at every gap, opened to the width: on a 20-degree slope 10 mm above
    # the table (closing along the slope), the floor backs a tilt t off by
    # (0.002 - 0.010) / cos t + 0.045 + tan t * width / 2 along the approach, 37 mm top-down.
    fingers = Fingers(lambda gap: 0.02)
    slope = _plane(0.01, 20.0)
    paper = grasp_pose([100.0, 80.0], 0.0, 40.0, slope, K, T_BASE_CAMERA, fingers=fingers)
    width = paper.width

    def backoff(tilt: float) -> float:
        return -0.008 / math.cos(tilt) + 0.045 + math.tan(tilt) * width / 2

    assert backoff(0.0) == pytest.approx(0.037)
    assert backoff(math.radians(20.0)) - backoff(0.0) == pytest.approx(0.0066, abs=2e-4)
    roomy = grasp_pose([100.0, 80.0], 0.0, 40.0, slope, K, T_BASE_CAMERA, PoseConfig(tilt_floor_slack=0.01),
                       fingers=fingers)
    np.testing.assert_allclose(roomy.position, paper.position, atol=1e-12)  # 6.6 mm is within 10 mm
    tight = grasp_pose([100.0, 80.0], 0.0, 40.0, slope, K, T_BASE_CAMERA, PoseConfig(tilt_floor_slack=0.002),
                       fingers=fingers)
    tilt = math.acos(-tight.approach[2])
    wanted = math.radians(20.0) * 0.5  # solve backoff(t) = 0.039 by bisection, as the pose does
    for step in range(2, 40):
        wanted += math.radians(20.0) / 2 ** step * (1 if backoff(wanted) < 0.039 else -1)
    assert tilt <= wanted + 1e-9 and math.degrees(wanted - tilt) < 20.0 / 256 + 1e-6
    # The tips still clear the table: the TCP is the tilted one, backed off by backoff(tilt).
    assert tight.position[2] == pytest.approx(0.01 - 0.025 * math.cos(tilt) + math.cos(tilt) * backoff(tilt))
    flat = PoseConfig(tilt_floor_slack=0.0)
    top = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.01), K, T_BASE_CAMERA, flat, fingers=fingers)
    np.testing.assert_allclose(top.approach, [0.0, 0.0, -1.0], atol=1e-12)  # nothing to tilt back
    with pytest.raises(ConfigError, match="tilt_floor_slack"):
        PoseConfig(tilt_floor_slack=-0.001)


def _box_on_a_slab() -> tuple[np.ndarray, np.ndarray]:
    """A 41 x 41 px box, top at 90 mm, on a slab whose top is at 50 mm, and the box's mask."""
    depth = _plane(0.05)
    mask = np.zeros(depth.shape, bool)
    mask[60:101, 80:121] = True
    depth[mask] = 0.5 - 0.09
    return depth, mask


def test_a_support_clearance_keeps_the_fingertips_off_what_the_target_rests_on():
    depth, mask = _box_on_a_slab()
    plain = grasp_pose([100.0, 80.0], 0.0, 60.0, depth, K, T_BASE_CAMERA, fingers=REACH_20MM, target_mask=mask)
    assert plain.position[2] == pytest.approx(0.09 - 0.025)  # tips at 45 mm: 5 mm into the slab
    config = PoseConfig(support_clearance=0.002)
    held = grasp_pose([100.0, 80.0], 0.0, 60.0, depth, K, T_BASE_CAMERA, config, fingers=REACH_20MM, target_mask=mask)
    assert held.position[2] == pytest.approx(0.05 + 0.002 + 0.02)  # tips 2 mm above the slab
    short = np.zeros_like(mask)
    short[63:98, 83:118] = True  # a mask 3 px short of the box's edge: its top is not taken for a support
    assert grasp_pose([100.0, 80.0], 0.0, 60.0, depth, K, T_BASE_CAMERA, config, fingers=REACH_20MM,
                      target_mask=short).position[2] == pytest.approx(0.072)
    beside = depth.copy()
    beside[:, :80], beside[:, 121:] = 0.5, 0.5  # the table beside the box, not a slab: only the table floor
    assert grasp_pose([100.0, 80.0], 0.0, 60.0, beside, K, T_BASE_CAMERA, config, fingers=REACH_20MM,
                      target_mask=mask).position[2] == pytest.approx(0.065)
    across = grasp_pose([100.0, 80.0], math.pi / 2, 60.0, depth, K, T_BASE_CAMERA, config, fingers=REACH_20MM,
                        target_mask=mask)
    assert across.position[2] == pytest.approx(0.072)  # closing along v: the same slab under the fingers
    slab_only = ~mask
    slab_only[:, :40] = False  # only some of the slab counts (e.g. another object's mask): still under the fingers
    assert grasp_pose([100.0, 80.0], 0.0, 60.0, depth, K, T_BASE_CAMERA, config, fingers=REACH_20MM, target_mask=mask,
                      support_mask=slab_only).position[2] == pytest.approx(0.072)
    nothing = np.zeros_like(mask)  # no pixel may hold the fingers up: only the table counts
    assert grasp_pose([100.0, 80.0], 0.0, 60.0, depth, K, T_BASE_CAMERA, config, fingers=REACH_20MM, target_mask=mask,
                      support_mask=nothing).position[2] == pytest.approx(0.065)
    with pytest.raises(ConfigError, match="support_clearance"):
        PoseConfig(support_clearance=-0.001)


def test_the_image_angle_sets_the_closing_axis():
    grasp = grasp_pose([100.0, 80.0], math.pi / 2, 40.0, _plane(0.05), K, T_BASE_CAMERA)
    # Image +v is camera +y, which is base -y.
    np.testing.assert_allclose(np.abs(grasp.rotation[:, 0]), [0.0, 1.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.linalg.det(grasp.rotation), 1.0, atol=1e-9)


def test_a_low_object_keeps_the_fingertips_off_the_table():
    grasp = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.01), K, T_BASE_CAMERA, fingers=REACH_20MM)
    # 10 mm - 25 mm would put the tips at -35 mm: the TCP rises to 2 mm + 20 mm.
    assert grasp.position[2] == pytest.approx(0.022)


def test_a_tilted_surface_tilts_the_approach_along_its_normal():
    grasp = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.05, 20.0), K, T_BASE_CAMERA)
    normal = np.array([-math.sin(math.radians(20.0)), 0.0, math.cos(math.radians(20.0))])
    np.testing.assert_allclose(grasp.approach, -normal, atol=1e-6)
    assert abs(grasp.rotation[:, 0] @ grasp.approach) < 1e-9  # the closing axis stays normal to it


def test_the_target_mask_keeps_a_tilted_neighbour_out_of_the_normal():
    depth = _plane(0.05)
    depth[:, 104:] = _plane(0.05, 40.0)[:, 104:]  # a tilted neighbour from 4 px right of the centre
    target = np.zeros(depth.shape, dtype=bool)
    target[:, :104] = True
    mixed = grasp_pose([100.0, 80.0], 0.0, 40.0, depth, K, T_BASE_CAMERA)
    own = grasp_pose([100.0, 80.0], 0.0, 40.0, depth, K, T_BASE_CAMERA, target_mask=target)
    assert math.degrees(math.acos(-mixed.approach[2])) > 5.0
    np.testing.assert_allclose(own.approach, [0.0, 0.0, -1.0], atol=1e-9)
    with pytest.raises(InputError, match="target_mask"):
        grasp_pose([100.0, 80.0], 0.0, 40.0, depth, K, T_BASE_CAMERA, target_mask=target[:10])


def test_steep_surfaces_are_clamped_to_max_tilt_and_4_dof_ignores_them():
    steep = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.05, 50.0), K, T_BASE_CAMERA)
    assert math.degrees(math.acos(-steep.approach[2])) == pytest.approx(30.0)
    flat = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.05, 50.0), K, T_BASE_CAMERA, PoseConfig(align_normal=False))
    np.testing.assert_allclose(flat.approach, [0.0, 0.0, -1.0], atol=1e-12)


def test_the_rotation_vector_is_the_rotation_through_rodrigues():
    grasp = grasp_pose([120.0, 70.0], 0.7, 40.0, _plane(0.05, 15.0), K, T_BASE_CAMERA)
    rotvec = np.asarray(grasp.rotvec)
    angle = np.linalg.norm(rotvec)
    k = rotvec / angle
    cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    rodrigues = np.eye(3) + math.sin(angle) * cross + (1 - math.cos(angle)) * cross @ cross  # Eq. 15
    np.testing.assert_allclose(rodrigues, grasp.rotation, atol=1e-9)


def test_bad_centres_and_configs_are_refused():
    depth = _plane(0.05)
    with pytest.raises(InputError, match="outside"):
        grasp_pose([500.0, 80.0], 0.0, 40.0, depth, K, T_BASE_CAMERA)
    hole = depth.copy()
    hole[70:91, 90:111] = 0.0
    with pytest.raises(GeometryError, match="no valid depth"):
        grasp_pose([100.0, 80.0], 0.0, 40.0, hole, K, T_BASE_CAMERA)
    with pytest.raises(ConfigError, match="max_tilt"):
        PoseConfig(max_tilt=2.0)
    with pytest.raises(ConfigError, match="min_width"):
        PoseConfig(min_width=0.2)


def test_without_a_table_the_tcp_is_not_lifted():
    grasp = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.01), K, T_BASE_CAMERA, PoseConfig(table_height=None),
                       fingers=REACH_20MM)
    assert grasp.position[2] == pytest.approx(0.01 - 0.025)
    raised = grasp_pose([100.0, 80.0], 0.0, 40.0, _plane(0.01), K, T_BASE_CAMERA, PoseConfig(table_height=-0.01),
                        fingers=REACH_20MM)
    assert raised.position[2] == pytest.approx(-0.01 + 0.002 + 0.02)


def test_fingers_of_a_context_use_its_cell_and_opening_margin() -> None:
    from ssargsim.planning.context import PlannerContext
    from ssargsim.sim.gripper import calibrate_gripper

    context = PlannerContext(opening_margin=0.01)
    fingers = Fingers.of(context)
    calibration = calibrate_gripper(context.cell)
    assert fingers.opening_margin == 0.01
    for gap in (0.0, 0.04, 0.085):
        assert fingers.reach(gap) == calibration.tip_depth_for_width(gap)
