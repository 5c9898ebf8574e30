"""`ssargsim plan`: the SS-ARGNet cascade on a recorded RGB-D frame, e.g. from a real robot.

Inputs: a colour image and its registered depth (16-bit PNG in units of `depth_scale` m, or a
float32 TIFF in m), the intrinsics (a JSON {"K": 3x3} or {"fx", "fy", "cx", "cy"}, a 3x3 .npy or
.txt, or a GraspNet-style .mat with `intrinsic_matrix` and `factor_depth`, which then also sets
the depth scale), and optionally the camera pose in the robot base frame (a JSON {"T": 4x4} or a
4x4 .npy or .txt) and the table's height there. Without a pose, grasps are given in a frame at
the camera whose z points back at the camera (x right, y up in the image: T = diag(1, -1, -1)),
and no table is assumed. Without a workspace mask the network's view is the centred square.
Written to `out`: `grasps.json` (ranked 7-DoF grasps, Eq. 16, metres and radians), `masks.png`
(the image beside its masks) and `grasps.png` (the best grasps drawn as rectangles, best first).
"""

from __future__ import annotations

import json
import time
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np

from ssargsim.datasets.files import write_image
from ssargsim.errors import InputError, MissingDataError
from ssargsim.grasp import Grasp
from ssargsim.perception.grasping.weights import GraspNetwork
from ssargsim.perception.segmentation.drawing import draw_instances, side_by_side
from ssargsim.perception.segmentation.weights import SegmentationNetwork
from ssargsim.perception.structures import GraspRectangles
from ssargsim.planning.config import CascadeConfig
from ssargsim.planning.ssargnet.cascade import Frame, plan_cascade
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.training.segment import read_frame

LOOKING_DOWN = np.diag([1.0, -1.0, -1.0, 1.0])
"""The pose used without --camera-pose: base z back towards the camera, origin at the camera."""


def _matrix(path: Path, shape: tuple[int, int], keys: tuple[str, ...], flag: str) -> np.ndarray:
    if not path.is_file():
        raise MissingDataError(f"{flag} {path}: no such file")
    try:
        if path.suffix == ".json":
            data = json.loads(path.read_text())
            if all(k in data for k in ("fx", "fy", "cx", "cy")) and shape == (3, 3):
                return np.array([[data["fx"], 0.0, data["cx"]], [0.0, data["fy"], data["cy"]], [0.0, 0.0, 1.0]])
            matrix = np.asarray(next(data[k] for k in keys if k in data), dtype=float)
        elif path.suffix == ".npy":
            matrix = np.load(path).astype(float)
        else:
            matrix = np.loadtxt(path, dtype=float)
    except (ValueError, OSError, StopIteration, json.JSONDecodeError, TypeError) as error:
        raise InputError(f"{flag} {path}: cannot read a {shape[0]}x{shape[1]} matrix ({type(error).__name__}); give "
                         f"JSON with {' or '.join(repr(k) for k in keys)}, a .npy or a whitespace .txt") from None
    if matrix.shape != shape or not np.isfinite(matrix).all():
        raise InputError(f"{flag} {path}: expected a finite {shape[0]}x{shape[1]} matrix, got shape {matrix.shape}")
    return matrix


def read_intrinsics(path: Path) -> tuple[np.ndarray, float | None]:
    """K (3x3, px) and, from a GraspNet .mat, the depth scale (m per unit), else None."""
    path = Path(path)
    if path.suffix == ".mat":
        from scipy.io import loadmat

        if not path.is_file():
            raise MissingDataError(f"--intrinsics {path}: no such file")
        meta = loadmat(path)
        if "intrinsic_matrix" not in meta:
            raise InputError(f"--intrinsics {path}: no 'intrinsic_matrix' (a GraspNet meta.mat has one)")
        scale = 1.0 / float(np.asarray(meta["factor_depth"]).ravel()[0]) if "factor_depth" in meta else None
        return np.asarray(meta["intrinsic_matrix"], dtype=float), scale
    return _matrix(path, (3, 3), ("K", "intrinsic_matrix"), "--intrinsics"), None


def read_pose(path: Path) -> np.ndarray:
    """T_base_camera (4x4, m) of a pose file; its rotation must be orthonormal."""
    pose = _matrix(Path(path), (4, 4), ("T", "T_base_camera"), "--camera-pose")
    if not np.allclose(pose[:3, :3] @ pose[:3, :3].T, np.eye(3), atol=1e-4) or not np.allclose(pose[3], [0, 0, 0, 1]):
        raise InputError(f"--camera-pose {path}: not a rigid transform (orthonormal rotation, last row 0 0 0 1)")
    return pose


WORKSPACE_SHARE = 0.5
"""With a workspace mask, a segmented mask is a target when at least this share of its pixels
lies inside the workspace (the rest are the robot, the bin, the floor)."""


def read_workspace_mask(mask_path: Path, shape: tuple[int, int]) -> np.ndarray:
    """The (H, W) bool workspace of an image whose non-zero pixels are the workspace."""
    mask = cv2.imread(str(mask_path), cv2.IMREAD_GRAYSCALE)
    if mask is None or mask.shape != shape:
        raise InputError(f"--workspace-mask {mask_path}: not a {shape[1]} x {shape[0]} image")
    if not mask.any():
        raise InputError(f"--workspace-mask {mask_path} is empty")
    return mask > 0


def in_workspace(masks: np.ndarray, workspace: np.ndarray, share: float = WORKSPACE_SHARE) -> np.ndarray:
    """(N,) bool: which of the (N, H, W) masks have at least `share` of their pixels in `workspace`."""
    area = masks.reshape(len(masks), -1).sum(axis=1)
    inside = (masks & workspace).reshape(len(masks), -1).sum(axis=1)
    return (area > 0) & (inside >= share * area)


def square_around(workspace: np.ndarray, size: int) -> SquareView:
    """The smallest square around the (H, W) bool workspace's pixels, inside the frame, resampled to `size`."""
    shape = workspace.shape
    rows, cols = np.nonzero(workspace)
    side = min(max(rows.max() - rows.min(), cols.max() - cols.min()) + 1, *shape)
    v0 = int(np.clip((rows.min() + rows.max() + 1 - side) // 2, 0, shape[0] - side))
    u0 = int(np.clip((cols.min() + cols.max() + 1 - side) // 2, 0, shape[1] - side))
    return SquareView(u0, v0, int(side), size)


def draw_grasps(rgb: np.ndarray, grasps: list[Grasp], count: int = 5) -> np.ndarray:
    """The image with the first `count` grasps drawn as rectangles (best first: red, then fading)."""
    picture = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    for rank, grasp in reversed(list(enumerate(grasps[:count]))):
        opening = grasp.info["opening_px"]
        rectangle = GraspRectangles(np.array([grasp.info["centre_uv"]]), np.array([grasp.info["angle_image"]]),
                                    np.array([opening]), np.array([opening / 2]))
        colour = (0, 0, 255) if rank == 0 else (0, 160, 255)
        cv2.polylines(picture, [np.round(rectangle.corners()[0]).astype(np.int32)], True, colour, 3 if rank == 0 else 2,
                      cv2.LINE_AA)
        u, v = (int(round(c)) for c in grasp.info["centre_uv"])
        cv2.putText(picture, str(rank + 1), (u + 6, v - 6), cv2.FONT_HERSHEY_SIMPLEX, 0.8, colour, 2, cv2.LINE_AA)
    return cv2.cvtColor(picture, cv2.COLOR_BGR2RGB)


def plan_frame(segmenter: SegmentationNetwork, network: GraspNetwork, rgb_path: Path, depth_path: Path,
               intrinsics: Path, out: Path, camera_pose: Path | None = None, table_height: float | None = None,
               workspace_mask: Path | None = None, depth_scale: float | None = None,
               config: CascadeConfig = CascadeConfig()) -> dict:
    """Plans on one recorded frame and writes grasps.json, masks.png, grasps.png; returns grasps.json.

    With a workspace mask the network's view is the square around it, and only the segmented masks
    mostly inside it (`WORKSPACE_SHARE`) are targets, drawn and counted.
    """
    K, mat_scale = read_intrinsics(Path(intrinsics))
    scale = depth_scale or mat_scale or 0.001
    rgb, depth = read_frame(Path(rgb_path), Path(depth_path), scale)
    T = read_pose(Path(camera_pose)) if camera_pose else LOOKING_DOWN
    if camera_pose is None and table_height is not None:
        raise InputError("--table-height needs --camera-pose: without a pose no base frame is known")
    workspace = read_workspace_mask(Path(workspace_mask), depth.shape) if workspace_mask else None
    view = square_around(workspace, network.size) if workspace is not None else None
    config = replace(config, pose=replace(config.pose, table_height=table_height))
    began = time.perf_counter()
    instances = segmenter.segment(rgb, depth, score_threshold=config.score_threshold)
    segmentation_s = time.perf_counter() - began
    segmented = len(instances)
    if workspace is not None:
        instances = instances[in_workspace(instances.masks.masks, workspace)]
    frame = Frame(rgb, depth, K, T, view=view)
    grasps = plan_cascade(frame, instances.masks.masks, network, config, segmentation_s=segmentation_s)
    record = {
        "rgb": str(rgb_path), "depth": str(depth_path), "depth_scale_m": scale, "K": K.tolist(),
        "T_base_camera": T.tolist(), "frame": "robot base" if camera_pose else "camera, z towards the camera",
        "segmentation": {"model": segmenter.kind, "weights": str(segmenter.path), "instances": len(instances),
                         "outside_workspace": segmented - len(instances)},
        "grasp_network": {"model": network.name, "weights": str(network.path)},
        "verify": config.verify is not None,
        "grasps": [g.to_dict() | {"vector": g.as_vector().tolist(), "centre_uv": g.info["centre_uv"],
                                  "angle_image": g.info["angle_image"], "mask_index": g.info["mask_index"],
                                  "verified": g.info["verified"]}
                   for g in grasps],
        "timing_s": grasps[0].info["timing"] if grasps else {"segmentation": segmentation_s},
    }
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    write_image(out / "masks.png", side_by_side([rgb, draw_instances(rgb, instances.masks.masks)],
                                                [Path(rgb_path).name, f"{len(instances)} masks"]))
    write_image(out / "grasps.png", draw_grasps(rgb, grasps))
    (out / "grasps.json").write_text(json.dumps(record, indent=1))
    return record
