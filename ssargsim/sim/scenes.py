"""Seeded generation of adjacent and stacked piles, and their exact JSON replay.

Adjacent: every object in a stable resting pose on the table, each within 1 cm of a neighbour,
no two overlapping in the top view. Stacked: a base layer packed like an adjacent scene, the rest
dropped onto it, so that at least 30 % of the objects rest on other objects; with the scenario key
`stacking = "layer"` (the default) half the objects form the base and the others are released
together over it, with `stacking = "heap"` a quarter form the base and the others are dropped one at
a time onto the highest part of the settled pile, so that objects carry others. Resting poses are
drawn by their stable-pose probability (natural piles) unless the scenario sets
`graspable_poses`. Both settle under physics until at rest (a pile that does not is a failed try). A try that fails a check (an object left the workspace, the statistics do
not hold) is repeated with a seed derived from (seed, round, try); it is never silently dropped.
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import cv2
import mujoco
import numpy as np
import trimesh

from ssargsim import seeding
from ssargsim.errors import PhysicsError, SceneGenerationError
from ssargsim.geometry import quat_to_matrix, matrix_to_quat
from ssargsim.sim.cell import Cell, PlacedObject
from ssargsim.sim.config import CellConfig, GenerationConfig
from ssargsim.sim.objects import ObjectAsset, ObjectLibrary
from ssargsim.seeding import Stream
from ssargsim.sim.resting import narrowest_width, sample_resting_rotation
from ssargsim.sim.scenario import Scenario
from ssargsim.sim.settle import Settling, settle


@dataclass(frozen=True)
class SceneObject:
    """One object of a generated scene; `id` is its value in segmentation images."""

    id: int
    name: str
    split: str
    pose: tuple[float, ...]
    """[x, y, z, qw, qx, qy, qz] of the object frame in the base frame (m)."""
    extents: tuple[float, float, float]
    on_table: bool
    resting_on: tuple[str, ...]


@dataclass(frozen=True)
class Scene:
    """A settled pile: enough to rebuild the cell exactly (`build_cell`)."""

    scenario: str
    round: int
    seed: int
    arrangement: str
    objects: tuple[SceneObject, ...]
    tries: int = 1
    extra_objects: tuple[str, ...] = ()
    stats: dict = field(default_factory=dict, compare=False)
    friction_scale: float = 1.0
    """The scenario's factor on every object's material friction; `build_cell` applies it."""
    graspable_poses: bool = False
    """Whether resting poses a top-down grasp fits were preferred (else natural poses)."""
    stacking: str = "layer"
    """How a stacked pile was built (the scenario key); recorded, not needed to replay it."""

    @property
    def digest(self) -> str:
        """A short SHA-256 of the pile: every object's name and settled pose (to 1 nm and 1e-9 of a
        unit quaternion, the grid of `ssargsim.sim.portable`). Runs on the same seed pair only when
        their piles' digests agree (another generator, or a host before the grid, gives others)."""
        pile = [[o.name, [round(v, 9) for v in o.pose]] for o in self.objects]
        return hashlib.sha256(json.dumps(pile).encode()).hexdigest()[:16]

    def to_dict(self) -> dict:
        return {
            "scenario": self.scenario, "round": self.round, "seed": self.seed,
            "arrangement": self.arrangement, "tries": self.tries,
            "extra_objects": list(self.extra_objects), "stats": self.stats,
            "friction_scale": self.friction_scale, "graspable_poses": self.graspable_poses,
            "stacking": self.stacking,
            "objects": [
                {
                    "id": o.id, "name": o.name, "split": o.split, "pose": list(o.pose),
                    "extents": list(o.extents), "on_table": o.on_table, "resting_on": list(o.resting_on),
                }
                for o in self.objects
            ],
        }

    @staticmethod
    def from_dict(d: dict) -> "Scene":
        return Scene(
            scenario=d["scenario"], round=int(d["round"]), seed=int(d["seed"]), arrangement=d["arrangement"],
            tries=int(d.get("tries", 1)), extra_objects=tuple(d.get("extra_objects", ())),
            stats=dict(d.get("stats", {})), friction_scale=float(d.get("friction_scale", 1.0)),
            graspable_poses=bool(d.get("graspable_poses", False)), stacking=str(d.get("stacking", "layer")),
            objects=tuple(
                SceneObject(
                    id=int(o["id"]), name=o["name"], split=o["split"], pose=tuple(float(v) for v in o["pose"]),
                    extents=tuple(float(v) for v in o["extents"]), on_table=bool(o["on_table"]),
                    resting_on=tuple(o["resting_on"]),
                )
                for o in d["objects"]
            ),
        )

    def save(self, path: Path) -> None:
        Path(path).write_text(json.dumps(self.to_dict(), indent=1))

    @staticmethod
    def load(path: Path) -> "Scene":
        return Scene.from_dict(json.loads(Path(path).read_text()))


def scaled_friction(config: CellConfig, friction_scale: float) -> CellConfig:
    """`config` with its object friction scale multiplied by a scenario's `friction_scale`."""
    return replace(config, object_friction_scale=config.object_friction_scale * friction_scale)


def build_cell(scene: Scene, library: ObjectLibrary, config: CellConfig = CellConfig()) -> Cell:
    """The cell with the scene's objects at their recorded poses, at rest, arm at home; object
    friction is scaled by `scene.friction_scale` (times `config.object_friction_scale`)."""
    placed = [
        PlacedObject(library.get(o.name), tuple(o.pose[:3]), tuple(o.pose[3:])) for o in scene.objects
    ]
    cell = Cell(scaled_friction(config, scene.friction_scale), placed)
    # The compiler renormalises body quaternions (a last-bit change); write the recorded poses back
    # into the home keyframe so the replay starts from exactly the recorded state.
    adr = cell.object_qpos_adr[:, None] + np.arange(7)[None, :]
    home = cell.model.key("home").id
    cell.model.key_qpos[home][adr] = np.array([o.pose for o in scene.objects]).reshape(adr.shape)
    cell.reset_home()
    return cell


@functools.lru_cache(maxsize=512)
def _hull_file_vertices(hull_meshes: tuple[Path, ...]) -> np.ndarray:
    points = [np.asarray(trimesh.load(str(h), force="mesh").vertices) for h in hull_meshes]
    return np.concatenate(points, axis=0)


def _hull_vertices(asset: ObjectAsset) -> np.ndarray:
    """All convex-hull vertices of an object, object frame (m)."""
    return _hull_file_vertices(tuple(asset.hull_meshes))


class _TopView:
    """Occupancy and height map of the workspace in the top view (grid cells of `res` metres)."""

    def __init__(self, config: CellConfig, res: float):
        (cx, cy), (hx, hy) = config.workspace_center, config.workspace_half_extents
        self.origin = np.array([cx - hx, cy - hy])
        self.res = res
        self.shape = (int(round(2 * hy / res)), int(round(2 * hx / res)))  # rows = y, cols = x
        self.occupancy = np.zeros(self.shape, dtype=np.uint8)
        self.height = np.zeros(self.shape, dtype=np.float32)

    def footprint(self, points_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mask of the convex footprint of points (relative to their placement point) and its offset."""
        cells = np.round(points_xy / self.res).astype(np.int32)
        lo = cells.min(axis=0)
        size = cells.max(axis=0) - lo + 1
        mask = np.zeros((size[1], size[0]), dtype=np.uint8)
        hull = cv2.convexHull((cells - lo).reshape(-1, 1, 2))
        cv2.fillConvexPoly(mask, hull, 1)
        return mask, lo

    def valid_positions(self, mask: np.ndarray, gap_cells: int, require_contact: bool) -> np.ndarray:
        """Boolean map of anchor cells (footprint top-left) where the footprint fits, near the pile."""
        h, w = mask.shape
        if h >= self.shape[0] or w >= self.shape[1]:
            return np.zeros((0, 0), dtype=bool)
        kernel = mask.astype(np.float32)
        occ = self.occupancy.astype(np.float32)
        overlap = cv2.filter2D(occ, -1, kernel, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT)
        fits = overlap[: self.shape[0] - h + 1, : self.shape[1] - w + 1] < 0.5
        if not require_contact:
            return fits
        near_k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * gap_cells + 1, 2 * gap_cells + 1))
        near = cv2.dilate(self.occupancy, near_k).astype(np.float32)
        touch = cv2.filter2D(near, -1, kernel, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT)
        return fits & (touch[: self.shape[0] - h + 1, : self.shape[1] - w + 1] > 0.5)

    def stamp(self, mask: np.ndarray, anchor: tuple[int, int], top: float) -> None:
        r, c = anchor
        h, w = mask.shape
        region = self.occupancy[r : r + h, c : c + w]
        region |= mask
        heights = self.height[r : r + h, c : c + w]
        np.maximum(heights, np.where(mask > 0, top, 0.0).astype(np.float32), out=heights)

    def max_height(self, mask: np.ndarray, anchor: tuple[int, int]) -> float:
        r, c = anchor
        h, w = mask.shape
        return float(np.max(np.where(mask > 0, self.height[r : r + h, c : c + w], 0.0)))

    def cell_to_xy(self, anchor: tuple[int, int], lo: np.ndarray) -> np.ndarray:
        """World xy of the placement point for a footprint whose top-left cell is `anchor`."""
        r, c = anchor
        return self.origin + (np.array([c, r]) - lo) * self.res

    def world_footprint(self, points: np.ndarray, pad: int = 0) -> np.ndarray:
        """Boolean grid (padded by `pad` cells on every side) of the convex top view of world points (m)."""
        mask = np.zeros((self.shape[0] + 2 * pad, self.shape[1] + 2 * pad), dtype=np.uint8)
        cells = np.round((points[:, :2] - self.origin) / self.res).astype(np.int32) + pad
        cv2.fillConvexPoly(mask, cv2.convexHull(cells.reshape(-1, 1, 2)), 1)
        return mask.astype(bool)


def _world_hulls(cell: Cell) -> list[np.ndarray]:
    """Each object's convex-hull vertices at its current pose, base frame (m)."""
    return [
        _hull_vertices(cell.objects[k].asset) @ cell.data.xmat[body].reshape(3, 3).T + cell.data.xpos[body]
        for k, body in enumerate(cell.object_body_ids)
    ]


@functools.lru_cache(maxsize=512)
def _hull_planes(hull_meshes: tuple[Path, ...]) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], ...]:
    """Each convex piece of an object as half-spaces n . p <= d: (normals [F, 3], offsets [F],
    vertices [V, 3]), object frame (m)."""
    pieces = []
    for h in hull_meshes:
        hull = trimesh.load(str(h), force="mesh").convex_hull
        normals, vertices = np.asarray(hull.face_normals), np.asarray(hull.vertices)
        pieces.append((normals, np.einsum("ij,ij->i", normals, vertices[hull.faces[:, 0]]), vertices))
    return tuple(pieces)


def _settled_view(cell: Cell, res: float, tolerance: float = 1e-4) -> "_TopView":
    """The top view of a settled pile: `height` is the top surface of the objects' collision hulls
    over each grid cell (m above the table), `occupancy` where it is above the table."""
    view = _TopView(cell.config, res)
    for k, body in enumerate(cell.object_body_ids):
        rotation, position = cell.data.xmat[body].reshape(3, 3), cell.data.xpos[body]
        for normals, offsets, vertices in _hull_planes(tuple(cell.objects[k].asset.hull_meshes)):
            n = normals @ rotation.T
            d = offsets + n @ position
            world_xy = (vertices @ rotation.T + position)[:, :2]
            lo = np.maximum(np.floor((world_xy.min(axis=0) - view.origin) / res), 0)
            hi = np.ceil((world_xy.max(axis=0) - view.origin) / res) + 1
            hi = np.minimum(hi, [view.shape[1], view.shape[0]])
            if np.any(hi <= lo):
                continue  # the piece lies outside the workspace
            (c0, r0), (c1, r1) = lo.astype(int), hi.astype(int)
            rows, cols = np.mgrid[r0:r1, c0:c1]
            xy = np.stack([cols, rows], axis=-1) * res + view.origin  # cell (r, c) is centred at origin + (c, r) res
            up, down, side = n[:, 2] > 1e-6, n[:, 2] < -1e-6, np.abs(n[:, 2]) <= 1e-6
            # The piece's top over (x, y) is the lowest of its upward faces' planes, its bottom the
            # highest of its downward ones; (x, y) is over the piece where top >= bottom and every
            # vertical face holds.
            top = np.min((d[up] - xy @ n[up, :2].T) / n[up, 2], axis=-1)
            bottom = np.max((d[down] - xy @ n[down, :2].T) / n[down, 2], axis=-1, initial=-np.inf)
            inside = (top >= bottom - tolerance) & np.all(xy @ n[side, :2].T <= d[side] + tolerance, axis=-1)
            region = view.height[r0:r1, c0:c1]
            np.maximum(region, np.where(inside, top, 0.0).astype(np.float32), out=region)
    view.occupancy = (view.height > 0.005).astype(np.uint8)
    return view


def _oriented(
    asset: ObjectAsset, rng: np.random.Generator, config: GenerationConfig, prefer_graspable: bool
) -> tuple[np.ndarray, np.ndarray]:
    """A resting orientation drawn by its stable-pose probability, with a random yaw; returns
    (rotation, rotated hull vertices).

    With `prefer_graspable`, only resting poses whose top view is narrower than
    `config.top_graspable_width` somewhere are drawn, when the object has any.
    """
    weights = None
    if prefer_graspable:
        verts = _hull_vertices(asset)
        weights = np.array(
            [narrowest_width((verts @ quat_to_matrix(np.asarray(q)).T)[:, :2]) < config.top_graspable_width
             for q, _ in asset.stable_poses],
            dtype=float,
        )
        if not weights.any():
            weights = None
    rotation = sample_resting_rotation(asset.stable_poses, rng, weights)
    return rotation, _hull_vertices(asset) @ rotation.T


def _base_anchor(
    view: "_TopView", mask: np.ndarray, gap_cells: int, first: bool, rng: np.random.Generator, config: GenerationConfig
) -> tuple[int, int] | None:
    """Top-left cell of a footprint on the table, touching the pile, as close to its centre as can be."""
    valid = view.valid_positions(mask, gap_cells, require_contact=not first)
    candidates = np.argwhere(valid) if valid.size else np.zeros((0, 2), dtype=int)
    if len(candidates) == 0:
        return None
    h, w = mask.shape
    centres = candidates + np.array([h / 2.0, w / 2.0])
    target = np.array(view.shape) / 2.0 if first else np.argwhere(view.occupancy > 0).mean(axis=0)
    spread = config.packing_jitter / view.res
    score = np.linalg.norm(centres - target, axis=1) + rng.uniform(0.0, spread, size=len(centres))
    return tuple(int(v) for v in candidates[np.argmin(score)])


def _drop_anchor(
    view: "_TopView", mask: np.ndarray, gap_cells: int, rng: np.random.Generator, min_support: float
) -> tuple[int, int] | None:
    """Top-left cell of a footprint inside the workspace, its centre and most of it over the pile."""
    fits = view.valid_positions(mask, gap_cells, require_contact=False)
    if fits.size == 0:
        return None
    h, w = mask.shape
    over_pile = view.occupancy[h // 2 : h // 2 + fits.shape[0], w // 2 : w // 2 + fits.shape[1]] > 0
    covered = cv2.filter2D(view.occupancy.astype(np.float32), -1, mask.astype(np.float32), anchor=(0, 0),
                           borderType=cv2.BORDER_CONSTANT)[: fits.shape[0], : fits.shape[1]]
    supported = covered >= min_support * float(mask.sum())
    candidates = np.argwhere(over_pile & ~fits & supported)
    if len(candidates) == 0:
        return None
    return tuple(int(v) for v in candidates[rng.integers(len(candidates))])


def _heap_anchor(view: "_TopView", mask: np.ndarray, rng: np.random.Generator, config: GenerationConfig,
                 support: float) -> tuple[int, int] | None:
    """Top-left cell of a footprint on a high, level part of a settled pile: drawn among the
    `heap_top_quantile` best anchors whose footprint lies at least `support` over the pile,
    ranked by the mean height under the footprint less `heap_roughness` times its spread."""
    h, w = mask.shape
    if h >= view.shape[0] or w >= view.shape[1]:
        return None
    kernel = mask.astype(np.float32)
    area = float(mask.sum())
    rows, cols = view.shape[0] - h + 1, view.shape[1] - w + 1

    def under(image: np.ndarray) -> np.ndarray:  # sum of `image` under the footprint at each anchor
        return cv2.filter2D(image, -1, kernel, anchor=(0, 0), borderType=cv2.BORDER_CONSTANT)[:rows, :cols]

    covered = under(view.occupancy.astype(np.float32))
    candidates = np.argwhere(covered >= support * area)
    if len(candidates) == 0:
        return None
    r, c = candidates[:, 0], candidates[:, 1]
    mean = under(view.height)[r, c] / area
    spread = np.sqrt(np.maximum(under(view.height**2)[r, c] / area - mean**2, 0.0))
    score = mean - config.heap_roughness * spread
    best = candidates[score >= np.quantile(score, 1.0 - config.heap_top_quantile)]
    return tuple(int(v) for v in best[rng.integers(len(best))])


def _area_order(assets: Sequence[ObjectAsset], rng: np.random.Generator) -> np.ndarray:
    """Indices of the assets, largest footprint first (a jittered order): the large ones need the
    room, and small objects then fill the gaps or, in a stacked pile, land on them."""
    areas = [float(a.extents[0] * a.extents[1] + a.extents[0] * a.extents[2] + a.extents[1] * a.extents[2]) for a in assets]
    return np.argsort([-area * rng.uniform(0.8, 1.25) for area in areas], kind="stable")


def _layout(
    assets: Sequence[ObjectAsset],
    n_base: int,
    rng: np.random.Generator,
    cell_config: CellConfig,
    config: GenerationConfig,
    prefer_graspable: bool,
) -> list[PlacedObject]:
    """Initial (pre-physics) poses: a packed base layer of `n_base` objects, the rest released
    together over it."""
    view = _TopView(cell_config, config.grid_resolution)
    gap_cells = max(1, int(round(config.adjacent_gap / config.grid_resolution)))
    placed: list[PlacedObject] = []
    for index, asset in enumerate(assets[i] for i in _area_order(assets, rng)):
        for _ in range(config.orientation_tries):
            rotation, verts = _oriented(asset, rng, config, prefer_graspable)
            mask, lo = view.footprint(verts[:, :2])
            anchor = (
                _base_anchor(view, mask, gap_cells, index == 0, rng, config)
                if index < n_base
                else _drop_anchor(view, mask, gap_cells, rng, config.drop_support)
            )
            if anchor is not None:
                break
        else:
            where = "next to" if index < n_base else "on"
            raise SceneGenerationError(
                f"no room for {asset.name} {where} the pile: the workspace cannot hold these objects"
            )
        base_z = 0.0 if index < n_base else view.max_height(mask, anchor) + config.drop_clearance
        xy = view.cell_to_xy(anchor, lo)
        z = base_z - verts[:, 2].min() + 0.001
        view.stamp(mask, anchor, base_z + float(np.ptp(verts[:, 2])))
        placed.append(PlacedObject(asset, (float(xy[0]), float(xy[1]), float(z)), tuple(matrix_to_quat(rotation))))
    return placed


def _drop_point(cell: Cell, asset: ObjectAsset, rng: np.random.Generator, config: GenerationConfig,
                prefer_graspable: bool) -> PlacedObject:
    """`asset` in a resting orientation, released `drop_clearance` above a high, level spot of the
    settled pile in `cell`; an object too long for a level spot goes half over the pile (it will lean)."""
    view = _settled_view(cell, config.grid_resolution)
    for support in (config.heap_support, config.heap_support / 2):
        for _ in range(config.orientation_tries):
            rotation, verts = _oriented(asset, rng, config, prefer_graspable)
            mask, lo = view.footprint(verts[:, :2])
            anchor = _heap_anchor(view, mask, rng, config, support)
            if anchor is not None:
                xy = view.cell_to_xy(anchor, lo)
                z = view.max_height(mask, anchor) + config.drop_clearance - verts[:, 2].min()
                return PlacedObject(asset, (float(xy[0]), float(xy[1]), float(z)), tuple(matrix_to_quat(rotation)))
    raise SceneGenerationError(f"no drop point for {asset.name} over the heap")


def _heap(
    assets: Sequence[ObjectAsset],
    rng: np.random.Generator,
    cell_config: CellConfig,
    config: GenerationConfig,
    prefer_graspable: bool,
) -> tuple[Cell, Settling]:
    """A heap: the largest `heap_base_fraction` of the objects packed on the table and settled, then
    every other object, one at a time, released over a high, level spot of the settled pile and
    settled, the way a person builds a stacked scene: a drop after which the pile does not settle,
    an object leaves the workspace or the new object does not rest on another is undone and drawn
    again, up to `heap_drop_tries` times (the last drop that held is kept if the object never stays
    on the pile).

    SceneGenerationError when the base does not settle, or an object finds no drop that holds."""
    order = _area_order(assets, rng)
    n_base = max(1, int(round(len(assets) * config.heap_base_fraction)))
    cell = Cell(cell_config, _layout([assets[i] for i in order[:n_base]], n_base, rng, cell_config, config,
                                     prefer_graspable))
    settling = settle(cell, config.settle)
    if not settling.settled or _left_workspace(cell):
        raise SceneGenerationError("the heap's base layer did not come to rest in the workspace")
    for asset in (assets[i] for i in order[n_base:]):
        poses = cell.object_poses()
        pile = [PlacedObject(p.asset, tuple(poses[k][:3]), tuple(poses[k][3:])) for k, p in enumerate(cell.objects)]
        held: tuple[Cell, Settling] | None = None
        why = ""
        for _ in range(config.heap_drop_tries):
            dropped = Cell(cell_config, pile + [_drop_point(cell, asset, rng, config, prefer_graspable)])
            drop_settling = settle(dropped, config.heap_settle)
            why = _left_workspace(dropped) or (
                "" if drop_settling.settled else f"an object still moved at {drop_settling.max_speed_m_s:.3f} m/s"
            )
            if why:
                continue
            held = (dropped, drop_settling)
            if contact_graph(dropped)[1][len(pile) + 1]:
                break  # it rests on the pile; else a later drop may stay on it, or it stays beside
        if held is None:
            raise SceneGenerationError(f"no drop of {asset.name} onto the heap held in {config.heap_drop_tries} "
                                       f"tries (last: {why})")
        cell, settling = held
    return cell, settling


def contact_graph(cell: Cell) -> tuple[np.ndarray, dict[int, set[int]], dict[int, set[int]]]:
    """Who touches what: (on_table[N] bool, resting_on {id: ids below}, touching {id: ids})."""
    d = cell.data
    n = len(cell.objects)
    on_table = np.zeros(n + 1, dtype=bool)
    below: dict[int, set[int]] = {k: set() for k in range(1, n + 1)}
    touching: dict[int, set[int]] = {k: set() for k in range(1, n + 1)}
    for contact in d.contact[: d.ncon]:
        a, b = cell.geom_object_id[contact.geom1], cell.geom_object_id[contact.geom2]
        if a and b and a != b:
            touching[a].add(b)
            touching[b].add(a)
            za = d.xipos[cell.object_body_ids[a - 1], 2]
            zb = d.xipos[cell.object_body_ids[b - 1], 2]
            upper, lower = (a, b) if za > zb else (b, a)
            if abs(contact.frame[2]) > 0.3 and contact.pos[2] < d.xipos[cell.object_body_ids[upper - 1], 2]:
                below[upper].add(lower)
        elif a or b:
            other = contact.geom2 if a else contact.geom1
            if other == cell.table_geom_id:
                on_table[a or b] = True
    return on_table[1:], below, touching


def neighbour_distances(cell: Cell, distmax: float = 0.05) -> np.ndarray:
    """For each object, the distance (m) to its nearest other object (hull to hull), capped at distmax."""
    m, d = cell.model, cell.data
    n = len(cell.objects)
    geoms = [np.flatnonzero((cell.geom_object_id == k) & (m.geom_contype > 0)) for k in range(1, n + 1)]
    nearest = np.full(n, distmax)
    fromto = np.zeros(6)
    for i in range(n):
        for j in range(i + 1, n):
            best = distmax
            for gi in geoms[i]:
                for gj in geoms[j]:
                    best = min(best, mujoco.mj_geomDistance(m, d, int(gi), int(gj), distmax, fromto))
            nearest[i] = min(nearest[i], best)
            nearest[j] = min(nearest[j], best)
    return nearest


def _top_view_overlap(cell: Cell, res: float) -> float:
    """Largest pairwise top-view overlap, as a fraction of the smaller of the two footprints."""
    view = _TopView(cell.config, res)
    masks = [view.world_footprint(verts, pad=100) for verts in _world_hulls(cell)]
    worst = 0.0
    for i in range(len(masks)):
        for j in range(i + 1, len(masks)):
            inter = np.count_nonzero(masks[i] & masks[j])
            if inter:
                worst = max(worst, inter / max(1, min(masks[i].sum(), masks[j].sum())))
    return worst


def _left_workspace(cell: Cell) -> str:
    """Which object left the workspace (fell below the table or off its region), or ""."""
    for k, pose in enumerate(cell.object_poses()):
        if pose[2] < -0.02 or not cell.in_workspace(pose[:3], margin=0.0):
            return f"object {cell.objects[k].asset.name} left the workspace"
    return ""


def _check(cell: Cell, arrangement: str, config: GenerationConfig) -> tuple[str | None, dict]:
    """Why a settled try is rejected (None if accepted), and its statistics."""
    left = _left_workspace(cell)
    if left:
        return left, {}
    n = len(cell.objects)
    on_table, below, _ = contact_graph(cell)
    stacked = sum(1 for k in below if below[k])
    carrying = len(set().union(*below.values()))
    stats = {"resting_on_others": stacked, "fraction_on_others": stacked / n, "on_table": int(on_table.sum()),
             "carrying_others": carrying}
    if arrangement == "adjacent":
        nearest = neighbour_distances(cell, distmax=0.05)
        overlap = _top_view_overlap(cell, config.grid_resolution)
        stats |= {"max_neighbour_distance_m": float(nearest.max()) if len(nearest) > 1 else 0.0, "max_overlap": overlap}
        if not on_table.all():
            return "an object is not on the table", stats
        if n > 1 and nearest.max() > config.neighbour_distance:
            return f"an object has no neighbour within {config.neighbour_distance} m", stats
        if overlap > config.overlap_tolerance:
            return "two objects overlap in the top view", stats
    elif stacked / n < config.stacked_fraction:
        return f"only {stacked} of {n} objects rest on others", stats
    return None, stats


def scene_from_cell(cell: Cell, scenario: str, round_index: int, seed: int, arrangement: str, tries: int,
                    extra_objects: tuple[str, ...] = (), stats: dict | None = None, friction_scale: float = 1.0,
                    graspable_poses: bool = False, stacking: str = "layer") -> Scene:
    """Records the current object poses and contacts of a cell as a Scene."""
    poses = cell.object_poses()
    on_table, below, _ = contact_graph(cell)
    names = [p.asset.name for p in cell.objects]
    objects = tuple(
        SceneObject(
            id=k + 1, name=p.asset.name, split=p.asset.split, pose=tuple(float(v) for v in poses[k]),
            extents=tuple(float(v) for v in p.asset.extents), on_table=bool(on_table[k]),
            resting_on=tuple(sorted(names[j - 1] for j in below[k + 1])),
        )
        for k, p in enumerate(cell.objects)
    )
    return Scene(scenario, round_index, seed, arrangement, objects, tries, extra_objects, stats or {}, friction_scale,
                 graspable_poses, stacking)


def generate_scene(
    scenario: Scenario,
    round_index: int,
    library: ObjectLibrary,
    seed: int | None = None,
    cell_config: CellConfig = CellConfig(),
    config: GenerationConfig = GenerationConfig(),
) -> Scene:
    """The settled pile of round `round_index` of a scenario; same inputs -> identical scene.

    Object friction is scaled by `scenario.friction_scale` while the pile settles, as
    `build_cell` does when the scene is replayed."""
    seed = scenario.seed if seed is None else seed
    cell_config = scaled_friction(cell_config, scenario.friction_scale)
    count = scenario.count(round_index)
    pool = list(scenario.objects) if scenario.objects else library.names(scenario.split)
    if count > len(pool):
        raise SceneGenerationError(
            f"scenario {scenario.name!r} asks for {count} objects but only {len(pool)} are available "
            f"({scenario.split or 'listed objects'})"
        )
    reasons = []
    for attempt in range(config.max_tries):
        rng = seeding.rng(Stream.SCENE, seed, round_index, attempt)
        names = [pool[i] for i in rng.choice(len(pool), size=count, replace=False)]
        assets = [library.get(name) for name in names]
        try:
            if scenario.stacking == "heap":
                cell, settling = _heap(assets, rng, cell_config, config, scenario.graspable_poses)
            else:
                n_base = count if scenario.arrangement == "adjacent" else max(1, round(count * config.stacked_base_fraction))
                cell = Cell(cell_config, _layout(assets, n_base, rng, cell_config, config, scenario.graspable_poses))
                settling = settle(cell, config.settle)
        except (SceneGenerationError, PhysicsError) as error:
            reasons.append(str(error))
            continue
        if not settling.settled:
            reasons.append(
                f"the pile did not settle within {config.settle.max_time} s "
                f"(an object still moves at {settling.max_speed_m_s:.3f} m/s)"
            )
            continue
        reason, stats = _check(cell, scenario.arrangement, config)
        if reason is None:
            stats["settle_time_s"] = settling.sim_time_s
            return scene_from_cell(
                cell, scenario.name, round_index, seed, scenario.arrangement, attempt + 1,
                scenario.extra_objects, stats, scenario.friction_scale, scenario.graspable_poses, scenario.stacking,
            )
        reasons.append(reason)
    raise SceneGenerationError(
        f"could not generate round {round_index} of {scenario.name!r} (seed {seed}) in {config.max_tries} "
        f"tries: {'; '.join(reasons[-4:])}. Fewer or smaller objects, or a larger workspace, would fit."
    )
