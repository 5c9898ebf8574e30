"""A simulated instance segmentation data set in COCO format: `ssargsim data segmentation`.

The simulator is the annotator. Each scene is a seeded adjacent or stacked pile of 1-15 objects
(`generate_scene`), built, given a seeded appearance (`ssargsim.sim.appearance`: lights, table
colour and texture, colours and textures of untextured objects, a jitter of the camera pose) and
captured by the D435i (`CameraRig`): one full 1280 x 720 frame, its robust depth (the depth
noise of Eq. 1) and the visible part of every object as a COCO annotation (`ssargsim.datasets.coco`).

Objects:
  pool         the training pool of the grasp data (`training_pool`: the similar split, the YCB
               candidates in neither split, procedural shapes); parts by scene: every
               `validation_period`-th scene is in `val/`, the others in `train/` (a scene is drawn
               from its own seed, so the parts share objects, never scenes);
  similar, unknown, adversarial
               that split only, all in `test/` (never for training).
Arrangement: adjacent, stacked (2-15 objects), heaped (stacked piles built as heaps, the
scenario key `stacking = "heap"`: more objects on others), or mixed (`stacked_probability` of the
piles stacked, as layers). With the same seed, a heaped set has the stacked set's object count in
every scene (the objects are drawn anew by each try of the pile generator). `scenes.jsonl` logs every finished scene with its annotations (flushed and fsynced): a
run resumes after the last logged scene, and a scene cut by a kill is redone (it is
deterministic). The COCO files `annotations/<part>.json` are written from the log at the end of
every run; `dataset.json` records the objects, seed, config, commit and package versions. Besides
COCO's fields an image record holds `scene`, `arrangement`, `split` (the object set), `part`,
`objects` (names by object id), `K` (pixels), `T_base_camera` (the jittered camera, metres, base
frame) and `pile` (the settled `Scene`, whose geometry `build_cell` rebuilds exactly).
"""

from __future__ import annotations

import itertools
import json
import os
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

from tqdm import tqdm

from ssargsim import seeding
from ssargsim.datasets.coco import annotations_path, instance_annotations, write_coco, write_frame
from ssargsim.datasets.pool import load_objects, training_pool
from ssargsim.errors import ConfigError, InputError, SceneGenerationError, SsargsimError
from ssargsim.parallel import check_executor, ordered_map
from ssargsim.provenance import git_commit, package_versions
from ssargsim.seeding import Stream
from ssargsim.sim.appearance import AppearanceConfig, apply_appearance
from ssargsim.sim.camera import CameraRig, Capture
from ssargsim.sim.config import CellConfig, GenerationConfig
from ssargsim.sim.meshes import atomic_write
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario
from ssargsim.sim.scenes import Scene, build_cell, generate_scene

OBJECT_SETS = ("pool", "similar", "unknown", "adversarial")
ARRANGEMENTS = ("adjacent", "stacked", "heaped", "mixed")


@dataclass(frozen=True)
class SegmentationDataConfig:
    """How segmentation scenes are drawn and annotated (object counts, pixels)."""

    min_objects: int = 1
    max_objects: int = 15
    """Object counts are uniform in [min_objects, max_objects] (a stacked pile has at least 2)."""
    stacked_probability: float = 0.5
    """Of a mixed data set's scenes, the fraction stacked (the rest adjacent)."""
    validation_period: int = 10
    """Pool: scene k is a validation scene when k % validation_period == validation_period - 1."""
    min_visible_pixels: int = 30
    """An object showing fewer pixels is not annotated (a sliver behind another object)."""
    appearance: AppearanceConfig = field(default_factory=AppearanceConfig)
    generation: GenerationConfig = field(default_factory=GenerationConfig)

    def __post_init__(self) -> None:
        if not 1 <= self.min_objects <= self.max_objects:
            raise ConfigError(f"SegmentationDataConfig: need 1 <= min_objects <= max_objects; got "
                              f"{self.min_objects}, {self.max_objects}")
        if not 0.0 <= self.stacked_probability <= 1.0:
            raise ConfigError(f"SegmentationDataConfig.stacked_probability = {self.stacked_probability}; it must be in [0, 1]")
        if self.validation_period < 2 or self.min_visible_pixels < 1:
            raise ConfigError(f"SegmentationDataConfig: validation_period >= 2 and min_visible_pixels >= 1; got "
                              f"{self.validation_period}, {self.min_visible_pixels}")


@dataclass(frozen=True)
class SegmentationDataRun:
    """What a call of `write_segmentation_dataset` did: the data card and this call's own work."""

    card: dict
    new_scenes: int
    seconds: float


def segmentation_scene(
    library: ObjectLibrary, names: Sequence[str], arrangement: str, scene: int, seed: int,
    config: SegmentationDataConfig = SegmentationDataConfig(), cell_config: CellConfig = CellConfig(),
) -> tuple[Scene, Capture]:
    """Scene `scene` of a data set: the settled pile drawn from `names` (arrangement adjacent,
    stacked, heaped or mixed), with its seeded appearance, and its capture. SceneGenerationError
    when the pile generator cannot build it."""
    if arrangement not in ARRANGEMENTS:
        raise ConfigError(f"--arrangement {arrangement!r}: use one of {ARRANGEMENTS}")
    if not names:
        raise InputError("no objects to draw scenes from")
    rng = seeding.rng(Stream.SEGMENTATION_DATA, seed, scene, 0)
    stacked = arrangement in ("stacked", "heaped") or (
        arrangement == "mixed" and rng.uniform() < config.stacked_probability
    )
    low, high = max(config.min_objects, 2 if stacked else 1), min(config.max_objects, len(names))
    count = int(rng.integers(low, high + 1)) if low <= high else high
    stacked = stacked and count >= 2
    scenario = Scenario(
        name=f"segmentation-data-{scene}", source="ssargsim.datasets.segmentation_dataset",
        arrangement="stacked" if stacked else "adjacent", counts=(count,), rounds=1,
        seed=int(rng.integers(2**31)), objects=tuple(names),
        stacking="heap" if stacked and arrangement == "heaped" else "layer",
    )
    generated = generate_scene(scenario, 0, library, cell_config=cell_config, config=config.generation)
    cell = build_cell(generated, library, cell_config)
    apply_appearance(cell, seeding.rng(Stream.SEGMENTATION_DATA, seed, scene, 1), config.appearance)
    rig = CameraRig(cell.model, cell.camera_id, cell_config.camera, cell.geom_object_id)
    try:
        capture = rig.capture(cell.data, seeding.rng(Stream.SEGMENTATION_DATA, seed, scene, 2))
    finally:
        rig.close()
    return generated, capture


def object_sets(library: ObjectLibrary, objects: str, procedural: list[str]) -> dict[str, list[str]]:
    """The object names each part is drawn from: pool -> train and val (the same pool), a split ->
    test."""
    if objects not in OBJECT_SETS:
        raise ConfigError(f"--objects {objects!r}: use one of {OBJECT_SETS}")
    if objects == "pool":
        pool = training_pool(library, procedural)
        return {"train": pool, "val": pool}
    return {"test": library.names(objects)}


def _read_log(path: Path) -> list[dict]:
    """The logged scenes; a last line cut by a kill is dropped from the file (its scene is redone)."""
    if not path.exists():
        return []
    *lines, last = path.read_bytes().split(b"\n")
    entries = []
    for number, line in enumerate(lines, start=1):
        try:
            entries.append(json.loads(line))
        except json.JSONDecodeError:
            raise InputError(f"{path}: line {number} is not JSON; the log is damaged, make the data in another --out") from None
    if last:  # no newline yet: the write of its scene was cut
        with path.open("r+b") as handle:
            handle.truncate(path.stat().st_size - len(last))
    return entries


def _part(parts: dict[str, list[str]], scene: int, period: int) -> str:
    return "test" if "test" in parts else ("val" if scene % period == period - 1 else "train")


def _scene_job(shared: tuple, scene: int) -> tuple:
    """One scene, captured, or why it was skipped (a task of `ordered_map`: module level, so Ray
    can ship it): (scene, part, generated or None, capture or None, skipped reason or None)."""
    library, parts, arrangement, seed, config = shared
    part = _part(parts, scene, config.validation_period)
    try:
        generated, capture = segmentation_scene(library, parts[part], arrangement, scene, seed, config)
    except SceneGenerationError as error:
        return scene, part, None, None, str(error)
    return scene, part, generated, capture, None


def write_segmentation_dataset(
    out: Path, objects: str, arrangement: str, n: int, seed: int = 0,
    config: SegmentationDataConfig = SegmentationDataConfig(), procedural_count: int = 40, tools: int = 0, progress: bool = True,
    executor: str = "local", workers: int = 1, ray_address: str | None = None,
) -> SegmentationDataRun:
    """Writes (or resumes) at least `n` images under `out`; the data card is `dataset.json`.

    With `executor="ray"` scenes are Ray tasks (`ssargsim.parallel.ordered_map`); this process
    writes their frames and the log in scene order, so the files are the local executor's.
    """
    check_executor(executor)
    if objects not in OBJECT_SETS:
        raise ConfigError(f"--objects {objects!r}: use one of {OBJECT_SETS}")
    if arrangement not in ARRANGEMENTS:
        raise ConfigError(f"--arrangement {arrangement!r}: use one of {ARRANGEMENTS}")
    if n < 1 or seed < 0:
        raise ConfigError(f"need --n >= 1 and --seed >= 0; got --n {n}, --seed {seed}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SsargsimError(f"--out {out} is a file; give a folder")
    started = time.perf_counter()
    library, procedural = load_objects(objects, seed, procedural_count, tools)
    parts = object_sets(library, objects, procedural)
    card = {"format": "COCO instance segmentation", "objects": objects, "arrangement": arrangement, "n": n,
            "seed": seed, "parts": parts, "config": asdict(config), "procedural_count": procedural_count}
    if tools:  # recorded only when asked for: the cards of data sets made before the option stay equal
        card["tools"] = tools
    card_path = out / "dataset.json"
    previous = json.loads(card_path.read_text()) if card_path.exists() else {}
    if previous:
        wanted = json.loads(json.dumps(card))
        differ = [k if len(repr(previous.get(k))) > 40 else f"{k} {previous.get(k)!r}"
                  for k, v in wanted.items() if k != "n" and previous.get(k) != v]
        if previous.get("tools", 0) != tools:
            differ.append(f"tools {previous.get('tools', 0)}")
        if differ:
            raise SsargsimError(f"{out} holds a data set made with other arguments (there: {', '.join(differ)}); "
                                "use another --out")
    out.mkdir(parents=True, exist_ok=True)
    log_path = out / "scenes.jsonl"
    done = _read_log(log_path)
    written = sum(1 for d in done if d["image"] is not None)
    scene = first = 1 + max((d["scene"] for d in done), default=-1)
    bar = tqdm(total=n, initial=min(written, n), unit="image", disable=not progress,
               desc=f"segmentation {objects} {arrangement}")
    scenes = ordered_map(_scene_job, itertools.count(scene), (library, parts, arrangement, seed, config), executor,
                         workers, ray_address)
    with log_path.open("a") as log:
        while written < n:
            index, part, generated, capture, skipped = next(scenes)
            entry: dict = {"scene": index, "part": part, "image": None, "annotations": []}
            if skipped is not None:
                entry["skipped"] = skipped
            else:
                names = [o.name for o in generated.objects]
                files = write_frame(out, part, f"{index:06d}", capture.rgb, capture.depth)
                entry["image"] = files | {
                    "scene": index, "arrangement": generated.arrangement, "split": objects, "part": part,
                    "objects": names, "K": capture.K.tolist(), "T_base_camera": capture.T_base_camera.tolist(),
                    "pile": generated.to_dict(),
                }
                entry["annotations"] = instance_annotations(capture.segmentation, names, config.min_visible_pixels)
                written += 1
                bar.update(1 if bar.n < n else 0)
            log.write(json.dumps(entry) + "\n")
            log.flush()
            os.fsync(log.fileno())
            scene = index + 1
    scenes.close()  # cancels the scenes still in flight
    bar.close()
    entries = _read_log(log_path)
    images = {p: 0 for p in parts}
    for part in parts:
        frames = [(e["image"], e["annotations"]) for e in entries if e["part"] == part and e["image"] is not None]
        images[part] = len(frames)
        write_coco(annotations_path(out, part), frames,
                   {"description": f"ssargsim simulated {arrangement} piles, {objects} objects, {part}", "seed": seed})
    card |= {"n": max(n, previous.get("n", 0)), "images": images, "scenes": scene,
             "skipped_scenes": [e["scene"] for e in entries if e["image"] is None], "commit": git_commit(),
             "versions": package_versions()}
    atomic_write(card_path, json.dumps(card, indent=1).encode())
    return SegmentationDataRun(card, scene - first, time.perf_counter() - started)
