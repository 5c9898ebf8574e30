"""The fixed eye-to-hand RealSense D435i: intrinsics, extrinsics and RGB-D-segmentation capture.

Camera frame: OpenCV convention (x right, y down, z forward along the view), metres.
`T_base_camera` maps camera-frame points to the robot base frame: p_base = T @ [p_cam, 1].
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import mujoco
import numpy as np

from ssargsim.errors import InputError
from ssargsim.sim.config import CameraConfig
from ssargsim.sim.gl import gl_context
from ssargsim.sim.depth import capture_robust_depth

# MuJoCo cameras look along -z with +y up; OpenCV looks along +z with +y down.
_MUJOCO_TO_OPENCV = np.diag([1.0, -1.0, -1.0])


def camera_frame_mujoco(position: np.ndarray, target: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) whose columns are the MuJoCo camera axes in the base frame."""
    forward = target - position
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, up)
    if np.linalg.norm(right) < 1e-9:
        raise InputError("camera up_hint is parallel to the viewing direction; choose another up_hint")
    right /= np.linalg.norm(right)
    true_up = np.cross(right, forward)
    return np.stack([right, true_up, -forward], axis=1)


def intrinsic_matrix(config: CameraConfig) -> np.ndarray:
    """K (3, 3) in pixels."""
    return np.array([[config.fx, 0.0, config.cx], [0.0, config.fy, config.cy], [0.0, 0.0, 1.0]])


def camera_pose(model: mujoco.MjModel, data: mujoco.MjData, camera_id: int) -> np.ndarray:
    """T_base_camera (4, 4): the OpenCV camera frame expressed in the base frame."""
    transform = np.eye(4)
    transform[:3, :3] = data.cam_xmat[camera_id].reshape(3, 3) @ _MUJOCO_TO_OPENCV
    transform[:3, 3] = data.cam_xpos[camera_id]
    return transform


@dataclass(frozen=True)
class Capture:
    """One camera capture. Images are (H, W[, 3]) in the colour camera's pixel grid."""

    rgb: np.ndarray
    """uint8 (H, W, 3)."""
    depth: np.ndarray
    """Robust depth of Eq. 1, float32 metres (z along the optical axis), 0 = invalid."""
    depth_true: np.ndarray
    """Noise-free rendered depth, float32 metres (ground truth, never given to planners)."""
    segmentation: np.ndarray
    """int32 object ids (1..N), 0 for background, table, bin and robot."""
    K: np.ndarray
    T_base_camera: np.ndarray


def linearize_depth(buffer: np.ndarray, znear: float, zfar: float) -> np.ndarray:
    """OpenGL reverse-Z depth-buffer values -> metric z-depth (float64, metres)."""
    zf, zn = np.float32(zfar), np.float32(znear)
    c_coef = np.float32(-0.5) * (-(zf + zn) / (zf - zn)) - np.float32(0.5)
    d_coef = np.float32(-0.5) * (-(np.float32(2) * zf * zn) / (zf - zn))
    return d_coef / (buffer.astype(np.float64) + c_coef)


class CameraRig:
    """Renders the D435i view of a cell in two GL passes: colour + depth, then segmentation.

    One instance per model: it owns an offscreen GL context (EGL when MUJOCO_GL=egl).
    """

    def __init__(self, model: mujoco.MjModel, camera_id: int, config: CameraConfig, geom_object_id: np.ndarray):
        self.model = model
        self.camera_id = camera_id
        self.config = config
        self.K = intrinsic_matrix(config)
        self._geom_object_id = geom_object_id
        width, height = config.width, config.height
        self._gl = gl_context(width, height)
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self._context.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._scene = mujoco.MjvScene(model, maxgeom=10000)
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._option = mujoco.MjvOption()
        self._option.geomgroup[:] = [1, 1, 1, 0, 0, 0]  # hide collision hulls; sites are never drawn
        self._option.sitegroup[:] = 0
        extent = model.stat.extent
        self._znear, self._zfar = model.vis.map.znear * extent, model.vis.map.zfar * extent

    def close(self) -> None:
        """Frees the GL context."""
        self._context.free()
        self._gl.free()

    def _render(self, data: mujoco.MjData, segmentation: bool) -> None:
        self._gl.make_current()
        mujoco.mjv_updateScene(
            self.model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL.value, self._scene
        )
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False  # shadows triple the cost on CPU GL
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = False
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segmentation
        self._scene.flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segmentation
        mujoco.mjr_render(self._rect, self._scene, self._context)

    def render_rgbd(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Colour uint8 (H, W, 3) and noise-free z-depth float32 metres (0 outside 0.2–10 m)."""
        self._render(data, segmentation=False)
        rgb = np.empty((self.config.height, self.config.width, 3), dtype=np.uint8)
        buffer = np.empty((self.config.height, self.config.width), dtype=np.float32)
        mujoco.mjr_readPixels(rgb, buffer, self._rect, self._context)
        depth = np.flipud(linearize_depth(buffer, self._znear, self._zfar)).astype(np.float32)
        noise = self.config.noise
        depth[(depth < noise.min_range_m) | (depth > noise.max_range_m)] = 0.0
        return np.ascontiguousarray(np.flipud(rgb)), np.ascontiguousarray(depth)

    def render_segmentation(self, data: mujoco.MjData) -> np.ndarray:
        """Ground-truth instance ids (int32): object k -> k, everything else 0."""
        self._render(data, segmentation=True)
        ids = np.empty((self.config.height, self.config.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(ids, None, self._rect, self._context)
        segid = ids[..., 0].astype(np.int64) + (ids[..., 1].astype(np.int64) << 8) + (ids[..., 2].astype(np.int64) << 16)
        lookup = np.zeros(self._scene.ngeom + 1, dtype=np.int32)  # segid 0 = background
        for geom in self._scene.geoms[: self._scene.ngeom]:
            if geom.segid >= 0 and geom.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                lookup[geom.segid + 1] = self._geom_object_id[geom.objid]
        return np.ascontiguousarray(np.flipud(lookup[segid]))

    def capture(self, data: mujoco.MjData, rng: np.random.Generator) -> Capture:
        """RGB, robust depth (Eq. 1 over `depth_frames` seeded noise draws) and segmentation."""
        return self.capture_timed(data, rng)[0]

    def capture_timed(self, data: mujoco.MjData, rng: np.random.Generator) -> tuple[Capture, float]:
        """The capture and the wall time (s) of its sensor part, the RGB-D render and Eq. 1.

        That part is what a D435i delivers; the ground-truth segmentation rendered after it is the
        simulator's own record (no camera gives it), so its time is left out.
        """
        start = time.perf_counter()
        rgb, depth_true = self.render_rgbd(data)
        depth = capture_robust_depth(
            depth_true, self.config.fx, self.config.depth_frames, self.config.noise, rng, kernel=self.config.median_kernel
        )
        sensor_time = time.perf_counter() - start
        capture = Capture(
            rgb=rgb,
            depth=depth,
            depth_true=depth_true,
            segmentation=self.render_segmentation(data),
            K=self.K.copy(),
            T_base_camera=camera_pose(self.model, data, self.camera_id),
        )
        return capture, sensor_time
