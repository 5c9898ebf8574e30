"""How the masks a cascade plans on decide its attempts: each attempt's outcome against the IoU of
the mask its grasp was planned on with the true visible mask of the object the harness resolved
as its target (ground truth, read only here: the planner's grasps are those of the plain run).

Replays Table III rounds (paper profile) with a cascade planner, one process, and records per
attempt: group, round, attempt, target, outcome, the chosen mask's IoU with the target's true
mask, the best IoU any of the frame's masks reaches with it, and how many masks overlap it. Prints
and writes (`--out`: attempts.csv, mask_outcomes.md, mask_outcomes.json) C_R per IoU band and per
object. The replayed attempts are the committed run's when the planner and seeds are the same.

    MUJOCO_GL=egl python benchmarks/mask_outcomes.py --planner ss-argnet-plus --group similar-stacked \\
        --group unknown-stacked --seed-offset 1 --out benchmarks/results/mask_outcomes_plus
"""

from __future__ import annotations

import argparse
import csv
import json
from collections import defaultdict
from pathlib import Path

import numpy as np

from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.harness import run_round
from ssargsim.bench.records import AttemptRecord
from ssargsim.bench.tables import groups, profile
from ssargsim.planning.observation import Observation, Privilege
from ssargsim.planning.registry import planner_factory, register_planner

BANDS = ((0.0, 0.5), (0.5, 0.8), (0.8, 1.01))
"""IoU bands of the chosen mask (the last one closed at 1)."""


class _Keeping:
    """A segmenter that keeps the masks it gave last."""

    def __init__(self, segmenter: object) -> None:
        self.segmenter, self.last = segmenter, None

    def masks(self, observation: Observation) -> np.ndarray:
        self.last = self.segmenter.masks(observation)
        return self.last


SEEN: list[dict] = []
"""Each cycle of the round in flight: the masks planned on, the true segmentation, the grasps."""


def _recording(name: str) -> type:
    """`name`'s planner, granted ground truth only to record each cycle's masks against it."""

    class Recording(planner_factory(name)):  # type: ignore[misc]
        privileges = frozenset({Privilege.GROUND_TRUTH})

        def __init__(self, *args: object, **kwargs: object) -> None:
            super().__init__(*args, **kwargs)
            self.segmenter = _Keeping(self.segmenter)

        def plan(self, observation: Observation) -> list:
            grasps = list(super().plan(observation))
            SEEN.append({"masks": self.segmenter.last, "segmentation": observation.ground_truth.segmentation,
                         "grasps": grasps})
            return grasps

    return Recording


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = (a | b).sum()
    return float((a & b).sum() / union) if union else 0.0


def _row(record: AttemptRecord, seen: dict) -> dict:
    """One attempt's outcome and the masks' agreement with its resolved target."""
    row = {"group": record.scenario, "round": record.round, "attempt": record.attempt, "target": record.target_name,
           "outcome": record.outcome.value, "chosen_iou": None, "best_iou": None, "overlapping_masks": None}
    if record.target is None or seen["masks"] is None or not record.executed:
        return row
    truth = seen["segmentation"] == record.target
    masks = seen["masks"]
    grasp = seen["grasps"][record.candidates_tried - 1]
    index = grasp.info.get("mask_index")
    if grasp.info.get("uncovered") or index is None or index >= len(masks):
        return row | {"chosen_iou": 0.0 if grasp.info.get("uncovered") else None}
    ious = [_iou(m, truth) for m in masks]
    return row | {"chosen_iou": ious[index], "best_iou": max(ious),
                  "overlapping_masks": int(sum((m & truth).any() for m in masks))}


def _rate(rows: list[dict]) -> str:
    successes = sum(r["outcome"] == "success" for r in rows)
    return f"{successes} / {len(rows)} = {100 * successes / len(rows):.1f} %" if rows else "-"


def summary_markdown(rows: list[dict], planner: str, seed_offset: int) -> str:
    """C_R by band of the chosen mask's IoU, and the objects failed on most with their masks' IoU."""
    executed = [r for r in rows if r["chosen_iou"] is not None]
    lines = [f"# `{planner}`: attempts by the IoU of the mask the grasp was planned on (seed offset {seed_offset})", "",
             "| chosen mask's IoU with the target's true mask | attempts: SG / (SG+FG) = C_R | best IoU of any mask, median |",
             "|---|---:|---:|"]
    for low, high in BANDS:
        band = [r for r in executed if low <= r["chosen_iou"] < high]
        best = np.median([r["best_iou"] for r in band if r["best_iou"] is not None]) if band else float("nan")
        lines.append(f"| [{low:.1f}, {min(high, 1.0):.1f}{']' if high > 1 else ')'} | {_rate(band)} | {best:.2f} |")
    lines.append(f"| all executed attempts with a resolved target | {_rate(executed)} | |")
    by_object: dict[str, list[dict]] = defaultdict(list)
    for r in executed:
        by_object[r["target"]].append(r)
    worst = sorted(by_object.items(), key=lambda item: -sum(r["outcome"] != "success" for r in item[1]))[:10]
    lines += ["", "| object | attempts: C_R | chosen mask's IoU, median | overlapping masks, median |",
              "|---|---:|---:|---:|"]
    for name, own in worst:
        lines.append(f"| {name} | {_rate(own)} | {np.median([r['chosen_iou'] for r in own]):.2f} | "
                     f"{np.median([r['overlapping_masks'] or 0 for r in own]):.0f} |")
    unresolved = len(rows) - len(executed)
    lines += ["", f"Attempts without a resolved target or mask (no grasp, closed on nothing, uncovered regions "
              f"counted 0 IoU are included above): {unresolved} of {len(rows)}."]
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", default="ss-argnet-plus", help="a registered cascade planner")
    parser.add_argument("--group", action="append", help="Table III groups (repeatable; default the stacked two)")
    parser.add_argument("--rounds", type=int, default=None, help="rounds per group (default: the paper's nine)")
    parser.add_argument("--seed-offset", type=int, default=1)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    name = f"recording:{args.planner}"
    register_planner(name)(_recording(args.planner))
    rows: list[dict] = []
    chosen = groups(args.group or ["similar-stacked", "unknown-stacked"], profile("paper"), args.seed_offset)
    for scenario in chosen:
        for round_index in range(args.rounds or scenario.rounds):
            SEEN.clear()
            records: list[AttemptRecord] = []
            run_round(scenario, round_index, scenario.seed, name, HarnessConfig(), on_attempt=records.append)
            rows += [_row(record, seen) for record, seen in zip(records, SEEN)]
            print(f"{scenario.name} round {round_index}: {_rate(rows[-len(records):])}", flush=True)
    text = summary_markdown(rows, args.planner, args.seed_offset)
    print(text)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        with (args.out / "attempts.csv").open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(rows[0]))
            writer.writeheader()
            writer.writerows(rows)
        (args.out / "mask_outcomes.md").write_text(text)
        (args.out / "mask_outcomes.json").write_text(json.dumps({"planner": args.planner, "seed_offset":
                                                                 args.seed_offset, "attempts": rows}, indent=1))


if __name__ == "__main__":
    main()
