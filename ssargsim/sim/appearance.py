"""Seeded appearance variation of a built cell, for rendering training and test data.

Nothing in the benchmark calls it: a cell looks the same every time unless a data writer asks.
`apply_appearance` draws, uniformly within the ranges of an `AppearanceConfig`: the cell's light
directions, positions and colours and the headlight; the table's colour, specularity and a
procedural texture (smooth blotches, stripes or checks; of zero contrast, i.e. plain, with
probability 1 - `table_texture_probability`); a colour and texture for every object without a
texture of its own (the procedural shapes, the adversarial meshes); and a small jitter of the
D435i's pose (a shift in metres and a tilt about its optical centre). Intrinsics are unchanged:
`CameraRig.capture` reads `T_base_camera` from the jittered model, so the capture reports the
camera pose that rendered it. Textures need a compile: the draws are written into `cell.spec`
and `cell.model` and `cell.data` are recompiled from it (same ids, same state).
"""

from __future__ import annotations

import colorsys
from dataclasses import dataclass

import cv2
import mujoco
import numpy as np

from ssargsim.errors import ConfigError, InputError
from ssargsim.geometry import axis_angle_to_matrix, matrix_to_quat, quat_to_matrix
from ssargsim.sim.cell import Cell
from ssargsim.sim.robot import CAMERA_NAME, OBJECT_PREFIX

TABLE_MATERIAL = "table"
TABLE_TEXTURE = "appearance_table"
PATTERNS = ("blotches", "stripes", "checks")

Range = tuple[float, float]


@dataclass(frozen=True)
class AppearanceConfig:
    """Ranges of the uniform appearance draws. Colours and light intensities are per channel in
    [0, 1]; lengths metres; angles degrees; texture repeats per metre (`texuniform`)."""

    light_diffuse: Range = (0.1, 0.5)
    light_ambient: Range = (0.0, 0.12)
    light_specular: Range = (0.0, 0.3)
    light_tint: float = 0.15
    """Each channel of a light's colour is scaled by up to 1 +- this (warm or cold light)."""
    light_tilt_deg: float = 35.0
    """A light's direction is turned by up to this from the cell's."""
    light_shift_m: float = 0.4
    """A light's position moves by up to this along each axis."""
    headlight_diffuse: Range = (0.05, 0.4)
    headlight_ambient: Range = (0.1, 0.35)
    table_saturation: Range = (0.0, 0.6)
    table_value: Range = (0.15, 0.95)
    """The table's colour: any hue, at a saturation and value (HSV) in these ranges (greys, wood, paint)."""
    table_specular: Range = (0.0, 0.4)
    table_texture_probability: float = 0.6
    table_texture_repeat: Range = (0.8, 6.0)
    object_rgb: Range = (0.05, 0.95)
    """The colour of an object with no texture of its own."""
    object_texture_probability: float = 0.5
    object_texture_repeat: Range = (5.0, 30.0)
    texture_contrast: Range = (0.2, 0.8)
    """How far a texture's pattern blends from white toward its second colour."""
    texture_size: int = 64
    """Texture images are square, of this many pixels."""
    camera_shift_m: float = 0.005
    """The camera's optical centre moves by up to this along each axis."""
    camera_tilt_deg: float = 1.5
    """The camera turns by up to this about its optical centre (a random axis)."""

    def __post_init__(self) -> None:
        ranges = ("light_diffuse", "light_ambient", "light_specular", "headlight_diffuse", "headlight_ambient",
                  "table_saturation", "table_value", "table_specular", "object_rgb", "texture_contrast")
        for name in ranges:
            low, high = getattr(self, name)
            if not 0.0 <= low <= high <= 1.0:
                raise ConfigError(f"AppearanceConfig.{name} = {(low, high)}; give 0 <= low <= high <= 1.")
        for name in ("table_texture_repeat", "object_texture_repeat"):
            low, high = getattr(self, name)
            if not 0.0 < low <= high:
                raise ConfigError(f"AppearanceConfig.{name} = {(low, high)}; give 0 < low <= high (per metre).")
        for name in ("table_texture_probability", "object_texture_probability", "light_tint"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ConfigError(f"AppearanceConfig.{name} = {getattr(self, name)}; it must be in [0, 1].")
        for name in ("light_tilt_deg", "light_shift_m", "camera_shift_m", "camera_tilt_deg"):
            if not getattr(self, name) >= 0.0:
                raise ConfigError(f"AppearanceConfig.{name} = {getattr(self, name)}; it must be >= 0.")
        if self.texture_size < 8:
            raise ConfigError(f"AppearanceConfig.texture_size = {self.texture_size}; it must be >= 8 pixels.")


def _uniform(rng: np.random.Generator, bounds: Range, size: int | None = None) -> np.ndarray:
    return rng.uniform(bounds[0], bounds[1], size=size)


def _small_rotation(rng: np.random.Generator, max_deg: float) -> np.ndarray:
    """A rotation (3, 3) about a uniformly random axis by an angle uniform in [0, max_deg]."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return axis_angle_to_matrix(axis * np.deg2rad(rng.uniform(0.0, max_deg)))


def pattern(rng: np.random.Generator, size: int) -> np.ndarray:
    """A (size, size) float32 pattern in [0, 1]: smooth blotches, stripes or checks."""
    kind = PATTERNS[rng.integers(len(PATTERNS))]
    if kind == "blotches":
        cells = int(rng.integers(2, 17))
        grid = np.tile(rng.uniform(0.0, 1.0, size=(cells, cells)).astype(np.float32), (3, 3))
        smooth = cv2.resize(grid, (3 * size, 3 * size), interpolation=cv2.INTER_CUBIC)[size : 2 * size, size : 2 * size]
        return np.clip(smooth, 0.0, 1.0)  # interpolated over the tiled grid: seamless when it repeats
    u = np.arange(size, dtype=np.float32) / size
    if kind == "stripes":  # an integer frequency keeps the texture seamless when it repeats
        waves = 0.5 + 0.5 * np.sin(2 * np.pi * int(rng.integers(1, 9)) * u + rng.uniform(0, 2 * np.pi))
        return np.repeat(waves[None, :], size, axis=0).astype(np.float32)
    squares = int(rng.integers(1, 5)) * 2
    checks = (np.floor(u * squares)[None, :] + np.floor(u * squares)[:, None]) % 2
    return checks.astype(np.float32)


def texture_image(rng: np.random.Generator, size: int, contrast: float) -> np.ndarray:
    """(size, size, 3) uint8: white blended toward a random colour by `contrast` times a pattern.
    MuJoCo multiplies it by the material's colour."""
    second = rng.uniform(0.0, 1.0, size=3).astype(np.float32)
    weight = contrast * pattern(rng, size)[..., None]
    return np.round(255 * ((1.0 - weight) + weight * second)).astype(np.uint8)


def _texture(spec: mujoco.MjSpec, name: str, image: np.ndarray, material: mujoco.MjsMaterial, repeat: float) -> None:
    texture = spec.add_texture(name=name, type=mujoco.mjtTexture.mjTEXTURE_2D, width=image.shape[1],
                               height=image.shape[0], nchannel=3)
    texture.data = np.ascontiguousarray(image).tobytes()
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
    material.texuniform = True
    material.texrepeat = [repeat, repeat]


def _draw_texture(rng: np.random.Generator, config: AppearanceConfig, probability: float) -> np.ndarray:
    """A texture image, plain white (no visible texture) with probability 1 - `probability`."""
    contrast = float(_uniform(rng, config.texture_contrast)) if rng.uniform() < probability else 0.0
    return texture_image(rng, config.texture_size, contrast)


def apply_appearance(cell: Cell, rng: np.random.Generator, config: AppearanceConfig = AppearanceConfig()) -> None:
    """Draws the appearance of `cell` from `rng` and recompiles `cell.model` / `cell.data` with it
    (object poses and every other state kept). Once per built cell: InputError on a second call."""
    spec = cell.spec
    if spec.texture(TABLE_TEXTURE) is not None:
        raise InputError("apply_appearance was already applied to this cell; build the cell again to redraw it")
    for light in spec.lights:
        light.dir = _small_rotation(rng, config.light_tilt_deg) @ np.asarray(light.dir, dtype=float)
        light.pos = np.asarray(light.pos, dtype=float) + rng.uniform(-config.light_shift_m, config.light_shift_m, 3)
        tint = 1.0 + rng.uniform(-config.light_tint, config.light_tint, 3)
        light.diffuse = np.clip(_uniform(rng, config.light_diffuse) * tint, 0.0, 1.0)
        light.ambient = np.full(3, _uniform(rng, config.light_ambient))
        light.specular = np.full(3, _uniform(rng, config.light_specular))
    spec.visual.headlight.diffuse = np.full(3, _uniform(rng, config.headlight_diffuse))
    spec.visual.headlight.ambient = np.full(3, _uniform(rng, config.headlight_ambient))

    table = spec.material(TABLE_MATERIAL)
    hue, saturation, value = rng.uniform(), _uniform(rng, config.table_saturation), _uniform(rng, config.table_value)
    table.rgba = [*colorsys.hsv_to_rgb(hue, saturation, value), 1.0]
    table.specular = float(_uniform(rng, config.table_specular))
    _texture(spec, TABLE_TEXTURE, _draw_texture(rng, config, config.table_texture_probability), table,
             float(_uniform(rng, config.table_texture_repeat)))
    for index, placed in enumerate(cell.objects, start=1):
        if placed.asset.texture is not None:
            continue
        material = spec.material(f"{OBJECT_PREFIX}{index}_material")
        material.rgba = [*_uniform(rng, config.object_rgb, 3), 1.0]
        _texture(spec, f"appearance_{OBJECT_PREFIX}{index}", _draw_texture(rng, config, config.object_texture_probability),
                 material, float(_uniform(rng, config.object_texture_repeat)))

    camera = spec.camera(CAMERA_NAME)
    camera.pos = np.asarray(camera.pos, dtype=float) + rng.uniform(-config.camera_shift_m, config.camera_shift_m, 3)
    camera.quat = matrix_to_quat(_small_rotation(rng, config.camera_tilt_deg) @ quat_to_matrix(camera.quat))

    keyframes = cell.model.key_qpos.copy()  # build_cell wrote the recorded poses into the compiled keyframe
    cell.model, cell.data = spec.recompile(cell.model, cell.data)
    cell.model.key_qpos[:] = keyframes
    mujoco.mj_forward(cell.model, cell.data)
