"""Episode videos and key frames from the third-person overview camera."""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING

import av
import cv2
import mujoco
import numpy as np

from ssargsim.errors import ConfigError
from ssargsim.perception.captions import caption
from ssargsim.sim.cell import Cell
from ssargsim.sim.overview import OverviewRenderer

if TYPE_CHECKING:
    from ssargsim.bench.config import HarnessConfig


_MOTION_AFTER = {"grasp": "lift", "lift": "carry, place, home"}
"""The motion that follows each phase the executor reports (`Executor._emit_phase`)."""


class H264Writer:
    """Writes RGB frames to an H.264 MP4 that browsers play (yuv420p, moov atom first)."""

    def __init__(self, path: Path, width: int, height: int, fps: int, crf: int = 23, preset: str = "veryfast"):
        if width % 2 or height % 2:
            raise ConfigError(f"video size {width}x{height}: H.264 (yuv420p) needs an even width and height")
        self._container = av.open(str(path), mode="w", options={"movflags": "+faststart"})
        self._stream = self._container.add_stream("libx264", rate=Fraction(fps))
        self._stream.width, self._stream.height = width, height
        self._stream.pix_fmt = "yuv420p"
        self._stream.options = {"crf": str(crf), "preset": preset}

    def write(self, rgb: np.ndarray) -> None:
        """Appends one frame (height x width x 3, uint8, RGB)."""
        self._container.mux(self._stream.encode(av.VideoFrame.from_ndarray(rgb, format="rgb24")))

    def close(self) -> None:
        """Flushes the encoder and finishes the file."""
        self._container.mux(self._stream.encode(None))
        self._container.close()


class RoundRecorder:
    """Writes `<name>.mp4` of a round and PNG key frames `<name>_aNN_<phase>.png`."""

    def __init__(self, cell: Cell, out_dir: Path, name: str, config: "HarnessConfig"):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.name = name
        width, height = config.video_size
        self._writer = H264Writer(self.out_dir / f"{name}.mp4", width, height, config.video_fps)
        self._renderer = OverviewRenderer(cell.model, width, height)
        self._period = 1.0 / config.video_fps
        self._next_time = 0.0

    def key_frame(self, data: mujoco.MjData, attempt: int, phase: str) -> None:
        """`<name>_aNN_<phase>.png`, captioned with the round, the attempt and the phase."""
        image = caption(self._renderer.render(data), f"{self.name}  attempt {attempt}: {phase}")
        cv2.imwrite(str(self.out_dir / f"{self.name}_a{attempt:02d}_{phase}.png"), image[..., ::-1])

    def frame_callback(self, attempt: int) -> Callable[..., None]:
        """A callback for the executor: video frames at the video rate, each captioned with the
        round, the attempt and the motion under way; key frames when a phase ends."""
        motion = ["approach, close"]

        def callback(data: mujoco.MjData, phase: str | None = None) -> None:
            if phase in ("grasp", "lift"):
                self.key_frame(data, attempt, phase)
                motion[0] = _MOTION_AFTER[phase]
            if data.time + 1e-9 >= self._next_time:
                self._writer.write(caption(self._renderer.render(data), f"{self.name}  attempt {attempt}: {motion[0]}"))
                self._next_time = data.time + self._period

        return callback

    def close(self) -> None:
        self._writer.close()
        self._renderer.close()
