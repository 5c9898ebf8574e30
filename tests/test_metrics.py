"""Tests of the benchmark metrics against the paper's Table III and hand-computed intervals."""

from __future__ import annotations

import json
from itertools import cycle
from typing import Any

import pytest

from ssargsim.bench.metrics import (
    FAILURE_OUTCOMES,
    OVERALL,
    Outcome,
    markdown_table,
    summarize,
    summarize_by_scenario,
    summarize_rounds,
    wilson_interval,
)

SIMILAR_OBJECTS_PER_ROUND = [8, 8, 8, 10, 10, 10, 12, 12, 12]  # Sec. V: scenes of 8, 10, 12
ADVERSARIAL_OBJECTS_PER_ROUND = [3, 3, 3, 4, 4, 4, 5, 5, 5]  # Sec. V: scenes of 3, 4, 5

# Table III: scenario -> (objects per round, SG + FG, FG, printed completion rate)
TABLE_III = {
    "similar_adjacent": (SIMILAR_OBJECTS_PER_ROUND, 97, 7, 0.928),
    "similar_stacked": (SIMILAR_OBJECTS_PER_ROUND, 103, 13, 0.874),
    "unknown_adjacent": (SIMILAR_OBJECTS_PER_ROUND, 101, 11, 0.891),
    "unknown_stacked": (SIMILAR_OBJECTS_PER_ROUND, 106, 16, 0.849),
    "adversarial_adjacent": (ADVERSARIAL_OBJECTS_PER_ROUND, 39, 3, 0.923),
}


def _attempt(scenario: str, round_index: int, outcome: str, **overrides: Any) -> dict[str, Any]:
    record = {
        "round": round_index,
        "scenario": scenario,
        "outcome": outcome,
        "planner_time_s": 0.5,
        "execution_time_s": 4.0,
        "collisions": 0,
        "disturbance_m": 0.0,
    }
    record.update(overrides)
    return record


def _round(scenario: str, round_index: int, n_objects: int, **overrides: Any) -> dict[str, Any]:
    record = {
        "round": round_index,
        "scenario": scenario,
        "n_objects": n_objects,
        "lost": 0,
        "cleared": True,
    }
    record.update(overrides)
    return record


def _table_iii_records(scenario: str) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rounds that clear every object by grasping, with Table III's failures spread over them."""
    per_round, total, failures, _ = TABLE_III[scenario]
    rounds = [_round(scenario, i, n) for i, n in enumerate(per_round)]
    failure_kinds = cycle(sorted(outcome.value for outcome in FAILURE_OUTCOMES))
    attempts = []
    for i, n in enumerate(per_round):
        attempts += [_attempt(scenario, i, Outcome.SUCCESS.value) for _ in range(n)]
    for k in range(failures):
        attempts.append(_attempt(scenario, k % len(per_round), next(failure_kinds)))
    assert len(attempts) == total
    return attempts, rounds


def _all_table_iii_records() -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    attempts: list[dict[str, Any]] = []
    rounds: list[dict[str, Any]] = []
    for scenario in TABLE_III:
        a, r = _table_iii_records(scenario)
        attempts += a
        rounds += r
    return attempts, rounds


@pytest.mark.parametrize("scenario", list(TABLE_III))
def test_completion_rate_reproduces_table_iii(scenario: str) -> None:
    per_round, total, failures, printed = TABLE_III[scenario]
    summary = summarize(*_table_iii_records(scenario))
    n_objects = sum(per_round)
    assert summary["n_objects"] == n_objects
    assert summary["attempts"] == total
    assert summary["failures"] == failures
    assert summary["successes"] == total - failures == n_objects
    assert summary["rounds"] == 9
    assert summary["paper_completion_rate"] == pytest.approx(n_objects / total)
    assert summary["completion_rate"] == pytest.approx(n_objects / total)
    assert round(summary["paper_completion_rate"], 3) == pytest.approx(printed)
    assert summary["declutter_rate"] == pytest.approx(1.0)


def test_similar_adjacent_values() -> None:
    summary = summarize(*_table_iii_records("similar_adjacent"))
    assert summary["paper_completion_rate"] == pytest.approx(0.9278, abs=1e-4)
    lo, hi = summary["completion_rate_ci95"]
    assert lo < 90 / 97 < hi
    assert (lo, hi) == pytest.approx(wilson_interval(90, 97))
    assert summary["declutter_rate_ci95"] == pytest.approx(list(wilson_interval(90, 90)))


def test_wilson_interval_hand_computed() -> None:
    assert wilson_interval(9, 10) == pytest.approx((0.5958, 0.9821), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    # 0/n: lo = 0, hi = z^2 / (n + z^2)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 3.841459 / 13.841459), abs=1e-6)
    assert wilson_interval(10, 10) == pytest.approx((1.0 - 3.841459 / 13.841459, 1.0), abs=1e-6)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)


def test_wilson_interval_is_symmetric_and_narrows_with_n() -> None:
    lo, hi = wilson_interval(90, 97)
    lo_c, hi_c = wilson_interval(7, 97)
    assert lo == pytest.approx(1.0 - hi_c)
    assert hi == pytest.approx(1.0 - lo_c)
    assert wilson_interval(900, 970)[1] - wilson_interval(900, 970)[0] < hi - lo


@pytest.mark.parametrize("args", [(11, 10), (-1, 10), (1, -1)])
def test_wilson_interval_rejects_impossible_counts(args: tuple[int, int]) -> None:
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(*args)


def test_wilson_interval_rejects_non_positive_z() -> None:
    with pytest.raises(ValueError, match="z"):
        wilson_interval(1, 2, z=0.0)


def test_outcome_counts_and_unreachable_is_a_failure() -> None:
    rounds = [_round("s", 0, 3, lost=1, cleared=False)]
    attempts = [
        _attempt("s", 0, "success", collisions=2, disturbance_m=0.02, execution_time_s=5.0),
        _attempt("s", 0, "success", collisions=0, disturbance_m=0.0, execution_time_s=3.0),
        _attempt("s", 0, "missed", collisions=1, disturbance_m=0.01, execution_time_s=4.0),
        _attempt("s", 0, "multi_pick", collisions=0, disturbance_m=0.03, execution_time_s=4.0),
        _attempt(
            "s", 0, "unreachable", collisions=0, disturbance_m=0.0, execution_time_s=0.0,
            planner_time_s=1.5,
        ),
    ]
    summary = summarize(attempts, rounds)
    assert summary["outcomes"] == {
        "success": 2,
        "missed": 1,
        "slipped": 0,
        "multi_pick": 1,
        "unreachable": 1,
        "physics_error": 0,
    }
    assert summary["attempts"] == 5
    assert summary["failures"] == 3
    assert summary["executed_attempts"] == 4
    assert summary["completion_rate"] == pytest.approx(2 / 5)
    assert summary["paper_completion_rate"] == pytest.approx(3 / 5)
    assert summary["declutter_rate"] == pytest.approx(2 / 3)
    assert summary["lost"] == 1
    assert summary["rounds_cleared"] == 0
    # means over executed attempts (unreachable left out), planner time over all attempts
    assert summary["collisions_per_attempt"] == pytest.approx(3 / 4)
    assert summary["collision_attempt_fraction"] == pytest.approx(2 / 4)
    assert summary["mean_disturbance_m"] == pytest.approx(0.06 / 4)
    assert summary["mean_execution_time_s"] == pytest.approx(16.0 / 4)
    assert summary["mean_planner_time_s"] == pytest.approx((4 * 0.5 + 1.5) / 5)


def test_summary_has_the_documented_keys_and_is_json_serialisable() -> None:
    summary = summarize(*_table_iii_records("unknown_stacked"))
    expected = {
        "n_objects", "attempts", "successes", "failures", "completion_rate",
        "paper_completion_rate", "declutter_rate", "completion_rate_ci95", "declutter_rate_ci95",
        "outcomes", "lost", "collisions_per_attempt", "collision_attempt_fraction",
        "mean_disturbance_m", "mean_planner_time_s", "mean_execution_time_s", "rounds",
    }
    assert expected <= set(summary)
    assert json.loads(json.dumps(summary)) == summary


def test_summarize_by_scenario_groups_and_adds_overall() -> None:
    attempts, rounds = _all_table_iii_records()
    by_scenario = summarize_by_scenario(attempts, rounds)
    assert list(by_scenario) == [*TABLE_III, OVERALL]
    for scenario, (per_round, total, failures, _) in TABLE_III.items():
        assert by_scenario[scenario]["n_objects"] == sum(per_round)
        assert by_scenario[scenario]["attempts"] == total
        assert by_scenario[scenario]["failures"] == failures
    overall = by_scenario[OVERALL]
    assert overall["n_objects"] == 4 * 90 + 36
    assert overall["attempts"] == 97 + 103 + 101 + 106 + 39
    assert overall["failures"] == 7 + 13 + 11 + 16 + 3
    assert overall["rounds"] == 45
    assert sum(overall["outcomes"].values()) == overall["attempts"]


def test_round_numbers_may_repeat_across_scenarios() -> None:
    rounds = [_round("a", 0, 2), _round("b", 0, 1)]
    attempts = [_attempt("a", 0, "success"), _attempt("b", 0, "missed")]
    by_scenario = summarize_by_scenario(attempts, rounds)
    assert by_scenario["a"]["completion_rate"] == 1.0
    assert by_scenario["b"]["completion_rate"] == 0.0
    assert by_scenario[OVERALL]["n_objects"] == 3


def test_summarize_rounds_gives_one_entry_per_round() -> None:
    attempts, rounds = _table_iii_records("similar_adjacent")
    per_round = summarize_rounds(attempts, rounds)
    assert [(r["scenario"], r["round"]) for r in per_round] == [
        ("similar_adjacent", i) for i in range(9)
    ]
    assert [r["n_objects"] for r in per_round] == SIMILAR_OBJECTS_PER_ROUND
    assert sum(r["attempts"] for r in per_round) == 97
    assert sum(r["failures"] for r in per_round) == 7


def test_empty_input_gives_zeros_and_none() -> None:
    summary = summarize([], [])
    for key in ("n_objects", "attempts", "successes", "failures", "lost", "rounds"):
        assert summary[key] == 0
    for key in (
        "completion_rate", "paper_completion_rate", "declutter_rate", "collisions_per_attempt",
        "collision_attempt_fraction", "mean_disturbance_m", "mean_planner_time_s",
        "mean_execution_time_s",
    ):
        assert summary[key] is None
    assert summary["completion_rate_ci95"] == [0.0, 1.0]
    assert summary["declutter_rate_ci95"] == [0.0, 1.0]
    assert set(summary["outcomes"].values()) == {0}
    assert summarize_by_scenario([], []) == {OVERALL: summary}
    assert "n/a" in markdown_table({OVERALL: summary})


def test_round_without_attempts_counts_its_objects() -> None:
    summary = summarize([], [_round("s", 0, 4, cleared=False)])
    assert summary["n_objects"] == 4
    assert summary["declutter_rate"] == 0.0
    assert summary["completion_rate"] is None


def test_markdown_table_layout() -> None:
    table = markdown_table(summarize_by_scenario(*_all_table_iii_records()))
    lines = table.strip().splitlines()
    assert len(lines) == 2 + len(TABLE_III) + 1
    assert "N_O" in lines[0] and "SG+FG" in lines[0] and "FG" in lines[0]
    assert lines[-1].startswith(f"| {OVERALL} |")
    similar_adjacent = next(line for line in lines if line.startswith("| similar_adjacent |"))
    cells = [cell.strip() for cell in similar_adjacent.strip("|").split("|")]
    assert cells[1:5] == ["9", "90", "97", "7"]
    assert cells[5].startswith("92.8% [")
    assert cells[6] == "92.8%"
    assert cells[7] == "100.0%"
    assert cells[8] == "0.00"
    assert all(line.count("|") == lines[0].count("|") for line in lines)


@pytest.mark.parametrize(
    ("attempt_overrides", "match"),
    [
        ({"outcome": "exploded"}, "outcome"),
        ({"collisions": -1}, "collisions"),
        ({"collisions": 1.5}, "collisions"),
        ({"planner_time_s": float("nan")}, "planner_time_s"),
        ({"disturbance_m": -0.1}, "disturbance_m"),
        ({"round": 3}, "no round record"),
        ({"scenario": ""}, "scenario"),
    ],
)
def test_bad_attempt_records_are_rejected(attempt_overrides: dict[str, Any], match: str) -> None:
    record = {**_attempt("s", 0, "success"), **attempt_overrides}
    with pytest.raises(ValueError, match=match):
        summarize([record], [_round("s", 0, 1)])


def test_missing_keys_are_named() -> None:
    record = _attempt("s", 0, "success")
    del record["disturbance_m"]
    with pytest.raises(ValueError, match="disturbance_m"):
        summarize([record], [_round("s", 0, 1)])
    round_record = _round("s", 0, 1)
    del round_record["n_objects"]
    with pytest.raises(ValueError, match="n_objects"):
        summarize([], [round_record])


def test_inconsistent_rounds_are_rejected() -> None:
    with pytest.raises(ValueError, match="repeats"):
        summarize([], [_round("s", 0, 1), _round("s", 0, 2)])
    with pytest.raises(ValueError, match="only 1 objects"):
        summarize(
            [_attempt("s", 0, "success"), _attempt("s", 0, "success")], [_round("s", 0, 1)]
        )
    with pytest.raises(ValueError, match="cleared"):
        summarize([], [_round("s", 0, 1, cleared="yes")])
    with pytest.raises(ValueError, match="reserved"):
        summarize_by_scenario([], [_round(OVERALL, 0, 1)])


def test_outcome_values_and_failure_set() -> None:
    assert [o.value for o in Outcome] == [
        "success", "missed", "slipped", "multi_pick", "unreachable", "physics_error",
    ]
    assert Outcome.SUCCESS not in FAILURE_OUTCOMES
    assert Outcome.UNREACHABLE in FAILURE_OUTCOMES
    assert len(FAILURE_OUTCOMES) == len(Outcome) - 1
    assert Outcome("multi_pick") == "multi_pick"


def test_outcome_members_are_accepted_like_their_strings() -> None:
    rounds = [_round("s", 0, 2)]
    as_strings = [_attempt("s", 0, "success"), _attempt("s", 0, "slipped")]
    as_members = [_attempt("s", 0, Outcome.SUCCESS), _attempt("s", 0, Outcome.SLIPPED)]
    assert summarize(as_members, rounds) == summarize(as_strings, rounds)
