"""How stacked the generated piles are: Table III's layered stacked groups against the same groups
built as heaps (`scenes/heaps/stacked.toml`), on the same seeds.

For every round of the two stacked groups in both files: the share of the pile's objects resting on
others and carrying another, the objects on the table, the generation tries and wall time. Writes
`pile_stacking.md` / `.json` and `piles.png` (the camera's RGB of a few rounds, layer above heap).

    python benchmarks/pile_stacking.py --seed-offset 1 --out benchmarks/results/collision_ablation_heaps/piles
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cv2
import numpy as np

from ssargsim import seeding
from ssargsim.bench.tables import STACKED_GROUPS, groups, profile
from ssargsim.paths import SCENES_DIR
from ssargsim.seeding import Stream
from ssargsim.sim.camera import CameraRig
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenes import build_cell, generate_scene

FILES = {"layer": SCENES_DIR / "table3.toml", "heap": SCENES_DIR / "heaps" / "stacked.toml"}
CROP = (slice(40, 700), slice(200, 1080))
"""Rows and columns of the 1280x720 frame that hold the piles."""


def _rgb(scene, library: ObjectLibrary) -> np.ndarray:
    cell = build_cell(scene, library)
    rig = CameraRig(cell.model, cell.camera_id, cell.config.camera, cell.geom_object_id)
    try:
        capture = rig.capture(cell.data, seeding.rng(Stream.SNAPSHOT, scene.seed, scene.round))
    finally:
        rig.close()
    return np.ascontiguousarray(capture.rgb[CROP][..., ::-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed-offset", type=int, default=1)
    parser.add_argument("--pictures", type=int, default=3, help="rounds per group drawn in piles.png")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    library = ObjectLibrary.load()
    chosen = profile("paper")
    rows, tiles = [], {}
    for stacking, file in FILES.items():
        for scenario in groups(STACKED_GROUPS, chosen, args.seed_offset, file):
            for k in range(scenario.rounds):
                start = time.perf_counter()
                scene = generate_scene(scenario, k, library)
                seconds = time.perf_counter() - start
                n = len(scene.objects)
                rows.append({"stacking": stacking, "group": scenario.name, "round": k, "seed": scene.seed, "objects": n,
                             "on_others": scene.stats["resting_on_others"] / n,
                             "carrying": scene.stats["carrying_others"] / n,
                             "on_table": scene.stats["on_table"] / n, "tries": scene.tries, "seconds": seconds})
                print(f"{stacking} {scenario.name} round {k}: {n} objects, {rows[-1]['on_others']:.0%} on others, "
                      f"{rows[-1]['carrying']:.0%} carrying, {scene.tries} tries, {seconds:.1f} s", flush=True)
                if k < args.pictures:
                    tiles[(stacking, scenario.name, k)] = _rgb(scene, library)
    lines = [f"# Pile stacking, seed offset {args.seed_offset}: layered (scenes/table3.toml) against heaped "
             "(scenes/heaps/stacked.toml)\n",
             "| Group | stacking | rounds | objects | on others | carrying another | on the table | tries (mean) "
             "| generation (s, mean) |", "|---|---|---:|---:|---:|---:|---:|---:|---:|"]
    summary = {}
    for group in STACKED_GROUPS:
        for stacking in FILES:
            mine = [r for r in rows if (r["group"], r["stacking"]) == (group, stacking)]
            objects = sum(r["objects"] for r in mine)

            def weighted(key: str) -> float:
                return sum(r[key] * r["objects"] for r in mine) / objects

            summary[f"{group}/{stacking}"] = {"rounds": len(mine), "objects": objects, "on_others": weighted("on_others"),
                                              "carrying": weighted("carrying"), "on_table": weighted("on_table"),
                                              "tries": float(np.mean([r["tries"] for r in mine])),
                                              "seconds": float(np.mean([r["seconds"] for r in mine]))}
            s = summary[f"{group}/{stacking}"]
            lines.append(f"| {group} | {stacking} | {len(mine)} | {objects} | {s['on_others']:.1%} | {s['carrying']:.1%} "
                         f"| {s['on_table']:.1%} | {s['tries']:.1f} | {s['seconds']:.1f} |")
    lines.append("\nShares are of all the objects of the group's piles as generated, before any grasp. Rows of "
                 "`piles.png`: each group's first rounds, layered above heaped, same seeds.\n")
    (args.out / "pile_stacking.md").write_text("\n".join(lines))
    (args.out / "pile_stacking.json").write_text(json.dumps({"seed_offset": args.seed_offset, "summary": summary,
                                                             "rounds": rows}, indent=1))
    grid = [np.concatenate([tiles[(stacking, group, k)] for k in range(args.pictures)], axis=1)
            for group in STACKED_GROUPS for stacking in FILES]
    for image, (group, stacking) in zip(grid, [(g, s) for g in STACKED_GROUPS for s in FILES]):
        cv2.putText(image, f"{group}, {stacking}", (12, 32), cv2.FONT_HERSHEY_SIMPLEX, 0.9, (20, 20, 20), 2)
    picture = np.concatenate(grid, axis=0)
    cv2.imwrite(str(args.out / "piles.png"), cv2.resize(picture, None, fx=0.4, fy=0.4, interpolation=cv2.INTER_AREA))
    print("\n".join(lines))
    print(f"wrote {args.out}/pile_stacking.md, pile_stacking.json, piles.png")


if __name__ == "__main__":
    main()
