"""Third-person pictures of the cell from its overview camera (for videos, key frames, sheets)."""

from __future__ import annotations

import mujoco
import numpy as np

from ssargsim.sim.gl import renderer
from ssargsim.sim.robot import OVERVIEW_CAMERA


class OverviewRenderer:
    """Renders the cell from the overview camera (RGB, uint8).

    Shadows triple the cost of a frame on a CPU renderer, so videos go without them.
    """

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480, shadows: bool = False):
        self.shadows = shadows
        self._renderer = renderer(model, width, height)
        self._camera = model.camera(OVERVIEW_CAMERA).id

    def render(self, data: mujoco.MjData, focus: np.ndarray | None = None, distance: float = 0.45) -> np.ndarray:
        """The overview camera's picture, or with `focus` (base frame, m) a close-up looking at that
        point from `distance` m, from the front left and 35 degrees above."""
        if focus is None:
            self._renderer.update_scene(data, camera=self._camera)
        else:
            camera = mujoco.MjvCamera()
            camera.type = mujoco.mjtCamera.mjCAMERA_FREE
            camera.lookat[:] = focus
            camera.distance, camera.azimuth, camera.elevation = distance, 135.0, -35.0
            self._renderer.update_scene(data, camera=camera)
        self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = self.shadows
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()
