"""Benchmark metrics from attempt and round records: completion rate (Eq. 17), declutter rate, CIs.

Attempt records are plain dicts (one JSONL line each) with at least:
    round (int), scenario (str), outcome (an `Outcome` value), planner_time_s (s),
    execution_time_s (s), collisions (int: contacts with non-target objects during the attempt),
    disturbance_m (m: displacement of the non-target objects over the attempt).
Round records are dicts with: round (int), scenario (str), n_objects (int, N_O of that scene),
    lost (int: objects knocked out of the workspace), cleared (bool: no object left at the end).
A round is identified by (scenario, round). Lost objects are counted per round, not as an
attempt outcome: an attempt that knocks a neighbour away still ends with its own outcome.

Counting rules:
    SG = attempts with outcome "success"; FG = every other attempt, "unreachable" included (the
    planner proposed that grasp and the robot would have had to try another one), and
    "physics_error" included (the attempt cleared nothing; it is also counted on its own).
    completion_rate = SG / (SG + FG). paper_completion_rate = N_O / (SG + FG) is Eq. 17 as printed;
    the two agree whenever every object is removed by a successful grasp (SG = N_O, true of every
    row of the paper's Table III); the paper's form overstates, even past 1, when objects are lost
    or left behind, so completion_rate is the one to compare planners on.
    declutter_rate = SG / N_O. Collision, disturbance and execution-time means are over executed
    attempts (all but "unreachable", where the robot did not move); planner time is over all.
    With nothing to divide by, rates and means are None and the 95% intervals are [0.0, 1.0].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from numbers import Integral, Real
from typing import Any

from ssargsim.outcomes import Outcome

Z_95 = 1.959964
"""Standard-normal quantile of a two-sided 95% interval."""

OVERALL = "overall"
"""Key of the all-scenarios entry returned by `summarize_by_scenario`."""


FAILURE_OUTCOMES = frozenset(outcome for outcome in Outcome if outcome is not Outcome.SUCCESS)
"""Outcomes counted in FG."""

NOT_EXECUTED_OUTCOMES = frozenset({Outcome.UNREACHABLE})
"""Outcomes where the robot did not move: left out of collision, disturbance, execution means."""

ATTEMPT_KEYS = (
    "round",
    "scenario",
    "outcome",
    "planner_time_s",
    "execution_time_s",
    "collisions",
    "disturbance_m",
)
ROUND_KEYS = ("round", "scenario", "n_objects", "lost", "cleared")


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval (lo, hi) of a binomial proportion; n = 0 gives (0.0, 1.0)."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"wilson_interval needs 0 <= successes <= n, got {successes} of {n}.")
    if not z > 0.0:
        raise ValueError(f"z must be a positive normal quantile (1.959964 for 95%), got {z}.")
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)


def summarize(
    attempts: Sequence[Mapping[str, Any]], rounds: Sequence[Mapping[str, Any]]
) -> dict[str, Any]:
    """JSON-serialisable metrics of all given attempts over all given rounds (see module doc)."""
    checked_rounds = _check_rounds(rounds)
    checked_attempts = _check_attempts(attempts, checked_rounds)
    n_objects = sum(int(record["n_objects"]) for record in checked_rounds.values())
    outcomes = {outcome.value: 0 for outcome in Outcome}
    for record in checked_attempts:
        outcomes[Outcome(record["outcome"]).value] += 1
    successes = outcomes[Outcome.SUCCESS.value]
    n_attempts = len(checked_attempts)
    if successes > n_objects:
        raise ValueError(
            f"{successes} successful grasps but only {n_objects} objects in the rounds given; pass "
            "the round records of every round the attempts belong to, with the right n_objects."
        )
    executed = [r for r in checked_attempts if Outcome(r["outcome"]) not in NOT_EXECUTED_OUTCOMES]
    return {
        "rounds": len(checked_rounds),
        "rounds_cleared": sum(bool(record["cleared"]) for record in checked_rounds.values()),
        "n_objects": n_objects,
        "attempts": n_attempts,
        "executed_attempts": len(executed),
        "successes": successes,
        "failures": n_attempts - successes,
        "completion_rate": _ratio(successes, n_attempts),
        "paper_completion_rate": _ratio(n_objects, n_attempts),  # Eq. 17
        "declutter_rate": _ratio(successes, n_objects),
        "completion_rate_ci95": list(wilson_interval(successes, n_attempts)),
        "declutter_rate_ci95": list(wilson_interval(successes, n_objects)),
        "outcomes": outcomes,
        "lost": sum(int(record["lost"]) for record in checked_rounds.values()),
        "collisions_per_attempt": _mean([int(r["collisions"]) for r in executed]),
        "collision_attempt_fraction": _mean([float(r["collisions"] > 0) for r in executed]),
        "mean_disturbance_m": _mean([r["disturbance_m"] for r in executed]),
        "mean_planner_time_s": _mean([r["planner_time_s"] for r in checked_attempts]),
        "mean_execution_time_s": _mean([r["execution_time_s"] for r in executed]),
    }


def summarize_rounds(
    attempts: Sequence[Mapping[str, Any]], rounds: Sequence[Mapping[str, Any]]
) -> list[dict[str, Any]]:
    """`summarize` of each round on its own, in round-record order, with its scenario and round."""
    checked_rounds = _check_rounds(rounds)
    checked_attempts = _check_attempts(attempts, checked_rounds)
    per_round = []
    for key, record in checked_rounds.items():
        own = [attempt for attempt in checked_attempts if _round_key(attempt) == key]
        per_round.append({"scenario": key[0], "round": key[1], **summarize(own, [record])})
    return per_round


def summarize_by_scenario(
    attempts: Sequence[Mapping[str, Any]], rounds: Sequence[Mapping[str, Any]]
) -> dict[str, dict[str, Any]]:
    """`summarize` per scenario, in order of first appearance, then all of them under OVERALL."""
    checked_rounds = _check_rounds(rounds)
    checked_attempts = _check_attempts(attempts, checked_rounds)
    scenarios = list(dict.fromkeys(key[0] for key in checked_rounds))
    if OVERALL in scenarios:
        raise ValueError(
            f"a scenario is named {OVERALL!r}, which is reserved for the all-scenarios entry; "
            "rename that scenario."
        )
    summaries = {
        scenario: summarize(
            [a for a in checked_attempts if a["scenario"] == scenario],
            [r for key, r in checked_rounds.items() if key[0] == scenario],
        )
        for scenario in scenarios
    }
    summaries[OVERALL] = summarize(checked_attempts, list(checked_rounds.values()))
    return summaries


def markdown_table(summaries: Mapping[str, Mapping[str, Any]]) -> str:
    """Markdown table laid out like the paper's Table III, one row per entry, OVERALL last."""
    header = (
        "| Objects / Scene | Rounds | N_O | SG+FG | FG | C_R = SG/(SG+FG) [95% CI] "
        "| N_O/(SG+FG) (Eq. 17) | DR = SG/N_O | Collisions / attempt |"
    )
    lines = [header, "|" + "|".join(["---"] + ["---:"] * 8) + "|"]
    names = [name for name in summaries if name != OVERALL]
    if OVERALL in summaries:
        names.append(OVERALL)
    for name in names:
        summary = summaries[name]
        lo, hi = summary["completion_rate_ci95"]
        completion = f"{_percent(summary['completion_rate'])} [{lo * 100:.1f}, {hi * 100:.1f}]"
        collisions = summary["collisions_per_attempt"]
        cells = [
            name,
            str(summary["rounds"]),
            str(summary["n_objects"]),
            str(summary["attempts"]),
            str(summary["failures"]),
            completion,
            _percent(summary["paper_completion_rate"]),
            _percent(summary["declutter_rate"]),
            "n/a" if collisions is None else f"{collisions:.2f}",
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _round_key(record: Mapping[str, Any]) -> tuple[str, int]:
    return record["scenario"], int(record["round"])


def _check_rounds(
    rounds: Sequence[Mapping[str, Any]],
) -> dict[tuple[str, int], Mapping[str, Any]]:
    checked: dict[tuple[str, int], Mapping[str, Any]] = {}
    for index, record in enumerate(rounds):
        _require_keys(record, ROUND_KEYS, f"round record {index}")
        _require_count(record, "round", f"round record {index}")
        _require_count(record, "n_objects", f"round record {index}")
        _require_count(record, "lost", f"round record {index}")
        _require_scenario(record, f"round record {index}")
        if record["cleared"] not in (True, False):
            raise ValueError(
                f"round record {index} has cleared={record['cleared']!r}; record true or false."
            )
        key = _round_key(record)
        if key in checked:
            raise ValueError(
                f"round record {index} repeats scenario {key[0]!r} round {key[1]}; give each round "
                "one record."
            )
        checked[key] = record
    return checked


def _check_attempts(
    attempts: Sequence[Mapping[str, Any]], rounds: Mapping[tuple[str, int], Mapping[str, Any]]
) -> list[Mapping[str, Any]]:
    for index, record in enumerate(attempts):
        where = f"attempt record {index}"
        _require_keys(record, ATTEMPT_KEYS, where)
        try:
            Outcome(record["outcome"])
        except ValueError:
            names = [outcome.value for outcome in Outcome]
            raise ValueError(
                f"{where} has outcome {record['outcome']!r}; use one of {names}."
            ) from None
        _require_count(record, "round", where)
        _require_scenario(record, where)
        _require_count(record, "collisions", where)
        for key in ("planner_time_s", "execution_time_s", "disturbance_m"):
            value = record[key]
            if isinstance(value, bool) or not isinstance(value, Real) or not (
                math.isfinite(value) and value >= 0.0
            ):
                raise ValueError(f"{where} has {key}={value!r}; record a finite number >= 0.")
        if _round_key(record) not in rounds:
            raise ValueError(
                f"{where} belongs to scenario {record['scenario']!r} round {record['round']}, "
                "which has no round record; pass the round records of every round attempted."
            )
    return list(attempts)


def _require_keys(record: Mapping[str, Any], keys: Sequence[str], where: str) -> None:
    missing = [key for key in keys if key not in record]
    if missing:
        raise ValueError(f"{where} lacks {missing}; every such record needs {list(keys)}.")


def _require_count(record: Mapping[str, Any], key: str, where: str) -> None:
    value = record[key]
    if isinstance(value, bool) or not isinstance(value, Integral) or value < 0:
        raise ValueError(f"{where} has {key}={value!r}; record a whole number >= 0.")


def _require_scenario(record: Mapping[str, Any], where: str) -> None:
    if not isinstance(record["scenario"], str) or not record["scenario"]:
        raise ValueError(f"{where} has scenario={record['scenario']!r}; record a non-empty name.")


def _ratio(numerator: int, denominator: int) -> float | None:
    return numerator / denominator if denominator else None


def _mean(values: Sequence[float]) -> float | None:
    return float(math.fsum(values) / len(values)) if values else None


def _percent(value: float | None) -> str:
    return "n/a" if value is None else f"{value * 100:.1f}%"
