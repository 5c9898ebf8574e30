"""A simulated grasp data set on disk, in Jacquard's format: `ssargsim data grasps`.

Objects:
  pool     the training pool: the similar split, the YCB candidates the eligibility rule leaves
           out (in neither split), and `procedural` seeded shapes; split by OBJECT into
           `train/` and `val/` (a seeded `validation_fraction` of the objects; a scene is drawn
           from one side only, so no validation object is ever seen in training);
  similar  the similar split only, the same way;
  unknown  the unknown split, all in `test/` (never for training).
Each scene gives up to `targets_per_scene` samples (`ssargsim.datasets.grasp_scenes`), written as
`<part>/<scene:06d><k>_<object>_{RGB.png, perfect_depth.tiff, stereo_depth.tiff, mask.png,
grasps.txt}`. `scenes.jsonl` logs every finished scene (flushed and fsynced): a run resumes
after the last logged scene, and a scene cut by a kill is redone (it is deterministic).
`dataset.json` records the objects of each part, the seed, the config, the commit
and the package versions.
"""

from __future__ import annotations

import itertools
import json
import os
from dataclasses import asdict
from pathlib import Path

from tqdm import tqdm

from ssargsim import seeding
from ssargsim.provenance import git_commit, package_versions
from ssargsim.datasets.grasp_scenes import GraspSceneConfig, scene_samples
from ssargsim.datasets.jacquard import write_jacquard_sample
from ssargsim.datasets.pool import load_objects, training_pool
from ssargsim.errors import ConfigError, SsargsimError
from ssargsim.parallel import check_executor, ordered_map
from ssargsim.seeding import Stream
from ssargsim.sim.objects import ObjectLibrary

OBJECT_SETS = ("pool", "similar", "unknown")


def object_parts(library: ObjectLibrary, objects: str, seed: int, validation_fraction: float,
                 procedural: list[str]) -> dict[str, list[str]]:
    """The object names of each part (train / val, or test) for an object set."""
    if objects not in OBJECT_SETS:
        raise ConfigError(f"--objects {objects!r}: use one of {OBJECT_SETS}")
    if objects == "unknown":
        return {"test": library.names("unknown")}
    names = training_pool(library, procedural) if objects == "pool" else library.names("similar")
    order = seeding.rng(Stream.GRASP_DATA, seed, 2_000_000).permutation(len(names))
    n_val = max(1, int(round(validation_fraction * len(names))))
    val = sorted(names[i] for i in order[:n_val])
    return {"train": sorted(set(names) - set(val)), "val": val}


def _part(parts: dict[str, list[str]], scene: int) -> str:
    return "test" if "test" in parts else ("val" if scene % 7 == 6 else "train")


def _scene_job(shared: tuple, scene: int) -> tuple[int, str, list]:
    """One scene's samples (a task of `ordered_map`: module level, so Ray can ship it)."""
    library, parts, seed, config = shared
    part = _part(parts, scene)
    return scene, part, list(scene_samples(library, parts[part], scene, seed, config))


def write_grasp_dataset(
    out: Path, objects: str, n: int, seed: int = 0, config: GraspSceneConfig = GraspSceneConfig(),
    validation_fraction: float = 0.15, procedural_count: int = 40, tools: int = 0, progress: bool = True,
    executor: str = "local", workers: int = 1, ray_address: str | None = None,
) -> dict:
    """Writes (or resumes) at least `n` samples; returns the data card (`dataset.json`).

    With `executor="ray"` scenes are Ray tasks (`ssargsim.parallel.ordered_map`); this process
    writes their samples and the log in scene order, so the files are the local executor's.
    """
    check_executor(executor)
    if n < 1 or seed < 0 or not 0.0 < validation_fraction < 1.0:
        raise ConfigError(f"need n >= 1, seed >= 0 and 0 < validation_fraction < 1; got {n}, {seed}, {validation_fraction}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SsargsimError(f"--out {out} is a file; give a folder")
    library, procedural = load_objects(objects, seed, procedural_count, tools)
    parts = object_parts(library, objects, seed, validation_fraction, procedural)
    card = {"objects": objects, "n": n, "seed": seed, "parts": parts, "config": asdict(config),
            "validation_fraction": validation_fraction, "procedural_count": procedural_count}
    if tools:  # recorded only when asked for: the cards of data sets made before the option stay equal
        card["tools"] = tools
    out.mkdir(parents=True, exist_ok=True)
    card_path = out / "dataset.json"
    if card_path.exists():
        previous = json.loads(card_path.read_text())
        wanted = json.loads(json.dumps(card))
        # a card written before a scene option existed was made with its default (e.g. the workspace view)
        defaults = json.loads(json.dumps(asdict(GraspSceneConfig())))
        previous["config"] = defaults | previous.get("config", {})
        if any(previous.get(k) != v for k, v in wanted.items() if k != "n") or previous.get("tools", 0) != tools:
            raise SsargsimError(f"{out} holds a data set made with other arguments; use another --out")
    log_path = out / "scenes.jsonl"
    done = [json.loads(line) for line in log_path.read_text().splitlines()] if log_path.exists() else []
    written = sum(d["samples"] for d in done)
    scene = 1 + max((d["scene"] for d in done), default=-1)
    bar = tqdm(total=n, initial=min(written, n), unit="sample", disable=not progress, desc=f"grasps {objects}")
    scenes = ordered_map(_scene_job, itertools.count(scene), (library, parts, seed, config), executor, workers,
                         ray_address)
    with log_path.open("a") as log:
        while written < n:
            index, part, samples = next(scenes)
            for k, sample in enumerate(samples):
                prefix = out / part / f"{index:06d}{k}_{sample.name}"
                write_jacquard_sample(prefix, sample.jacquard(), stereo_depth=sample.stereo_depth)
            log.write(json.dumps({"scene": index, "part": part, "samples": len(samples)}) + "\n")
            log.flush()
            os.fsync(log.fileno())
            written += len(samples)
            bar.update(min(len(samples), max(0, n - bar.n)))
            scene = index + 1
    scenes.close()  # cancels the scenes still in flight
    bar.close()
    totals = {p: 0 for p in parts}
    for line in log_path.read_text().splitlines():
        entry = json.loads(line)
        totals[entry["part"]] += entry["samples"]
    card |= {"n": max(n, card.get("n", 0)), "samples": totals, "scenes": scene, "commit": git_commit(),
             "versions": package_versions()}
    card_path.write_text(json.dumps(card, indent=1))
    return card

