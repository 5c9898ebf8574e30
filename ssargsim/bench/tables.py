"""The paper's tables as benchmark reports: Table III, Table IV and the collision-strategy ablation.

Each report runs (or resumes) ordinary run folders, one per planner, under its --out folder
(`<out>/runs/<planner>/`), on the groups of `scenes/table3.toml` in a profile:
  quick  every group, one round at its smallest object count (the headless CI benchmark);
  paper  the paper's protocol: nine rounds per group at 8/10/12 objects (3/4/5 adversarial).
`seed_offset` k shifts every group's base seed by k: new scenes, never tuned on (offset 0 is
the seeds the project was tuned on). Tables are written as Markdown, CSV and JSON beside the
run folders, with a bar chart of C_R and its intervals (PNG); the paper's values stand beside
ours and are never used to compute ours.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ssargsim import seeding
from ssargsim.bench import metrics
from ssargsim.bench.config import HarnessConfig
from ssargsim.bench.figures import completion_bars
from ssargsim.bench.harness import RunFolder, run_benchmark
from ssargsim.bench.metrics import OVERALL
from ssargsim.bench.panels import write_panel
from ssargsim.bench.records import RoundRecord
from ssargsim.errors import ConfigError
from ssargsim.paths import SCENES_DIR
from ssargsim.planning.registry import degrees_of_freedom
from ssargsim.provenance import git_commit
from ssargsim.seeding import Stream
from ssargsim.sim.objects import ObjectLibrary
from ssargsim.sim.scenario import Scenario, load_scenario_file

PROFILES = ("quick", "paper")
TABLE3_GROUPS = ("similar-adjacent", "similar-stacked", "unknown-adjacent", "unknown-stacked", "adversarial-adjacent")
TABLE4_GROUPS = ("similar-stacked", "unknown-adjacent", "unknown-stacked")
"""Table IV's columns: stacked, unknown, and both."""
STACKED_GROUPS = ("similar-stacked", "unknown-stacked")

PAPER_TABLE3 = {  # Table III: scenes, N_O, SG+FG, FG, C_R
    "similar-adjacent": (9, 90, 97, 7, 0.928),
    "similar-stacked": (9, 90, 103, 13, 0.874),
    "unknown-adjacent": (9, 90, 101, 11, 0.891),
    "unknown-stacked": (9, 90, 106, 16, 0.849),
    "adversarial-adjacent": (9, 36, 39, 3, 0.923),
}
PAPER_TABLE4 = (  # Table IV as printed: method, stacked, unknown, DoF, C_R (reported, not run here)
    ("OCID-Grasp [32]", False, True, 4, 0.716),
    ("ROI-GD [33]", True, False, 4, 0.838),
    ("GR-ConvNet [13]", True, True, 4, 0.833),
    ("6-DoF GraspNet [34] + Ins. Segmentation [35]", False, True, 6, 0.627),
    ("Object Instance + CollisionNet [27]", False, True, 6, 0.803),
    ("SS-ARGNet (paper): unknown adjacent", False, True, 7, 0.891),
    ("SS-ARGNet (paper): similar stacked", True, False, 7, 0.874),
    ("SS-ARGNet (paper): unknown stacked", True, True, 7, 0.849),
)
PAPER_ABLATION = {"ss-argnet": 0.874, "ss-argnet-no-cf": 0.687}
"""Sec. V-D: with and without the collision-free strategy (similar stacked)."""
TABLE4_PLANNERS = ("ss-argnet", "ss-argnet-no-cf", "ss-argnet-4dof", "ss-argnet-fixed-width", "ss-argnet-maskrcnn",
                   "ss-argnet-oracle-masks", "grconvnet", "oracle")


@dataclass(frozen=True)
class Profile:
    """How many rounds of which sizes each group runs."""

    name: str
    rounds: int | None
    """Rounds per group; None: the scenario file's."""
    smallest_count_only: bool

    def apply(self, scenario: Scenario, seed_offset: int) -> Scenario:
        counts = (min(scenario.counts),) if self.smallest_count_only else scenario.counts
        return replace(scenario, counts=counts, rounds=self.rounds or scenario.rounds, seed=scenario.seed + seed_offset)


def profile(name: str) -> Profile:
    """The named profile (`quick` or `paper`)."""
    if name == "quick":
        return Profile("quick", 1, True)
    if name == "paper":
        return Profile("paper", None, False)
    raise ConfigError(f"--profile {name!r}: use one of {PROFILES}")


def groups(names: Sequence[str], chosen: Profile, seed_offset: int = 0, file: Path | None = None) -> list[Scenario]:
    """The named groups of the Table III file in a profile."""
    if seed_offset < 0:
        raise ConfigError(f"seed_offset must be >= 0, got {seed_offset}")
    path = file or SCENES_DIR / "table3.toml"
    available = load_scenario_file(path)
    missing = [n for n in names if n not in available]
    if missing:
        raise ConfigError(f"{path} has no group {missing}; it has {sorted(available)}")
    return [chosen.apply(available[n], seed_offset) for n in names]


def run_planners(planners: Sequence[str], scenarios: list[Scenario], out: Path, workers: int,
                 config: HarnessConfig = HarnessConfig(), progress: bool = True, executor: str = "local",
                 ray_address: str | None = None) -> dict[str, dict]:
    """Runs (or resumes) each planner on the scenarios in `out/runs/<planner>`; their summaries.
    `executor` and `ray_address` as in `run_benchmark`."""
    return {p: run_benchmark(scenarios, p, Path(out) / "runs" / p, workers=workers, config=config, progress=progress,
                             executor=executor, ray_address=ray_address)
            for p in planners}


def format_value(s: dict[str, Any], key: str, digits: int = 1, scale: float = 100.0, unit: str = " %") -> str:
    """A metric of a summary as the tables print it (default: a percentage with one decimal); n/a if absent."""
    value = s.get(key)
    return "n/a" if value is None else f"{scale * value:.{digits}f}{unit}"


def format_interval(s: dict[str, Any]) -> str:
    """C_R's 95 % cluster-bootstrap interval as the tables print it ("(1 round)" for a single round)."""
    lo, hi = s["completion_rate_ci95"]
    return f"[{100 * lo:.1f}, {100 * hi:.1f}]" if s["rounds"] > 1 else "(1 round)"


def table3_rows(summary: dict, order: Sequence[str] = TABLE3_GROUPS) -> dict[str, dict]:
    """table3.json: group -> the harness summary's metrics (with the response-time keys), in
    `order`, then OVERALL."""
    by_scenario = summary["by_scenario"]
    names = [n for n in order if n in by_scenario] + [n for n in by_scenario if n not in order and n != OVERALL]
    return {name: dict(by_scenario[name]) for name in [*names, OVERALL]}


def table3_markdown(rows: dict[str, dict], planner: str, chosen: Profile, seed_offset: int,
                    grasp_weights: str | None = None) -> str:
    """Table III laid out as the paper's, our columns and then the paper's."""
    header = ("| Objects / Scene | Scenes | N_O | SG+FG | FG | C_R [95 % cluster bootstrap] | DR | Lost | "
              "Collisions / attempt | Disturbance (mm) | Response median / p95 (s) | Cycle median (s) | "
              "paper: scenes, N_O, SG+FG, FG, C_R |")
    lines = [header, "|" + "|".join(["---"] + ["---:"] * 12) + "|"]
    for name, s in rows.items():
        paper = PAPER_TABLE3.get(name)
        paper_cell = "" if paper is None else f"{paper[0]}, {paper[1]}, {paper[2]}, {paper[3]}, {100 * paper[4]:.1f} %"
        response = "n/a" if s.get("response_time_median_s") is None else \
            f"{s['response_time_median_s']:.3f} / {s['response_time_p95_s']:.3f}"
        lines.append(
            f"| {name} | {s['rounds']} | {s['n_objects']} | {s['attempts']} | {s['failures']} | "
            f"{format_value(s, 'completion_rate')} {format_interval(s)} | {format_value(s, 'declutter_rate')} | {s['lost']} | "
            f"{format_value(s, 'collisions_per_attempt', 2, 1.0, '')} | {format_value(s, 'mean_disturbance_m', 1, 1000.0, '')} | "
            f"{response} | {format_value(s, 'cycle_time_median_s', 2, 1.0, '')} | {paper_cell} |")
    privileged = any(s.get("privileged") for s in rows.values())
    title = (f"# Table III — `{planner}`{' (PRIVILEGED)' if privileged else ''}{_weights_clause(grasp_weights)}, "
             f"profile `{chosen.name}`, seed offset {seed_offset}")
    return (title + "\n\n" + "\n".join(lines) + "\n\nC_R = SG/(SG+FG): successful grasps over "
            "attempts. Cycle: the wall time of capture + planning + execution (IK and physics) of an executed "
            "attempt on this CPU; the robot's simulated motion is not in it. The paper's values are its real-robot "
            "results (Table III), shown for comparison only.\n")


def _csv(rows: list[dict[str, Any]]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def _csv_row(group: str, s: dict[str, Any], **extra: Any) -> dict[str, Any]:
    return {**extra, "group": group, "rounds": s["rounds"], "n_objects": s["n_objects"], "attempts": s["attempts"],
            "failures": s["failures"], "completion_rate": s["completion_rate"],
            "completion_rate_ci95_low": s["completion_rate_ci95"][0], "completion_rate_ci95_high": s["completion_rate_ci95"][1],
            "declutter_rate": s["declutter_rate"], "lost": s["lost"], "collisions_per_attempt": s["collisions_per_attempt"],
            "mean_disturbance_m": s["mean_disturbance_m"], "response_time_median_s": s.get("response_time_median_s"),
            "response_time_p95_s": s.get("response_time_p95_s"), "cycle_time_median_s": s.get("cycle_time_median_s"),
            "privileged": s["privileged"]}


def _provenance(chosen: Profile, seed_offset: int, planners: Sequence[str], grasp_weights: str | None) -> dict[str, Any]:
    return {"profile": chosen.name, "seed_offset": seed_offset, "planners": list(planners),
            "grasp_weights": grasp_weights, "commit": git_commit()}


def _weights_clause(grasp_weights: str | None) -> str:
    """The tables' titles name the grasp weights a run swapped in (`HarnessConfig.grasp_weights`)."""
    return "" if grasp_weights is None else f", grasp weights `{grasp_weights}`"


def write_table3(out: Path, planner: str, chosen: Profile, seed_offset: int = 0, workers: int = 1,
                 config: HarnessConfig = HarnessConfig(), progress: bool = True,
                 scenario_file: Path | None = None, panels: bool = True, executor: str = "local",
                 ray_address: str | None = None) -> dict[str, dict]:
    """Runs Table III for one planner and writes table3.md, table3.csv, table3.json to `out`, the
    bar chart table3.png and, for a planner with the cascade's stages, `panels/<group>.png`."""
    scenarios = groups(TABLE3_GROUPS, chosen, seed_offset, scenario_file)
    summary = run_planners([planner], scenarios, out, workers, config, progress, executor, ray_address)[planner]
    rows = table3_rows(summary)
    out = Path(out)
    (out / "table3.md").write_text(table3_markdown(rows, planner, chosen, seed_offset, config.grasp_weights))
    (out / "table3.csv").write_text(_csv([_csv_row(g, s, planner=planner) for g, s in rows.items()]))
    provenance = _provenance(chosen, seed_offset, [planner], config.grasp_weights)
    (out / "table3.json").write_text(json.dumps(rows | {"_provenance": provenance}, indent=1))
    completion_bars({planner: rows}, out / "table3.png", f"Table III, {planner} ({chosen.name} profile)",
                    {g: v[4] for g, v in PAPER_TABLE3.items()})
    if panels:
        library = ObjectLibrary.load()
        for scenario in scenarios:
            if write_panel(scenario, planner, library, out / "panels" / f"{scenario.name}.png", config) is None:
                break  # the planner has no stages to show
    return rows


def table4_markdown(results: dict[str, dict[str, dict]], chosen: Profile, seed_offset: int,
                    paired: dict[str, dict] | None = None, reference: str | None = None,
                    grasp_weights: str | None = None) -> str:
    """Table IV: each planner's C_R on the stacked, unknown and both groups and on all three
    pooled, its paired difference against `reference` (`paired`: planner -> `paired_difference`),
    then the paper's rows."""
    paired = paired or {}
    lines = ["| Method | Privileged | DoF | " + " | ".join(f"{g} C_R [95 %]" for g in TABLE4_GROUPS)
             + f" | all three C_R [95 %] | minus `{reference}`, paired [95 %] |",
             "|---|---|---:|" + "---:|" * (len(TABLE4_GROUPS) + 2)]
    for planner, rows in results.items():
        cells = [f"{format_value(rows[g], 'completion_rate')} {format_interval(rows[g])}" if g in rows else "n/a"
                 for g in (*TABLE4_GROUPS, OVERALL)]
        d = paired.get(planner)
        cells.append("n/a" if d is None else f"{100 * d['difference']:+.1f} [{100 * d['ci95_low']:+.1f}, "
                     f"{100 * d['ci95_high']:+.1f}] ({d['paired_rounds']} rounds)")
        privileged = any(s.get("privileged") for s in rows.values())
        lines.append(f"| `{planner}` (run here) | {'yes' if privileged else 'no'} | {degrees_of_freedom(planner)} | "
                     + " | ".join(cells) + " |")
    lines += ["", "Paired: C_R minus the reference's over the rounds both ran (same scenes), with its 95 % paired "
              "cluster-bootstrap interval.", "",
              "Reported in the paper (real robot; **not run here**):", "",
              "| Method | Stacked | Unknown | DoF | C_R |", "|---|---|---|---:|---:|"]
    lines += [f"| {m} | {'yes' if s else '-'} | {'yes' if u else '-'} | {d} | {100 * c:.1f} % |" for m, s, u, d, c in PAPER_TABLE4]
    title = f"# Table IV — profile `{chosen.name}`, seed offset {seed_offset}{_weights_clause(grasp_weights)}"
    return title + "\n\n" + "\n".join(lines) + "\n"


def _group_rounds(folder: RunFolder, names: Sequence[str]) -> list[RoundRecord]:
    """The finished rounds of a run folder in the groups `names`."""
    return [r for r in folder.finished_rounds() if r.scenario in names]


def pooled_summaries(folder: RunFolder, rounds: Sequence[RoundRecord], names: Sequence[str]) -> dict[str, dict]:
    """A run folder's metrics over `rounds` (its rounds in the groups `names`) per group, in the
    order of `names`, and over them all (OVERALL)."""
    done = {r.key for r in rounds}
    attempts = [a for a in folder.attempts() if (a.scenario, a.round) in done]
    by_scenario = metrics.summarize_by_scenario(attempts, rounds)
    return {g: by_scenario[g] for g in [*names, OVERALL] if g in by_scenario}


def write_table4(out: Path, planners: Sequence[str], chosen: Profile, seed_offset: int = 0, workers: int = 1,
                 config: HarnessConfig = HarnessConfig(), progress: bool = True,
                 scenario_file: Path | None = None, executor: str = "local",
                 ray_address: str | None = None) -> dict[str, dict[str, dict]]:
    """Runs every planner on Table IV's groups; writes table4.md, table4.csv, table4.json (planner ->
    group -> metrics, OVERALL the three pooled; `_paired`: each planner minus `ss-argnet`, or the
    first planner, over the rounds both ran), and the collision ablation's report from the same
    rounds for every planner that ran beside its `-no-cf` ablation."""
    scenarios = groups(TABLE4_GROUPS, chosen, seed_offset, scenario_file)
    run_planners(planners, scenarios, out, workers, config, progress, executor, ray_address)
    out = Path(out)
    folders = {p: RunFolder(out / "runs" / p) for p in planners}
    rounds = {p: _group_rounds(f, TABLE4_GROUPS) for p, f in folders.items()}
    results = {p: pooled_summaries(f, rounds[p], TABLE4_GROUPS) for p, f in folders.items()}
    reference = "ss-argnet" if "ss-argnet" in planners else planners[0]
    paired = {p: paired_difference(rounds[p], rounds[reference]) for p in planners if p != reference}
    text = table4_markdown(results, chosen, seed_offset, paired, reference, config.grasp_weights)
    (out / "table4.md").write_text(text)
    (out / "table4.csv").write_text(_csv([_csv_row(g, s, planner=p) for p, rows in results.items()
                                          for g, s in rows.items()]))
    (out / "table4.json").write_text(json.dumps(
        results | {"_paired": {"reference": reference, "planners": paired},
                   "_provenance": _provenance(chosen, seed_offset, planners, config.grasp_weights)}, indent=1))
    completion_bars(results, out / "table4.png", f"Table IV groups ({chosen.name} profile)")
    for with_cf in planners:  # an ablation's rounds are among these: collision_ablation[_<planner>].*
        if f"{with_cf}-no-cf" in planners:
            stem = "collision_ablation" if with_cf == "ss-argnet" else f"collision_ablation_{with_cf}"
            collision_ablation_report(out, chosen, seed_offset, (with_cf, f"{with_cf}-no-cf"), stem,
                                      config.grasp_weights)
    return results


def paired_difference(with_rounds: Sequence[RoundRecord], without_rounds: Sequence[RoundRecord],
                      resamples: int = 2000, seed: int = 0) -> dict[str, float]:
    """C_R with minus C_R without over the same scenes, and its 95 % paired cluster-bootstrap
    interval (rounds resampled together, each arm's ratio of sums recomputed). Rounds pair by group,
    round index and seed, so rounds pooled from several seed offsets pair with their own scenes;
    ConfigError if a pair's objects or recorded piles differ."""
    keyed = {r.scene_key: r for r in without_rounds}
    pairs = [(r, keyed[r.scene_key]) for r in with_rounds if r.scene_key in keyed]
    for r, other in pairs:
        if (why := r.scene_mismatch(other)) is not None:
            raise ConfigError(f"{r.scenario} round {r.round} (seed {r.seed}) of {other.planner} holds {why} than "
                              f"that of {r.planner}: pair runs made from the same scenes")
    if not pairs:
        raise ConfigError("no round was run by both planners; run the ablation on the same groups and seeds")
    a = np.array([[r.successes, r.attempts] for r, _ in pairs], float)
    b = np.array([[r.successes, r.attempts] for _, r in pairs], float)

    def difference(index: np.ndarray) -> float:
        return float(a[index, 0].sum() / a[index, 1].sum() - b[index, 0].sum() / b[index, 1].sum())

    rng = seeding.rng(Stream.BOOTSTRAP, seed, len(pairs))
    draws = [difference(rng.integers(len(pairs), size=len(pairs))) for _ in range(resamples)]
    return {"difference": difference(np.arange(len(pairs))), "ci95_low": float(np.percentile(draws, 2.5)),
            "ci95_high": float(np.percentile(draws, 97.5)), "paired_rounds": len(pairs)}


def write_collision_ablation(out: Path, chosen: Profile, seed_offset: int = 0, workers: int = 1,
                             planners: tuple[str, str] = ("ss-argnet", "ss-argnet-no-cf"),
                             config: HarnessConfig = HarnessConfig(), progress: bool = True,
                             scenario_file: Path | None = None, executor: str = "local",
                             ray_address: str | None = None) -> dict[str, Any]:
    """With and without the collision-free strategy on the stacked groups: collision_ablation.md/.json."""
    scenarios = groups(STACKED_GROUPS, chosen, seed_offset, scenario_file)
    run_planners(planners, scenarios, out, workers, config, progress, executor, ray_address)
    return collision_ablation_report(out, chosen, seed_offset, planners, grasp_weights=config.grasp_weights)


def collision_ablation_report(out: Path, chosen: Profile, seed_offset: int,
                              planners: tuple[str, str] = ("ss-argnet", "ss-argnet-no-cf"),
                              stem: str = "collision_ablation", grasp_weights: str | None = None) -> dict[str, Any]:
    """`stem`.md/.json/.png from the planners' run folders under `out/runs` (a collision-ablation
    or a Table IV bench): their stacked groups' rounds, whatever else they hold."""
    folders = {p: RunFolder(Path(out) / "runs" / p) for p in planners}
    rounds = {p: _group_rounds(f, STACKED_GROUPS) for p, f in folders.items()}
    by_planner = {p: pooled_summaries(f, rounds[p], STACKED_GROUPS) for p, f in folders.items()}
    paired = paired_difference(rounds[planners[0]], rounds[planners[1]])
    lines = ["| Planner | group | C_R [95 %] | Collisions / attempt | Attempts with a collision | Disturbance (mm) "
             "| Aimed at the highest object (success) | at a lower one (success) | at one carrying another (success) "
             "| Pile: on others / carrying |",
             "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for p in planners:
        for g, s in by_planner[p].items():
            lines.append(f"| `{p}` | {g} | {format_value(s, 'completion_rate')} {format_interval(s)} | "
                         f"{format_value(s, 'collisions_per_attempt', 2, 1.0, '')} | {format_value(s, 'collision_attempt_fraction')} | "
                         f"{format_value(s, 'mean_disturbance_m', 1, 1000.0, '')} | "
                         f"{format_value(s, 'highest_target_fraction')} ({format_value(s, 'success_rate_highest_target')}) | "
                         f"{format_value(s, 'lower_target_fraction')} ({format_value(s, 'success_rate_lower_target')}) | "
                         f"{format_value(s, 'loaded_target_fraction')} ({format_value(s, 'success_rate_loaded_target')}) | "
                         f"{format_value(s, 'pile_fraction_on_others', 0)} / {format_value(s, 'pile_fraction_carrying', 0)} |")
    text = (f"# Collision-free strategy ablation — profile `{chosen.name}`, seed offset {seed_offset}"
            f"{_weights_clause(grasp_weights)}\n\n"
            + "\n".join(lines) + f"\n\nPaired difference of C_R (`{planners[0]}` minus `{planners[1]}`, same scenes): "
            f"{100 * paired['difference']:+.1f} points, 95 % paired cluster bootstrap [{100 * paired['ci95_low']:+.1f}, "
            f"{100 * paired['ci95_high']:+.1f}] over {paired['paired_rounds']} rounds. Paper (Sec. V-D): "
            f"{100 * PAPER_ABLATION['ss-argnet']:.1f} % with, {100 * PAPER_ABLATION['ss-argnet-no-cf']:.1f} % without.\n"
            "\nColumns 7-9 are ground truth the harness records at each capture and no planner "
            "sees: the share of executed attempts aimed at the highest visible object, at a lower one, and at "
            "one with another object resting on it, each with its success rate (n/a for runs recorded before "
            "these fields). The last column is how stacked the piles were when their rounds began: the mean "
            "share of a pile's objects resting on others, and of those carrying another (n/a before it was "
            "recorded).\n")
    result = {"planners": list(planners), "paired_difference": paired, "by_planner": by_planner,
              "_provenance": _provenance(chosen, seed_offset, planners, grasp_weights)}
    out = Path(out)
    (out / f"{stem}.md").write_text(text)
    (out / f"{stem}.json").write_text(json.dumps(result, indent=1))
    completion_bars(by_planner, out / f"{stem}.png",
                    f"Collision-free strategy ablation ({chosen.name} profile)")
    return result
