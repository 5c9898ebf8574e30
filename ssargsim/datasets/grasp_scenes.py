"""Grasp samples made in simulation: what the cascade will feed ARG-Net, with antipodal labels.

One sample is one target object in a seeded scene (a single object in a natural resting pose, or
an adjacent or stacked pile, where it is partly occluded): its ground-truth mask, Algorithm 1 on
the noise-free depth (`perfect`) and on the D435i robust depth (`stereo`), both in the 240 x 240
view (the paper's workspace view, or with `view="object"` a metric square around the target), the
view's RGB, and the antipodal grasp rectangles of `ssargsim.datasets.
antipodal` (view pixels). Several targets of one scene give several samples. Everything is
seeded by (seed, scene index): the same arguments give the same samples.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

import cv2
import numpy as np

from ssargsim import seeding
from ssargsim.perception.grasping.antipodal import AntipodalConfig, label_grasps
from ssargsim.datasets.sample import GraspSample
from ssargsim.errors import ConfigError, InputError, SceneGenerationError
from ssargsim.planning.ssargnet.separation import separate_target
from ssargsim.perception.structures import GraspRectangles
from ssargsim.perception.structures.square_view import SquareView
from ssargsim.planning.ssargnet.view import VIEWS, object_view, workspace_view
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig, Capture
from ssargsim.sim.cell import Cell
from ssargsim.sim.config import CellConfig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario
from ssargsim.sim.scenes import Scene, build_cell, generate_scene


@dataclass(frozen=True)
class GraspSceneConfig:
    """How scenes are drawn for grasp data (probabilities of the arrangements, object counts)."""

    single_probability: float = 0.4
    """A lone object in a natural resting pose; otherwise a pile of `pile_counts` objects."""
    stacked_probability: float = 0.5
    """Of the piles, the fraction stacked (the rest adjacent)."""
    pile_counts: tuple[int, ...] = (3, 4, 5, 6, 8)
    targets_per_scene: int = 4
    """Samples taken from one scene at most (its most visible objects)."""
    min_visible_pixels: int = 150
    """A target must show at least this many view pixels."""
    view_size: int = 240
    view: str = "workspace"
    """`workspace`: the paper's view of the whole pile region; `object`: a square of
    `object_view_m` around each target (`ssargsim.planning.ssargnet.view.object_view`)."""
    object_view_m: float = 0.25
    antipodal: AntipodalConfig = field(default_factory=AntipodalConfig)

    def __post_init__(self) -> None:
        if not (0.0 <= self.single_probability <= 1.0 and 0.0 <= self.stacked_probability <= 1.0):
            raise ConfigError(f"GraspSceneConfig probabilities must be in [0, 1], got {self}")
        if not self.pile_counts or min(self.pile_counts) < 2 or self.targets_per_scene < 1 or self.view_size < 16:
            raise ConfigError(f"GraspSceneConfig: pile_counts >= 2, targets_per_scene >= 1, view_size >= 16; got {self}")
        if self.view not in VIEWS or not self.object_view_m > 0:
            raise ConfigError(f"GraspSceneConfig.view = {self.view!r}: use one of {VIEWS}, with object_view_m > 0 m")


@dataclass(frozen=True)
class ViewSample:
    """One target in the network's view. Depth maps float32 m (Algorithm 1 applied), RGB uint8,
    mask bool, rectangles in view pixels; `view` maps them back to the 1280 x 720 frame."""

    name: str
    """The target object's name (train/validation splits are made by object)."""
    object_id: int
    """Its id in the scene's cell (1..N)."""
    scene: int
    arrangement: str
    perfect_depth: np.ndarray
    stereo_depth: np.ndarray
    rgb: np.ndarray
    mask: np.ndarray
    grasps: GraspRectangles
    view: SquareView
    px_per_m: float

    def jacquard(self) -> GraspSample:
        """The sample as a Jacquard image (its depth: the perfect one)."""
        return GraspSample(self.name, self.rgb, self.perfect_depth, self.mask, self.grasps)


@dataclass(frozen=True, eq=False)
class GraspScene:
    """A seeded grasp-data scene: the settled cell, its capture and the network's view of it."""

    generated: Scene
    cell: Cell
    capture: Capture
    view: SquareView


def grasp_scene(
    library: ObjectLibrary, names: Sequence[str], scene: int, seed: int,
    config: GraspSceneConfig = GraspSceneConfig(), cell_config: CellConfig = CellConfig(),
) -> GraspScene | None:
    """Scene `scene` drawn from the objects `names`; None when the pile generator cannot build it."""
    if not names:
        raise InputError("no objects to draw scenes from")
    rng = seeding.rng(Stream.GRASP_DATA, seed, scene)
    single = rng.uniform() < config.single_probability or len(names) < 2
    count = 1 if single else int(min(len(names), rng.choice(config.pile_counts)))
    arrangement = "adjacent" if single or rng.uniform() >= config.stacked_probability else "stacked"
    scenario = Scenario(
        name=f"grasp-data-{scene}", source="ssargsim.datasets.grasp_scenes", arrangement=arrangement,
        counts=(count,), rounds=1, seed=int(rng.integers(2**31)), objects=tuple(names),
    )
    try:
        generated = generate_scene(scenario, 0, library, cell_config=cell_config)
    except SceneGenerationError:
        return None
    cell = build_cell(generated, library, cell_config)
    rig = CameraRig(cell.model, cell.camera_id, cell_config.camera, cell.geom_object_id)
    try:
        capture = rig.capture(cell.data, seeding.rng(Stream.CAPTURE, seed, scene))
    finally:
        rig.close()
    h, w = capture.depth.shape
    view = workspace_view(capture.K, capture.T_base_camera, (w, h), cell_config.workspace_center,
                          cell_config.workspace_half_extents, size=config.view_size)
    return GraspScene(generated, cell, capture, view)


def scene_samples(
    library: ObjectLibrary, names: Sequence[str], scene: int, seed: int,
    config: GraspSceneConfig = GraspSceneConfig(), cell_config: CellConfig = CellConfig(),
    built: GraspScene | None = None,
) -> Iterator[ViewSample]:
    """The samples of scene `scene` drawn from the objects `names` (the training pool, or a test
    split); `built` reuses that scene already built by `grasp_scene`. A scene the pile generator
    cannot build is skipped (yields nothing)."""
    built = built or grasp_scene(library, names, scene, seed, config, cell_config)
    if built is None:
        return
    generated, capture, view = built.generated, built.capture, built.view
    arrangement = generated.arrangement
    ids, counts = np.unique(capture.segmentation[capture.segmentation > 0], return_counts=True)
    order = ids[np.argsort(-counts, kind="stable")][: config.targets_per_scene]
    for object_id in order:
        mask = capture.segmentation == object_id
        if view.crop(mask).sum() < config.min_visible_pixels:  # visible enough in the paper's view
            continue
        target_view = view if config.view == "workspace" else object_view(
            mask, capture.depth_true, capture.K, config.object_view_m, config.view_size)
        mask_view = target_view.crop(mask)
        scene_view = target_view.crop(capture.depth_true, cv2.INTER_NEAREST_EXACT)
        rgb = target_view.crop(capture.rgb)
        perfect = target_view.crop(separate_target(mask, capture.depth_true))
        stereo_mask = mask & (capture.depth > 0)
        stereo = target_view.crop(separate_target(stereo_mask, capture.depth)) if stereo_mask.any() else perfect
        px_per_m = float(capture.K[0, 0] / np.median(capture.depth_true[mask]) / target_view.scale)
        grasps = label_grasps(mask_view, scene_view, px_per_m, config.antipodal)
        yield ViewSample(
            name=generated.objects[int(object_id) - 1].name, object_id=int(object_id), scene=scene, arrangement=arrangement,
            perfect_depth=perfect, stereo_depth=stereo, rgb=rgb, mask=mask_view, grasps=grasps, view=target_view,
            px_per_m=px_per_m,
        )
