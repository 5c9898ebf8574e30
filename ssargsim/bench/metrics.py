"""Benchmark metrics from attempt and round records: completion and declutter rates, intervals.

Counting rules (every planner alike):
    An attempt is one planning cycle started while objects remained in play. SG = attempts
    with outcome `success`; FG = every other attempt: `missed`, `slipped`, `multi_pick`,
    `transport_failed`, `physics_error`, and the cycles where the robot never moved,
    `unreachable` (the plan had candidates, the IK reached none) and `no_grasp` (empty plan,
    not a list of grasps, or the planner raised). Giving up is never free.
    The harness tries a plan's ranked candidates, best first, up to `max_candidates`, until one
    is reachable, as a real system checks IK before moving; the skipped ones are counted
    (`candidates_skipped`) but are not attempts.

    completion_rate  C_R = SG / (SG + FG): the headline, the fraction of grasp attempts that
                     removed an object. It cannot be raised by giving up or by losing objects.
    paper_completion_rate  N_O / (SG + FG): Eq. 17 as printed in the paper. It equals C_R when
                     every object is removed by a successful grasp (true of every row of the
                     paper's Table III); it overstates, past 1 even, when objects are lost,
                     multi-picked or left behind, so it is reported beside C_R, not instead.
    declutter_rate   DR = SG / N_O: objects removed by successful grasps; lost objects and objects
                     left on the table count against it.
    lost             objects pushed out of the work area or off the table (never in the bin).

Intervals: attempts of one round share a scene and are not independent, so the 95 % interval of
each rate is a seeded cluster bootstrap over rounds (rounds resampled with replacement, the
ratio of sums recomputed, percentiles 2.5 and 97.5); with fewer than two rounds it is
[0, 1]. The Wilson interval, which treats attempts as independent, is given beside it.
Collision, disturbance and execution-time means are over executed attempts; planning time over
all attempts. The response time (median, p95) and each stage's share of it are over the attempts
whose planner reported stage times (`AttemptRecord.response_timing_s`). With nothing to divide
by, rates and means are None.

How the fingers met the target in the `missed` attempts (`missed_grip`, from the grip the
executor records when the close ends; None for runs that did not record it):
    pinched            both fingers pressed on the target across the jaws, and it was not lifted
                       (it slid out);
    came_down_on_it    not pinched, and the robot touched it on the way down or before closing
                       (fingers landing on it, or pushing it away);
    grazed             not pinched, untouched until the close, which ended with a finger on it
                       (an off-centre close, or tips closing on its top edge);
    closed_on_nothing  the robot never touched it: the fingers closed beside it or above it.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ssargsim import seeding
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.errors import MetricInputError
from ssargsim.outcomes import Outcome
from ssargsim.seeding import Stream

Z_95 = 1.959964
"""Standard-normal quantile of a two-sided 95% interval."""
BOOTSTRAP_SAMPLES = 2000
BOOTSTRAP_SEED = 0
OVERALL = "overall"
"""Key of the all-scenarios entry returned by `summarize_by_scenario`."""
HEADLINE = "completion_rate"
HEADLINE_NOTE = (
    "Headline: C_R = SG/(SG+FG), every planning cycle counted (no_grasp and unreachable included). "
    "Eq. 17 (N_O/(SG+FG)) is shown beside it; it overstates when objects are lost or left behind."
)


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval (lo, hi) of a binomial proportion; n = 0 gives (0.0, 1.0)."""
    if n < 0 or not 0 <= successes <= n:
        raise MetricInputError(f"wilson_interval needs 0 <= successes <= n, got {successes} of {n}.")
    if not z > 0.0:
        raise MetricInputError(f"z must be a positive normal quantile (1.959964 for 95%), got {z}.")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def cluster_bootstrap_interval(
    numerators: Sequence[float], denominators: Sequence[float], samples: int = BOOTSTRAP_SAMPLES,
    seed: int = BOOTSTRAP_SEED, level: float = 0.95,
) -> tuple[float, float]:
    """Percentile interval of sum(num)/sum(den) when whole clusters (rounds) are resampled.

    One entry per round; resamples whose denominator is 0 are dropped. Fewer than two rounds,
    or no usable resample, give (0.0, 1.0). Seeded: same inputs, same interval.
    """
    num = np.asarray(numerators, dtype=float)
    den = np.asarray(denominators, dtype=float)
    if num.shape != den.shape or num.ndim != 1:
        raise MetricInputError(f"one numerator and one denominator per round, got {num.shape} and {den.shape}")
    if len(num) < 2 or den.sum() == 0:
        return 0.0, 1.0
    rng = seeding.rng(Stream.BOOTSTRAP, seed, len(num))
    index = rng.integers(0, len(num), size=(samples, len(num)))
    top, bottom = num[index].sum(axis=1), den[index].sum(axis=1)
    ratios = top[bottom > 0] / bottom[bottom > 0]
    if len(ratios) == 0:
        return 0.0, 1.0
    alpha = (1.0 - level) / 2.0
    lo, hi = np.quantile(ratios, [alpha, 1.0 - alpha])
    return float(lo), float(hi)


def summarize(attempts: Sequence[AttemptRecord], rounds: Sequence[RoundRecord]) -> dict[str, Any]:
    """JSON-serialisable metrics of the given attempts over the given rounds (see module doc)."""
    by_round = _check(attempts, rounds)
    n_objects = sum(r.n_objects for r in rounds)
    outcomes = {outcome.value: 0 for outcome in Outcome}
    for record in attempts:
        outcomes[record.outcome.value] += 1
    successes = outcomes[Outcome.SUCCESS.value]
    n_attempts = len(attempts)
    executed = [a for a in attempts if a.executed]
    per_round_sg = [sum(a.outcome is Outcome.SUCCESS for a in by_round[r.key]) for r in rounds]
    per_round_n = [len(by_round[r.key]) for r in rounds]
    per_round_objects = [r.n_objects for r in rounds]
    disturbances = [a.disturbance_m for a in executed if a.disturbance_m is not None]
    planning = [a.planning_time_s for a in attempts]
    timed = [a for a in attempts if "response" in a.response_timing_s]
    response = [a.response_timing_s["response"] for a in timed]
    return {
        "privileged": any(r.privileged for r in rounds) or any(a.privileged for a in attempts),
        "headline": HEADLINE,
        "rounds": len(rounds),
        "scene_options": {
            key: sorted({r.scene.get(key) for r in rounds if key in r.scene})
            for key in ("graspable_poses", "friction_scale", "stacking")
        },
        "rounds_cleared": sum(r.cleared for r in rounds),
        "n_objects": n_objects,
        "attempts": n_attempts,
        "executed_attempts": len(executed),
        "successes": successes,
        "failures": n_attempts - successes,
        "completion_rate": _ratio(successes, n_attempts),
        "completion_rate_ci95": list(cluster_bootstrap_interval(per_round_sg, per_round_n)),
        "completion_rate_wilson95": list(wilson_interval(successes, n_attempts)),
        "paper_completion_rate": _ratio(n_objects, n_attempts),  # Eq. 17
        "declutter_rate": _ratio(successes, n_objects),
        "declutter_rate_ci95": list(cluster_bootstrap_interval(per_round_sg, per_round_objects)),
        "lost": sum(len(r.lost) for r in rounds),
        "left_on_table": sum(len(r.remaining) for r in rounds),
        "binned_by_failure": sum(len(a.binned) for a in attempts if a.outcome is not Outcome.SUCCESS),
        "outcomes": outcomes,
        "candidates_skipped": sum(a.candidates_skipped for a in attempts),
        "physics_errors": outcomes[Outcome.PHYSICS_ERROR.value],
        "unsettled_attempts": sum(not a.settled for a in attempts),
        "collisions_per_attempt": _mean([a.collisions for a in executed]),
        "collision_attempt_fraction": _mean([float(a.collisions > 0) for a in executed]),
        "mean_disturbance_m": _mean(disturbances),
        **target_choice(executed),
        "missed_grip": missed_grip(executed),
        **pile_statistics(rounds),
        "mean_planning_time_s": _mean(planning),
        "median_planning_time_s": float(np.median(planning)) if planning else None,
        "mean_execution_time_s": _mean([a.execution_time_s for a in executed]),
        "response_time_median_s": _percentile(response, 50),
        "response_time_p95_s": _percentile(response, 95),
        "capture_time_median_s": _percentile([a.capture_time_s for a in executed], 50),
        "execution_time_median_s": _percentile([a.execution_time_s for a in executed], 50),
        "cycle_time_median_s": _percentile([a.capture_time_s + a.planning_time_s + a.execution_time_s for a in executed], 50),
        "torch_threads": sorted({r.torch_threads for r in rounds if r.torch_threads is not None}),
        "response_stage_share": {stage: _ratio(sum(a.response_timing_s.get(stage, 0.0) for a in timed), sum(response))
                                 for stage in sorted({k for a in timed for k in a.response_timing_s} - {"response"})},
    }


MISSED_GRIP_KINDS = ("pinched", "came_down_on_it", "grazed", "closed_on_nothing")
"""The kinds of `missed_grip` (module docstring), in their order of precedence."""


def missed_grip(executed: Sequence[AttemptRecord]) -> dict[str, int] | None:
    """Counts of the `missed` attempts by how the fingers met the target (MISSED_GRIP_KINDS),
    over those whose grip was recorded; None when none was."""
    recorded = [a for a in executed if a.outcome is Outcome.MISSED and a.fingers_pinching is not None]
    if not recorded:
        return None
    counts = dict.fromkeys(MISSED_GRIP_KINDS, 0)
    for record in recorded:
        counts[missed_grip_kind(record)] += 1
    return counts


def missed_grip_kind(record: AttemptRecord) -> str:
    """The MISSED_GRIP_KINDS entry of a `missed` attempt whose grip was recorded."""
    if record.fingers_pinching >= 2:
        return "pinched"
    if record.touched_before_close:
        return "came_down_on_it"
    return "grazed" if record.fingers_on_target else "closed_on_nothing"


def target_choice(executed: Sequence[AttemptRecord]) -> dict[str, float | int | None]:
    """Which objects the executed attempts went for, from the ground truth the harness records
    (`target_height_rank`, `target_load`; runs written before it have neither, and get None): the
    share aimed at the highest object and at an object carrying another, and the success rate of
    each kind. The collision-free strategy is meant to raise the first and lower the second."""
    ranked = [a for a in executed if a.target_height_rank is not None]
    highest = [a for a in ranked if a.target_height_rank == 0]
    lower = [a for a in ranked if a.target_height_rank > 0]
    loaded = [a for a in ranked if a.target_load]

    def success(records: Sequence[AttemptRecord]) -> float | None:
        return _mean([float(a.outcome is Outcome.SUCCESS) for a in records])

    return {
        "ranked_attempts": len(ranked),
        "highest_target_fraction": _ratio(len(highest), len(ranked)),
        "lower_target_fraction": _ratio(len(lower), len(ranked)),
        "loaded_target_fraction": _ratio(len(loaded), len(ranked)),
        "success_rate_highest_target": success(highest),
        "success_rate_lower_target": success(lower),
        "success_rate_loaded_target": success(loaded),
    }


def pile_statistics(rounds: Sequence[RoundRecord]) -> dict[str, float | None]:
    """How stacked the generated piles were at the start of their rounds (the scene statistics of
    `ssargsim.sim.scenes`): the mean share of a pile's objects resting on others and of those
    carrying another. None where no round recorded it (`carrying_others` is newer)."""
    stats = [(r.scene.get("stats") or {}, r.n_objects) for r in rounds]
    return {
        "pile_fraction_on_others": _mean([st["fraction_on_others"] for st, _ in stats if "fraction_on_others" in st]),
        "pile_fraction_carrying": _mean([st["carrying_others"] / n for st, n in stats if "carrying_others" in st and n]),
    }


def summarize_by_scenario(
    attempts: Sequence[AttemptRecord], rounds: Sequence[RoundRecord]
) -> dict[str, dict[str, Any]]:
    """`summarize` per scenario, in order of first appearance, then all of them under OVERALL."""
    _check(attempts, rounds)
    scenarios = list(dict.fromkeys(r.scenario for r in rounds))
    if OVERALL in scenarios:
        raise MetricInputError(
            f"a scenario is named {OVERALL!r}, which is reserved for the all-scenarios entry; rename it."
        )
    summaries = {
        name: summarize([a for a in attempts if a.scenario == name], [r for r in rounds if r.scenario == name])
        for name in scenarios
    }
    summaries[OVERALL] = summarize(attempts, rounds)
    return summaries


def summarize_by_object(attempts: Sequence[AttemptRecord], rounds: Sequence[RoundRecord]) -> dict[str, dict[str, Any]]:
    """Per object name: rounds it was in, successes, failed attempts aimed at it by outcome,
    and how often it was lost or left on the table; worst declutter rate first.

    Cycles that executed nothing (`no_grasp`, `unreachable`) have no target and are not here.
    """
    by_round = _check(attempts, rounds)
    table: dict[str, dict[str, Any]] = {}
    for r in rounds:
        for k, name in enumerate(r.objects, start=1):
            row = table.setdefault(name, {"rounds": 0, "successes": 0, "failures": {}, "lost": 0, "left_on_table": 0})
            row["rounds"] += 1
            row["lost"] += k in r.lost
            row["left_on_table"] += k in r.remaining
        for a in by_round[r.key]:
            if a.target is None:
                continue
            row = table[r.objects[a.target - 1]]
            if a.outcome is Outcome.SUCCESS:
                row["successes"] += 1
            else:
                row["failures"][a.outcome.value] = row["failures"].get(a.outcome.value, 0) + 1
    for row in table.values():
        row["declutter_rate"] = row["successes"] / row["rounds"]
    return dict(sorted(table.items(), key=lambda item: (item[1]["declutter_rate"], item[0])))


def object_table(by_object: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown table of `summarize_by_object`."""
    lines = ["| object | rounds | successes | DR | failed attempts aimed at it | lost | left on table |",
             "|---|---:|---:|---:|---|---:|---:|"]
    for name, row in by_object.items():
        failures = ", ".join(f"{k} {v}" for k, v in sorted(row["failures"].items())) or "-"
        lines.append(f"| {name} | {row['rounds']} | {row['successes']} | {_percent(row['declutter_rate'])} | "
                     f"{failures} | {row['lost']} | {row['left_on_table']} |")
    return "\n".join(lines) + "\n"


def markdown_table(summaries: Mapping[str, Mapping[str, Any]], planner: str | None = None) -> str:
    """Markdown table laid out like the paper's Table III, one row per entry, OVERALL last."""
    header = (
        "| Objects / Scene | Rounds | N_O | SG+FG | FG | C_R = SG/(SG+FG) [95% cluster bootstrap] | Wilson 95% "
        "| N_O/(SG+FG) (Eq. 17) | DR = SG/N_O | Lost | no_grasp | unreachable | Collisions / attempt |"
    )
    lines = [header, "|" + "|".join(["---"] + ["---:"] * 12) + "|"]
    names = [name for name in summaries if name != OVERALL] + ([OVERALL] if OVERALL in summaries else [])
    for name in names:
        s = summaries[name]
        lo, hi = s["completion_rate_ci95"]
        wlo, whi = s["completion_rate_wilson95"]
        collisions = s["collisions_per_attempt"]
        cells = [
            name, str(s["rounds"]), str(s["n_objects"]), str(s["attempts"]), str(s["failures"]),
            f"{_percent(s['completion_rate'])} " + (f"[{lo * 100:.1f}, {hi * 100:.1f}]" if s["rounds"] > 1 else "(1 round)"),
            f"[{wlo * 100:.1f}, {whi * 100:.1f}]",
            _percent(s["paper_completion_rate"]), _percent(s["declutter_rate"]), str(s["lost"]),
            str(s["outcomes"][Outcome.NO_GRASP.value]), str(s["outcomes"][Outcome.UNREACHABLE.value]),
            "n/a" if collisions is None else f"{collisions:.2f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    privileged = any(s.get("privileged") for s in summaries.values())
    who = f"Planner `{planner}`" if planner else "Planner"
    note = f"{who}: {'PRIVILEGED (sees ground truth or the simulator)' if privileged else 'not privileged'}. "
    return "\n".join(lines) + "\n\n" + note + HEADLINE_NOTE + "\n"


def _check(attempts: Sequence[AttemptRecord], rounds: Sequence[RoundRecord]) -> dict[tuple[str, int], list]:
    """Attempts grouped by round; MetricInputError if they do not fit the rounds."""
    by_round: dict[tuple[str, int], list[AttemptRecord]] = {}
    for r in rounds:
        if not isinstance(r, RoundRecord):
            raise MetricInputError(f"expected RoundRecord, got {type(r).__name__}; read records with RunFolder")
        if r.key in by_round:
            raise MetricInputError(f"scenario {r.scenario!r} round {r.round} has two round records; keep one.")
        by_round[r.key] = []
    for a in attempts:
        if not isinstance(a, AttemptRecord):
            raise MetricInputError(f"expected AttemptRecord, got {type(a).__name__}; read records with RunFolder")
        key = (a.scenario, a.round)
        if key not in by_round:
            raise MetricInputError(
                f"attempt {a.attempt} belongs to scenario {a.scenario!r} round {a.round}, which has no round "
                "record; pass the round records of every round attempted."
            )
        by_round[key].append(a)
    for r in rounds:
        own = by_round[r.key]
        sg = sum(a.outcome is Outcome.SUCCESS for a in own)
        if len(own) != r.attempts or sg != r.successes:
            raise MetricInputError(
                f"scenario {r.scenario!r} round {r.round}: the round record says {r.attempts} attempts and "
                f"{r.successes} successes, the attempt records {len(own)} and {sg}; the run folder is inconsistent."
            )
        if sg > r.n_objects:
            raise MetricInputError(
                f"scenario {r.scenario!r} round {r.round}: {sg} successes but only {r.n_objects} objects."
            )
    return by_round


def _ratio(numerator: int, denominator: int) -> float | None:
    return numerator / denominator if denominator else None


def _mean(values: Sequence[float]) -> float | None:
    return float(math.fsum(values) / len(values)) if values else None


def _percentile(values: Sequence[float], q: float) -> float | None:
    return float(np.percentile(values, q)) if values else None


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 100:.1f}%"
