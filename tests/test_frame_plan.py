"""`ssargsim plan`'s frame files and the cascade on a recorded frame (stub networks, no weights)."""

import json

import cv2
import numpy as np
import pytest

from ssargsim.bench.frame_plan import (
    LOOKING_DOWN, in_workspace, plan_frame, read_intrinsics, read_pose, read_workspace_mask, square_around,
)
from ssargsim.errors import InputError, MissingDataError
from ssargsim.perception.grasping import ArgNetConfig
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.perception.structures import BitMasks, Boxes, Instances
from ssargsim.planning.config import CascadeConfig, VerifyConfig
from test_cascade import _NearestNet


class _BoxSegmenter:
    """One mask: the pixels nearer than 0.45 m."""

    kind, path = "ssnet", None

    def segment(self, rgb, depth, score_threshold=0.5):
        mask = (depth > 0) & (depth < 0.45)
        v, u = np.nonzero(mask)
        return Instances(BitMasks(mask[None]), Boxes(np.array([[u.min(), v.min(), u.max() + 1, v.max() + 1]], float)),
                         np.array([0.9]))


def _files(tmp_path):
    depth_mm = np.full((120, 160), 500, np.uint16)
    depth_mm[40:80, 60:100] = 420
    rgb = np.zeros((120, 160, 3), np.uint8)
    cv2.imwrite(str(tmp_path / "depth.png"), depth_mm)
    cv2.imwrite(str(tmp_path / "rgb.png"), rgb)
    (tmp_path / "K.json").write_text(json.dumps({"fx": 400.0, "fy": 400.0, "cx": 80.0, "cy": 60.0}))
    return tmp_path / "rgb.png", tmp_path / "depth.png", tmp_path / "K.json"


def test_a_recorded_frame_gives_ranked_grasps_and_pictures(tmp_path):
    rgb, depth, intrinsics = _files(tmp_path)
    network = GraspNetwork(_NearestNet(), ArgNetConfig(), 64, "stereo", 0, 0)
    record = plan_frame(_BoxSegmenter(), network, rgb, depth, intrinsics, tmp_path / "out")
    assert record["frame"].startswith("camera") and record["T_base_camera"] == LOOKING_DOWN.tolist()
    best = record["grasps"][0]
    u, v = best["centre_uv"]
    assert 60 <= u < 100 and 40 <= v < 80  # on the box
    # Without a pose the frame's z points back at the camera: the box top is 0.42 m away, at z = -0.42.
    assert best["position"][2] == pytest.approx(-0.42 - 0.025, abs=1e-6)
    assert (tmp_path / "out" / "grasps.png").is_file() and (tmp_path / "out" / "masks.png").is_file()
    assert json.loads((tmp_path / "out" / "grasps.json").read_text())["grasps"][0] == best
    assert not best["verified"] and not record["verify"]


def test_a_recorded_frame_with_the_check_gives_verified_grasps(tmp_path):
    rgb, depth, intrinsics = _files(tmp_path)
    network = GraspNetwork(_NearestNet(), ArgNetConfig(), 64, "stereo", 0, 0)
    record = plan_frame(_BoxSegmenter(), network, rgb, depth, intrinsics, tmp_path / "out",
                        config=CascadeConfig(verify=VerifyConfig()))
    assert record["verify"] and record["grasps"][0]["verified"]
    u, v = record["grasps"][0]["centre_uv"]
    assert 60 <= u < 100 and 40 <= v < 80


class _TwoBoxSegmenter:
    """The box, and a second mask off the workspace (like the robot's base on a real frame)."""

    kind, path = "ssnet", None

    def segment(self, rgb, depth, score_threshold=0.5):
        box = (depth > 0) & (depth < 0.45)
        base = np.zeros_like(box)
        base[0:20, 130:160] = True
        return Instances(BitMasks(np.stack([base, box])),
                         Boxes(np.array([[130, 0, 160, 20], [60, 40, 100, 80]], float)), np.array([0.95, 0.9]))


def test_only_masks_mostly_inside_the_workspace_are_targets(tmp_path):
    rgb, depth, intrinsics = _files(tmp_path)
    workspace = np.zeros((120, 160), np.uint8)
    workspace[20:110, 20:120] = 255
    cv2.imwrite(str(tmp_path / "workspace.png"), workspace)
    network = GraspNetwork(_NearestNet(), ArgNetConfig(), 64, "stereo", 0, 0)
    record = plan_frame(_TwoBoxSegmenter(), network, rgb, depth, intrinsics, tmp_path / "out",
                        workspace_mask=tmp_path / "workspace.png")
    assert record["segmentation"]["instances"] == 1 and record["segmentation"]["outside_workspace"] == 1
    assert {g["mask_index"] for g in record["grasps"]} == {0}
    u, v = record["grasps"][0]["centre_uv"]
    assert 60 <= u < 100 and 40 <= v < 80


def test_the_workspace_share_of_a_mask_decides():
    workspace = np.zeros((10, 10), bool)
    workspace[:, :5] = True
    masks = np.zeros((4, 10, 10), bool)
    masks[0, 0, 0:4] = True   # all inside
    masks[1, 0, 3:7] = True   # half inside: kept (at least half)
    masks[2, 0, 4:10] = True  # one sixth inside
    assert in_workspace(masks, workspace).tolist() == [True, True, False, False]  # an empty mask is no target


def test_frame_files_are_checked(tmp_path):
    (tmp_path / "K.txt").write_text("1 0 0\n0 1 0\n")
    with pytest.raises(InputError, match="3x3"):
        read_intrinsics(tmp_path / "K.txt")
    with pytest.raises(MissingDataError, match="no such file"):
        read_intrinsics(tmp_path / "nowhere.json")
    (tmp_path / "T.json").write_text(json.dumps({"T": (2 * np.eye(4)).tolist()}))
    with pytest.raises(InputError, match="rigid"):
        read_pose(tmp_path / "T.json")
    mask = np.zeros((120, 160), np.uint8)
    mask[10:30, 40:100] = 255
    cv2.imwrite(str(tmp_path / "mask.png"), mask)
    view = square_around(read_workspace_mask(tmp_path / "mask.png", (120, 160)), 64)
    assert (view.u0, view.v0, view.side) == (40, 0, 60)
    rgb, depth, intrinsics = _files(tmp_path)
    network = GraspNetwork(_NearestNet(), ArgNetConfig(), 64, "stereo", 0, 0)
    with pytest.raises(InputError, match="needs --camera-pose"):
        plan_frame(_BoxSegmenter(), network, rgb, depth, intrinsics, tmp_path / "out", table_height=0.0)
    assert not (tmp_path / "out").exists()
