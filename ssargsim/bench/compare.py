"""Two run folders compared on the scenes they share: `ssargsim compare RUN_A RUN_B`.

A round of one run pairs with the round of the other that has the same group, round index and
seed, and its scene must be the same (the same objects): the difference of C_R (A minus B) is
then measured on identical piles, with its 95 % paired cluster-bootstrap interval (rounds
resampled together; `ssargsim.bench.tables.paired_difference`), per group and over all shared
rounds. Rounds only one run holds are counted and left out. This is how a plug-in planner, a
variant or a rerun on another machine is set against `ss-argnet` (or anything) fairly. Runs on
other seeds (another `--seed-offset`) pool: `--pool RUN_A2 RUN_B2` adds their rounds to each side.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ssargsim.bench.harness import RunFolder
from ssargsim.bench.metrics import OVERALL
from ssargsim.bench.records import RoundRecord
from ssargsim.bench.tables import paired_difference
from ssargsim.errors import ConfigError, MissingDataError


@dataclass(frozen=True)
class Run:
    """A run folder's finished rounds and what it says it ran."""

    path: Path
    planner: str
    rounds: tuple[RoundRecord, ...]


def read_run(path: Path) -> Run:
    """The finished rounds of a run folder (the --out of `ssargsim run`, or runs/<planner> of a
    bench; a bench folder of one planner stands for its run folder)."""
    path = Path(path)
    hint = sorted(p.name for p in (path / "runs").iterdir() if p.is_dir()) if (path / "runs").is_dir() else []
    if not (path / "rounds.jsonl").is_file() and len(hint) == 1:
        path = path / "runs" / hint[0]
    if not (path / "rounds.jsonl").is_file():
        raise MissingDataError(f"{path} has no rounds.jsonl: give a run folder (the --out of `ssargsim run`, or "
                               f"runs/<planner> of a bench{': here ' + ', '.join(hint) if hint else ''})")
    rounds = tuple(RunFolder(path).finished_rounds())
    planners = sorted({r.planner for r in rounds})
    return Run(path, planners[0] if len(planners) == 1 else "+".join(planners) or "?", rounds)


def pooled_run(runs: Sequence[Run]) -> Run:
    """One run of the rounds of several (e.g. the same planner on two seed offsets); ConfigError
    if two of them hold the same scene (group, round and seed)."""
    seen: dict[tuple[str, int, int], Path] = {}
    for run in runs:
        for r in run.rounds:
            if r.scene_key in seen:
                raise ConfigError(f"{r.scenario} round {r.round} (seed {r.seed}) is in both {seen[r.scene_key]} and "
                                  f"{run.path}: pool runs made on other seeds, each once")
            seen[r.scene_key] = run.path
    planners = sorted({run.planner for run in runs})
    return Run(Path(" + ".join(str(run.path) for run in runs)), "+".join(planners),
               tuple(r for run in runs for r in run.rounds))


def _pairs(a: Run, b: Run) -> tuple[list[RoundRecord], list[RoundRecord], int]:
    """The rounds of a and b on the same scenes (same order), and how many rounds were unpaired."""
    theirs = {r.scene_key: r for r in b.rounds}
    mine, other = [], []
    for r in a.rounds:
        match = theirs.get(r.scene_key)
        if match is None:
            continue
        if (why := r.scene_mismatch(match)) is not None:
            raise ConfigError(f"{r.scenario} round {r.round} (seed {r.seed}) holds {why} in {b.path} than in "
                              f"{a.path}: the scenes differ; compare runs made from the same scenes")
        mine.append(r)
        other.append(match)
    return mine, other, len(a.rounds) + len(b.rounds) - 2 * len(mine)


def _rate(rounds: Sequence[RoundRecord]) -> dict[str, float | int]:
    successes, attempts = sum(r.successes for r in rounds), sum(r.attempts for r in rounds)
    return {"successes": successes, "attempts": attempts, "c_r": successes / attempts if attempts else float("nan")}


def compare_runs(a: Run, b: Run) -> dict:
    """Per group (and `overall`): each run's SG, SG+FG and C_R on the shared rounds, and the paired
    difference of C_R (a minus b) with its interval; `unpaired_rounds`: rounds only one run holds;
    `unchecked_piles`: paired rounds of which one recorded no pile digest (paired by seed alone)."""
    mine, other, unpaired = _pairs(a, b)
    if not mine:
        raise ConfigError(f"{a.path} and {b.path} share no round (same group, round and seed): run both on the "
                          "same groups and --seed-offset")
    groups: dict[str, dict] = {}
    for name in sorted({r.scenario for r in mine}) + [OVERALL]:
        index = [k for k, r in enumerate(mine) if name in (OVERALL, r.scenario)]
        ours, theirs = [mine[k] for k in index], [other[k] for k in index]
        groups[name] = {"rounds": len(index), "a": _rate(ours), "b": _rate(theirs),
                        "paired": paired_difference(ours, theirs)}
    unchecked = sum(r.scene.get("pile") is None or o.scene.get("pile") is None for r, o in zip(mine, other))
    return {"a": {"path": str(a.path), "planner": a.planner}, "b": {"path": str(b.path), "planner": b.planner},
            "unpaired_rounds": unpaired, "unchecked_piles": unchecked, "groups": groups}


def comparison_markdown(result: dict) -> str:
    """The comparison as a Markdown table (percentages and points)."""
    a, b = result["a"], result["b"]
    lines = [f"# `{a['planner']}` (A) against `{b['planner']}` (B) on the same scenes", "",
             f"A: {a['path']}  ", f"B: {b['path']}", "",
             "| Group | Rounds | A: SG / (SG+FG) | A: C_R | B: SG / (SG+FG) | B: C_R | A − B, paired [95 %] |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for name, g in result["groups"].items():
        p = g["paired"]
        label = f"**{name}**" if name == OVERALL else name
        lines.append(f"| {label} | {g['rounds']} | {g['a']['successes']} / {g['a']['attempts']} | "
                     f"{100 * g['a']['c_r']:.1f} % | {g['b']['successes']} / {g['b']['attempts']} | "
                     f"{100 * g['b']['c_r']:.1f} % | {100 * p['difference']:+.1f} "
                     f"[{100 * p['ci95_low']:+.1f}, {100 * p['ci95_high']:+.1f}] |")
    lines += ["", f"Rounds held by only one run (left out): {result['unpaired_rounds']}. Paired rounds whose piles "
              f"could not be checked (a run recorded before the pile digest): {result['unchecked_piles']}. "
              "Intervals: 95 % paired cluster bootstrap over rounds (2000 resamples, seed 0)."]
    return "\n".join(lines) + "\n"


def write_comparison(a: Path, b: Path, out: Path | None = None,
                     pool: Sequence[tuple[Path, Path]] = ()) -> tuple[dict, str]:
    """Compares run folders a and b, each with the matching folder of every `pool` pair added;
    with `out`, writes compare.md and compare.json there."""
    pairs = [(a, b), *pool]
    result = compare_runs(pooled_run([read_run(x) for x, _ in pairs]), pooled_run([read_run(y) for _, y in pairs]))
    text = comparison_markdown(result)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        (out / "compare.md").write_text(text)
        (out / "compare.json").write_text(json.dumps(result, indent=1))
    return result, text
