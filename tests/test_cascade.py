"""The cascade on a constructed frame: strategy order, masks, width and timing (no trained weights)."""

from dataclasses import replace

import numpy as np
import pytest
import torch
from torch import nn

from ssargsim.errors import ConfigError, InputError
from ssargsim.perception.grasping import ArgNetConfig, GraspMaps
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.planning.config import CascadeConfig
from ssargsim.planning.pose import Fingers
from ssargsim.planning.ssargnet.cascade import Frame, distinct_masks, frame_view, iter_cascade, plan_cascade
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.planning.ssargnet.view import following_view

K = np.array([[500.0, 0.0, 100.0], [0.0, 500.0, 80.0], [0.0, 0.0, 1.0]])
T_BASE_CAMERA = np.eye(4)
T_BASE_CAMERA[:3, :3] = np.diag([1.0, -1.0, -1.0])
T_BASE_CAMERA[:3, 3] = [0.0, 0.0, 0.5]


class _AreaNet(nn.Module):
    """Quality = the fraction of the input nearer than the background, everywhere (a bigger target
    scores higher); angle 0; width 30 px."""

    def forward(self, images: torch.Tensor) -> GraspMaps:
        area = (images < 0.999).float().mean(dim=(2, 3), keepdim=True)
        quality = area.expand_as(images).contiguous()
        return GraspMaps(quality, torch.ones_like(images), torch.zeros_like(images), torch.full_like(images, 0.2))


def _frame() -> tuple[Frame, np.ndarray]:
    """A table 0.5 m below the camera; a large low box (30 mm) and a small high one (80 mm)."""
    depth = np.full((160, 200), 0.5, np.float32)
    masks = np.zeros((2, 160, 200), bool)
    masks[0, 40:120, 40:80] = True  # low and large
    masks[1, 60:100, 110:140] = True  # high and small
    depth[masks[0]], depth[masks[1]] = 0.47, 0.42
    rgb = np.zeros((160, 200, 3), np.uint8)
    return Frame(rgb, depth, K, T_BASE_CAMERA), masks


def _network() -> GraspNetwork:
    return GraspNetwork(_AreaNet(), ArgNetConfig(), 64, "stereo", 0, 0)


def test_the_strategy_grasps_the_highest_object_first_inside_its_mask():
    frame, masks = _frame()
    grasps = plan_cascade(frame, masks, _network(), CascadeConfig(), fingers=Fingers(lambda gap: 0.02))
    first = grasps[0]
    assert first.info["mask_index"] == 1
    assert first.info["surface_point"][2] == pytest.approx(0.08, abs=1e-6)
    u, v = first.info["centre_uv"]
    assert masks[1][int(round(v)), int(round(u))]
    assert abs(first.rotation[:, 0] @ [1.0, 0.0, 0.0]) == pytest.approx(1.0, abs=1e-6)  # angle 0: along image u
    # 30 px of the 64 px view is 30 * 160 / 64 frame px, at 0.42 m.
    assert first.width == pytest.approx(30 * 160 / 64 * 0.42 / 500.0, rel=1e-6)


def test_a_target_failed_on_twice_goes_last():
    frame, masks = _frame()
    fingers = Fingers(lambda gap: 0.02)
    on_high = np.array(plan_cascade(frame, masks, _network(), CascadeConfig(), fingers)[0].info["surface_point"])
    once = plan_cascade(frame, masks, _network(), CascadeConfig(), fingers, misses=[on_high])
    assert once[0].info["mask_index"] == 1 and once[0].info["failures_near"] == 1  # one failure: still first
    twice = plan_cascade(frame, masks, _network(), CascadeConfig(), fingers, misses=[on_high, on_high])
    assert twice[0].info["mask_index"] == 0 and twice[-1].info["mask_index"] == 1
    beside = on_high + [0.0, 0.0, 0.05]  # 5 cm above it: no object's points within 2 cm
    assert plan_cascade(frame, masks, _network(), CascadeConfig(), fingers, misses=[beside] * 2)[0].info["mask_index"] == 1
    forgetful = CascadeConfig(give_up_after=None)
    assert plan_cascade(frame, masks, _network(), forgetful, fingers, misses=[on_high] * 2)[0].info["mask_index"] == 1
    # without the strategy the larger, lower box leads; failed twice, it goes after the other
    no_cf = CascadeConfig(collision_free=False)
    on_low = np.array(plan_cascade(frame, masks, _network(), no_cf, fingers)[0].info["surface_point"])
    assert plan_cascade(frame, masks, _network(), no_cf, fingers, misses=[on_low] * 2)[0].info["mask_index"] == 1


def test_without_the_strategy_the_global_quality_maximum_goes_first():
    frame, masks = _frame()
    grasps = plan_cascade(frame, masks, _network(), CascadeConfig(collision_free=False))
    assert grasps[0].info["mask_index"] == 0  # the larger, lower box scores higher
    assert [g.quality for g in grasps] == sorted((g.quality for g in grasps), reverse=True)


class _LeftNet(nn.Module):
    """Quality falling from 0.9 at the view's left edge to 0.4 at its right; angle 0; width 30 px."""

    def forward(self, images: torch.Tensor) -> GraspMaps:
        ramp = torch.linspace(0.9, 0.4, images.shape[-1]).expand_as(images).contiguous()
        return GraspMaps(ramp, torch.ones_like(images), torch.zeros_like(images), torch.full_like(images, 0.2))


def test_a_height_band_trades_the_highest_target_for_a_better_grasp_within_it():
    frame, masks = _frame()  # the boxes' tops lie 50 mm apart; the lower one, on the left, scores higher
    network, fingers = GraspNetwork(_LeftNet(), ArgNetConfig(), 64, "stereo", 0, 0), Fingers(lambda gap: 0.02)
    strict = plan_cascade(frame, masks, network, CascadeConfig(), fingers)
    narrow = plan_cascade(frame, masks, network, CascadeConfig(height_band=0.04), fingers)
    assert [g.info["mask_index"] for g in narrow] == [g.info["mask_index"] for g in strict]
    assert strict[0].info["mask_index"] == 1
    wide = plan_cascade(frame, masks, network, CascadeConfig(height_band=0.06), fingers)
    assert wide[0].info["mask_index"] == 0  # one layer: the best grasp of both boxes
    assert [g.quality for g in wide] == sorted((g.quality for g in wide), reverse=True)
    on_low = np.array(wide[0].info["surface_point"])  # failed twice: the low box goes to a layer of its own, last
    given_up = plan_cascade(frame, masks, network, CascadeConfig(height_band=0.06), fingers, misses=[on_low] * 2)
    assert given_up[0].info["mask_index"] == 1 and given_up[-1].info["mask_index"] == 0
    with pytest.raises(ConfigError, match="height_band"):
        CascadeConfig(height_band=-0.01)
    with pytest.raises(ConfigError, match="collision_free"):
        CascadeConfig(height_band=0.02, collision_free=False)
    with pytest.raises(ConfigError, match="support_on_masks"):
        CascadeConfig(support_on_masks=1)


def test_fixed_width_opens_fully_and_timing_adds_up():
    frame, masks = _frame()
    grasps = plan_cascade(frame, masks, _network(), CascadeConfig(fixed_width=True), segmentation_s=0.25)
    assert {g.width for g in grasps} == {0.085}
    timing = grasps[0].info["timing"]
    assert timing["segmentation"] == 0.25
    assert timing["response"] == pytest.approx(sum(v for k, v in timing.items() if k != "response"))


class _Counting(nn.Module):
    """`_AreaNet`, counting its forward passes."""

    def __init__(self) -> None:
        super().__init__()
        self.passes = 0

    def forward(self, images: torch.Tensor) -> GraspMaps:
        self.passes += 1
        return _AreaNet()(images)


def test_the_cascade_runs_the_network_for_a_target_only_when_its_grasps_are_drawn():
    frame, masks = _frame()
    net = _Counting()
    network = GraspNetwork(net, ArgNetConfig(), 64, "stereo", 0, 0)
    config = CascadeConfig(decode=replace(CascadeConfig().decode, max_grasps=1))  # one grasp per target
    lazy = iter_cascade(frame, masks, network, config, segmentation_s=0.25)
    assert net.passes == 0  # nothing before the first draw
    first = next(lazy)
    assert net.passes == 1 and first.info["mask_index"] == 1  # the highest target alone
    second = next(lazy)
    assert net.passes == 2 and second.info["mask_index"] == 0
    assert next(lazy, None) is None
    assert first.info["timing"]["segmentation"] == second.info["timing"]["segmentation"] == 0.25
    assert second.info["timing"]["grasp"] > first.info["timing"]["grasp"]  # the time to each grasp
    everything = plan_cascade(frame, masks, network, config)
    assert [g.info["mask_index"] for g in everything] == [1, 0]
    net.passes = 0
    next(iter_cascade(frame, masks, network, replace(config, collision_free=False)))
    assert net.passes == 2  # the global maximum needs every target's maps
    with pytest.raises(InputError, match="stack"):  # bad masks fail at the call, not at the first draw
        iter_cascade(frame, masks[0], network, config)


def test_tiny_masks_are_dropped_and_bad_masks_refused():
    frame, masks = _frame()
    speck = np.zeros((1, 160, 200), bool)
    speck[0, 5:8, 5:8] = True
    assert plan_cascade(frame, speck, _network(), CascadeConfig()) == []
    with pytest.raises(InputError, match="masks"):
        plan_cascade(frame, masks[:, :10], _network(), CascadeConfig())


def test_without_a_workspace_the_view_is_the_centred_square():
    frame, _ = _frame()
    view = frame_view(frame, 64)
    assert (view.u0, view.v0, view.side, view.size) == (20, 0, 160, 64)


class _NearestNet(nn.Module):
    """Quality = how near the camera a pixel is (the input's -1 is nearest); angle 0; width 30 px."""

    def forward(self, images: torch.Tensor) -> GraspMaps:
        return GraspMaps((1.0 - images) / 2.0, torch.ones_like(images), torch.zeros_like(images),
                         torch.full_like(images, 0.2))


def test_the_grconvnet_rival_grasps_the_whole_scene_top_down_by_quality():
    from ssargsim.planning.grconvnet import GRConvNetPlanner
    from ssargsim.planning.observation import Observation

    frame, masks = _frame()
    depth = frame.depth.copy()
    depth[masks[1]] = 0.40 + 0.0002 * np.arange(masks[1].sum())  # the high box is not flat: one best pixel
    observation = Observation(frame.rgb, depth, K, T_BASE_CAMERA, (0.0, 0.0), (0.1, 0.08))
    planner = GRConvNetPlanner(network=GraspNetwork(_NearestNet(), ArgNetConfig(), 64, "stereo", 0, 0))
    grasps = planner.plan(observation)
    assert grasps and [g.quality for g in grasps] == sorted((g.quality for g in grasps), reverse=True)
    u, v = grasps[0].info["centre_uv"]
    assert masks[1][int(round(v)), int(round(u))]  # the nearest surface: the high box
    for grasp in grasps:
        np.testing.assert_allclose(grasp.approach, [0.0, 0.0, -1.0], atol=1e-9)
    assert "response" in grasps[0].info["timing"] and len(grasps) <= planner.config.max_grasps
    from ssargsim.planning.observation import Feedback

    for attempt in range(2):  # two failures at the best peak: the peaks near it go last
        planner.feedback(Feedback(attempt, grasps[0], success=False))
    again = planner.plan(observation)
    failed = np.asarray(grasps[0].info["surface_point"])
    assert np.linalg.norm(np.asarray(again[0].info["surface_point"]) - failed) >= planner.config.miss_radius


def test_ss_argnet_plans_a_cycle_on_ss_net_masks(tmp_path):
    """SS-Net (tiny, random) segments the observation; the cascade plans on whatever it finds."""
    import torch as _torch

    from segmentation_data import TINY_DETECTOR, TINY_SWIN
    from ssargsim.perception.segmentation import SSNetConfig
    from ssargsim.perception.segmentation.meta_arch import build_ssnet
    from ssargsim.perception.segmentation.weights import network_record
    from ssargsim.planning.observation import Observation
    from ssargsim.planning.registry import planner_factory

    config = SSNetConfig(swin=TINY_SWIN, detector=TINY_DETECTOR)
    _torch.manual_seed(0)
    path = tmp_path / "ssnet.pt"
    _torch.save(network_record(config, 1.0, (200, 160)) | {"model": build_ssnet(config).state_dict(), "step": 0}, path)
    frame, _ = _frame()
    observation = Observation(frame.rgb, frame.depth, K, T_BASE_CAMERA, (0.0, 0.0), (0.1, 0.08))
    planner = planner_factory("ss-argnet")(segmentation_weights=path, network=_network())
    assert planner.segmenter.masks(observation).shape[1:] == frame.depth.shape
    assert planner.weights == {"segmentation": path}  # the grasp network was given, not read from a file
    grasps = list(planner.plan(observation))
    assert all(g.info["timing"]["segmentation"] > 0 for g in grasps)


def test_a_network_trained_on_the_object_view_is_fed_that_view():
    frame, masks = _frame()
    network = GraspNetwork(_AreaNet(), ArgNetConfig(), 64, "stereo", 0, 0, view="object", object_view_m=0.1)
    first = plan_cascade(frame, masks, network, CascadeConfig())[0]
    assert first.info["mask_index"] == 1
    side = round(0.1 * 500.0 / 0.42)  # the object view: 0.1 m at the high box's depth
    assert first.info["opening_px"] == pytest.approx(30 * side / 64)
    assert first.width == pytest.approx(30 * side / 64 * 0.42 / 500.0, rel=1e-6)


class _MaskChannelNet(nn.Module):
    """Quality 1 where the second (mask) channel marks the target, 0 elsewhere; angle 0; width 30 px."""

    def forward(self, images: torch.Tensor) -> GraspMaps:
        assert images.shape[1] == 2
        quality = (images[:, 1:] < 0).float()
        one = torch.ones_like(quality)
        return GraspMaps(quality, one, torch.zeros_like(quality), 0.2 * one)


def test_a_network_that_takes_the_mask_is_fed_each_targets_mask():
    frame, masks = _frame()
    network = GraspNetwork(_MaskChannelNet(), ArgNetConfig(input_channels=2), 64, "stereo", 0, 0)
    grasps = plan_cascade(frame, masks, network, CascadeConfig())
    assert [g.info["mask_index"] for g in grasps][:1] == [1]  # the strategy's order, as with depth alone
    assert len({g.info["mask_index"] for g in grasps}) == 2
    assert all(g.quality > 0.9 for g in grasps)  # each target's mask reached the network (maps are smoothed)


def test_the_planner_remembers_where_its_grasps_failed():
    from ssargsim.planning.observation import Feedback, Observation
    from ssargsim.planning.ssargnet.planner import CascadePlanner

    frame, masks = _frame()

    class _Fixed:
        def masks(self, observation):
            return masks

    observation = Observation(frame.rgb, frame.depth, K, T_BASE_CAMERA, (0.0, 0.0), (0.1, 0.08))
    planner = CascadePlanner(_Fixed(), network=_network())
    first = next(planner.plan(observation))
    assert first.info["mask_index"] == 1
    planner.feedback(Feedback(0, first, success=True))  # a success, or no grasp executed: nothing to remember
    planner.feedback(Feedback(1, None, success=False))
    planner.feedback(Feedback(2, first, success=False))
    assert next(planner.plan(observation)).info["mask_index"] == 1
    planner.feedback(Feedback(3, first, success=False))
    assert next(planner.plan(observation)).info["mask_index"] == 0


def test_mask_index_counts_the_masks_given_not_those_kept() -> None:
    frame, masks = _frame()
    tiny = np.zeros((1, *masks.shape[1:]), bool)
    tiny[0, 5:15, 5:15] = True  # 100 px: below min_mask_pixels, dropped
    grasps = plan_cascade(frame, np.concatenate([tiny, masks]), _network(), CascadeConfig())
    assert grasps and {g.info["mask_index"] for g in grasps} <= {1, 2}
    assert grasps[0].info["mask_index"] == 2  # the high box, third of the masks given


def test_masks_lying_mostly_inside_earlier_ones_are_dropped() -> None:
    masks = np.zeros((5, 20, 40), bool)
    masks[0, 0:10, 0:10] = True  # 100 px
    masks[1, 4:14, 0:10] = True  # 60 of its 100 px inside mask 0: dropped at 0.5
    masks[2, 0:10, 6:16] = True  # 40 inside mask 0: kept
    masks[3, 0:10, 12:22] = True  # 40 inside mask 2, none inside mask 0
    masks[4, 10:20, 30:40] = True  # apart
    assert distinct_masks(masks, np.arange(5), 0.5).tolist() == [0, 2, 3, 4]
    assert distinct_masks(masks, np.arange(5), 0.3).tolist() == [0, 3, 4]  # 2 is 40 % inside 0; only kept masks cover
    assert distinct_masks(masks, np.array([1, 0, 4]), 0.5).tolist() == [1, 4]  # the order decides: now 0 goes
    assert distinct_masks(masks, np.arange(5), 0.5, stride=2).tolist() == [0, 2, 3, 4]


def test_a_duplicate_of_a_better_mask_is_never_a_target_with_mask_overlap() -> None:
    frame, masks = _frame()
    fragment = np.zeros((1, *masks.shape[1:]), bool)
    fragment[0, 56:80, 110:140] = True  # half the high box, and 4 rows of it its mask missed: 83 % inside
    frame.depth[56:60, 110:140] = 0.42
    given = np.concatenate([masks, fragment])
    plain = plan_cascade(frame, given, _network(), CascadeConfig(max_grasps=12))
    distinct = plan_cascade(frame, given, _network(), CascadeConfig(max_grasps=12, mask_overlap=0.5))
    assert 2 in {g.info["mask_index"] for g in plain}
    assert {g.info["mask_index"] for g in distinct} == {0, 1} and distinct[0].info["mask_index"] == 1


def test_a_target_pushed_out_of_the_view_is_followed_only_when_asked() -> None:
    frame, masks = _frame()
    left = Frame(frame.rgb, frame.depth, K, T_BASE_CAMERA, view=SquareView(0, 0, 100, 64))
    high = masks[1:]  # columns 110-139: wholly outside a view of columns 0-99
    assert plan_cascade(left, high, _network(), CascadeConfig()) == []
    grasps = plan_cascade(left, high, _network(), CascadeConfig(follow_target=True))
    assert grasps and 109 <= grasps[0].info["centre_uv"][0] < 140  # on the box (view px are 1.6 frame px)


def test_following_view_keeps_the_side_and_stays_in_the_frame() -> None:
    view = SquareView(0, 0, 100, 64)
    mask = np.zeros((160, 200), bool)
    mask[10:20, 10:20] = True
    assert following_view(view, mask) is view  # inside: unchanged
    mask[:] = False
    mask[60:100, 170:195] = True
    moved = following_view(view, mask)
    assert (moved.side, moved.size) == (100, 64) and (moved.u0, moved.v0) == (100, 30)  # clipped at the right edge


def test_following_view_keeps_a_border_around_the_target() -> None:
    view = SquareView(0, 0, 100, 64)
    mask = np.zeros((160, 200), bool)
    mask[40:60, 85:95] = True  # inside, 5 px from the view's right edge
    assert following_view(view, mask, border=4) is view
    moved = following_view(view, mask, border=6)
    assert (moved.u0, moved.v0, moved.side) == (40, 0, 100)  # centred on columns 85-94, rows clipped at the top


def test_targets_pushed_off_the_workspace_are_not_grasped() -> None:
    frame, masks = _frame()  # the low box's points lie about x = -0.038 m, the high box's about x = +0.021 m
    near = Frame(frame.rgb, frame.depth, K, T_BASE_CAMERA, workspace_center=(-0.04, 0.0),
                 workspace_half_extents=(0.02, 0.05))
    grasps = plan_cascade(near, masks, _network(), CascadeConfig(workspace_margin=0.02))
    assert grasps and {g.info["mask_index"] for g in grasps} == {0}
    wider = plan_cascade(near, masks, _network(), CascadeConfig(workspace_margin=0.05))
    assert wider[0].info["mask_index"] == 1  # the high box back in: the highest first
    with pytest.raises(InputError, match="workspace_margin needs"):
        plan_cascade(frame, masks, _network(), CascadeConfig(workspace_margin=0.05))


def test_cascade_config_margins_are_checked() -> None:
    with pytest.raises(ConfigError, match="follow_margin"):
        CascadeConfig(follow_margin=-0.01)
    with pytest.raises(ConfigError, match="workspace_margin"):
        CascadeConfig(workspace_margin=-0.01)
    with pytest.raises(ConfigError, match="mask_overlap"):
        CascadeConfig(mask_overlap=1.0)



class _TopNet(nn.Module):
    """Quality falling from 0.9 at the view's top row to 0.4 at its bottom; angle 0; width 30 px."""

    def forward(self, images: torch.Tensor) -> GraspMaps:
        ramp = torch.linspace(0.9, 0.4, images.shape[-2])[:, None].expand_as(images).contiguous()
        return GraspMaps(ramp, torch.ones_like(images), torch.zeros_like(images), torch.full_like(images, 0.2))


def test_a_retry_seeks_a_new_grasp_of_the_target_only_when_asked() -> None:
    depth = np.full((160, 200), 0.5, np.float32)
    masks = np.zeros((1, 160, 200), bool)
    masks[0, 40:120, 60:140] = True  # one box top, 80 mm above the table: 67 mm square at 0.42 m
    depth[masks[0]] = 0.42
    frame = Frame(np.zeros((160, 200, 3), np.uint8), depth, K, T_BASE_CAMERA)
    network, fingers = GraspNetwork(_TopNet(), ArgNetConfig(), 64, "stereo", 0, 0), Fingers(lambda gap: 0.02)
    best = np.array(plan_cascade(frame, masks, network, CascadeConfig(), fingers)[0].info["surface_point"])
    # the mask's top row, frame row 40 (view row 16): 40 px above the centre row 80 at 0.42 m, +y in the
    # base frame; at its left end (ties go in raster order)
    assert best[1] == pytest.approx(40 * 0.42 / 500.0, abs=2e-3) and best[0] < -0.02
    again = plan_cascade(frame, masks, network, CascadeConfig(), fingers, misses=[best])
    assert np.allclose(again[0].info["surface_point"], best)  # as the paper: the same grasp again
    retry = CascadeConfig(retry_radius=0.03)
    new = np.array(plan_cascade(frame, masks, network, retry, fingers, misses=[best])[0].info["surface_point"])
    assert np.linalg.norm(new - best) >= 0.03 and new[1] == pytest.approx(best[1])  # the top row, 3 cm on
    assert plan_cascade(frame, masks, network, retry, fingers)[0].info["surface_point"] == list(best)  # no miss yet
    everywhere = [best + [dx, dy, 0.0] for dx in np.linspace(-0.04, 0.04, 5) for dy in np.linspace(-0.08, 0.0, 5)]
    assert np.allclose(plan_cascade(frame, masks, network, retry, fingers, misses=everywhere)[0].info["surface_point"],
                       best)  # no pixel left far from a miss: the best peak again
    with pytest.raises(ConfigError, match="retry_radius"):
        CascadeConfig(retry_radius=0.0)


def test_a_mask_spilling_onto_the_table_keeps_the_grasp_on_the_object_only_when_asked() -> None:
    depth = np.full((160, 200), 0.5, np.float32)  # the table, z = 0
    depth[50:120, 60:140] = 0.42  # a box top 80 mm high
    masks = np.zeros((1, 160, 200), bool)
    masks[0, 30:120, 60:140] = True  # the mask spills 20 rows onto the table above the box
    frame = Frame(np.zeros((160, 200, 3), np.uint8), depth, K, T_BASE_CAMERA)
    network, fingers = GraspNetwork(_TopNet(), ArgNetConfig(), 64, "stereo", 0, 0), Fingers(lambda gap: 0.02)
    paper = plan_cascade(frame, masks, network, CascadeConfig(), fingers)[0].info
    assert paper["surface_point"][2] == pytest.approx(0.0, abs=1e-6)  # the peak of the mask's top rows: table
    above = CascadeConfig(mask_above_table=0.006)
    on_box = plan_cascade(frame, masks, network, above, fingers)[0].info
    assert on_box["surface_point"][2] == pytest.approx(0.08, abs=1e-6)
    assert 50 <= on_box["centre_uv"][1] < 54  # the box's top rows, the best left above the table
    flat = np.zeros_like(masks)
    flat[0, 10:30, 60:140] = True  # a mask on the table alone: the whole mask, as without the option
    assert plan_cascade(frame, flat, network, above, fingers)[0].info["surface_point"][2] == pytest.approx(0.0, abs=1e-6)
    with pytest.raises(ConfigError, match="mask_above_table"):
        CascadeConfig(mask_above_table=-0.01)
