"""The benchmark metrics and records: Table III counts, honest failures, lost objects, intervals."""

from __future__ import annotations

import json
from dataclasses import replace
from itertools import cycle

import numpy as np
import pytest

from ssargsim.bench.metrics import (
    OVERALL,
    cluster_bootstrap_interval,
    markdown_table,
    missed_grip,
    pile_statistics,
    summarize,
    summarize_by_scenario,
    target_choice,
    wilson_interval,
)
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.errors import MetricInputError, SsargsimError
from ssargsim.outcomes import NOT_EXECUTED, Outcome

PER_ROUND = [8, 8, 8, 10, 10, 10, 12, 12, 12]  # Sec. V: scenes of 8, 10, 12
ADVERSARIAL_PER_ROUND = [3, 3, 3, 4, 4, 4, 5, 5, 5]

# Table III: scenario -> (objects per round, SG + FG, FG, printed completion rate)
TABLE_III = {
    "similar_adjacent": (PER_ROUND, 97, 7, 0.928),
    "similar_stacked": (PER_ROUND, 103, 13, 0.874),
    "unknown_adjacent": (PER_ROUND, 101, 11, 0.891),
    "unknown_stacked": (PER_ROUND, 106, 16, 0.849),
    "adversarial_adjacent": (ADVERSARIAL_PER_ROUND, 39, 3, 0.923),
}


def attempt(scenario: str, round_index: int, index: int, outcome: Outcome, **overrides) -> AttemptRecord:
    executed = outcome not in NOT_EXECUTED
    record = AttemptRecord(
        scenario=scenario, round=round_index, seed=0, attempt=index, planner="p", privileged=False,
        outcome=outcome, target=1 if executed else None, target_name="a" if executed else None,
        grasp=None, candidates=1, candidates_tried=1, candidates_skipped=0, planner_error=None, error=None,
        lifted=(), binned=(), lost=(), collisions=0, collided=(), table_contact=False, displacement_m={},
        disturbance_m=0.0 if outcome is not Outcome.PHYSICS_ERROR else None, remaining=0, settled=True,
        settle_time_s=0.1, sim_time_s=3.0, planning_time_s=0.5, execution_time_s=0.25,
    )
    return replace(record, **overrides)


def round_record(scenario: str, round_index: int, n_objects: int, attempts: list[AttemptRecord], **overrides) -> RoundRecord:
    own = [a for a in attempts if (a.scenario, a.round) == (scenario, round_index)]
    record = RoundRecord(
        scenario=scenario, round=round_index, seed=0, planner="p", privileged=False, arrangement="adjacent",
        n_objects=n_objects, objects=tuple("o" * (k + 1) for k in range(n_objects)), attempts=len(own),
        successes=sum(a.outcome is Outcome.SUCCESS for a in own), binned=tuple(range(1, n_objects + 1)),
        lost=(), remaining=(), cleared=True, end_reason="cleared", unsettled_attempts=0, scene_tries=1, scene={},
    )
    return replace(record, **overrides)


def table_iii(scenario: str) -> tuple[list[AttemptRecord], list[RoundRecord]]:
    """Rounds that clear every object by grasping, with Table III's failures spread over them."""
    per_round, total, failures, _ = TABLE_III[scenario]
    kinds = cycle(sorted((o for o in Outcome if o is not Outcome.SUCCESS), key=lambda o: o.value))
    attempts = []
    for i, n in enumerate(per_round):
        attempts += [attempt(scenario, i, k, Outcome.SUCCESS) for k in range(n)]
    for k in range(failures):
        attempts.append(attempt(scenario, k % len(per_round), 100 + k, next(kinds)))
    assert len(attempts) == total
    rounds = [round_record(scenario, i, n, attempts) for i, n in enumerate(per_round)]
    return attempts, rounds


def all_table_iii() -> tuple[list[AttemptRecord], list[RoundRecord]]:
    attempts, rounds = [], []
    for scenario in TABLE_III:
        a, r = table_iii(scenario)
        attempts += a
        rounds += r
    return attempts, rounds


@pytest.mark.parametrize("scenario", list(TABLE_III))
def test_completion_rate_reproduces_table_iii(scenario: str) -> None:
    per_round, total, failures, printed = TABLE_III[scenario]
    summary = summarize(*table_iii(scenario))
    assert summary["n_objects"] == sum(per_round) == total - failures
    assert (summary["attempts"], summary["failures"], summary["rounds"]) == (total, failures, 9)
    assert summary["completion_rate"] == pytest.approx(summary["paper_completion_rate"])
    assert round(summary["paper_completion_rate"], 3) == pytest.approx(printed)
    assert summary["declutter_rate"] == pytest.approx(1.0)
    assert summary["headline"] == "completion_rate"


def test_giving_up_is_a_failure_not_a_free_pass() -> None:
    # Two objects: one grasped, the other too hard. A planner that returns nothing for it still
    # fails an attempt each cycle until the budget ends the round.
    honest = [attempt("s", 0, 0, Outcome.SUCCESS)] + [attempt("s", 0, k, Outcome.NO_GRASP) for k in (1, 2, 3, 4, 5)]
    rounds = [round_record("s", 0, 2, honest, binned=(1,), remaining=(2,), cleared=False, end_reason="budget")]
    summary = summarize(honest, rounds)
    assert summary["completion_rate"] == pytest.approx(1 / 6)
    assert summary["declutter_rate"] == pytest.approx(0.5)
    assert summary["outcomes"]["no_grasp"] == 5 and summary["executed_attempts"] == 1
    assert summary["left_on_table"] == 1 and summary["rounds_cleared"] == 0


def test_unreachable_and_skipped_candidates_are_counted() -> None:
    attempts = [
        attempt("s", 0, 0, Outcome.UNREACHABLE, candidates=5, candidates_tried=5, candidates_skipped=5),
        attempt("s", 0, 1, Outcome.SUCCESS, candidates=5, candidates_tried=3, candidates_skipped=2),
    ]
    summary = summarize(attempts, [round_record("s", 0, 1, attempts)])
    assert summary["completion_rate"] == pytest.approx(0.5)
    assert summary["candidates_skipped"] == 7
    assert summary["collisions_per_attempt"] == 0.0 and summary["executed_attempts"] == 1


def test_lost_objects_count_against_declutter_and_appear_in_the_table() -> None:
    # Three objects: two grasped, one pushed off the table. C_R is 100 %, DR 2/3, Eq. 17 3/2.
    attempts = [attempt("s", 0, 0, Outcome.SUCCESS, lost=(3,)), attempt("s", 0, 1, Outcome.SUCCESS)]
    rounds = [round_record("s", 0, 3, attempts, binned=(1, 2), lost=(3,), cleared=False, end_reason="no_objects_in_play")]
    summary = summarize(attempts, rounds)
    assert summary["completion_rate"] == 1.0
    assert summary["declutter_rate"] == pytest.approx(2 / 3)
    assert summary["paper_completion_rate"] == pytest.approx(1.5)  # Eq. 17 overstates
    assert summary["lost"] == 1 and summary["rounds_cleared"] == 0
    row = next(line for line in markdown_table(summarize_by_scenario(attempts, rounds)).splitlines() if line.startswith("| s |"))
    assert [c.strip() for c in row.strip("|").split("|")][9] == "1"  # the Lost column


def test_a_physics_error_flows_through_summaries_and_tables() -> None:
    attempts = [attempt("s", 0, 0, Outcome.SUCCESS), attempt("s", 0, 1, Outcome.PHYSICS_ERROR, error="NaN")]
    rounds = [round_record("s", 0, 2, attempts, binned=(1,), remaining=(2,), cleared=False, end_reason="physics_error")]
    summary = summarize(attempts, rounds)
    assert summary["physics_errors"] == 1 and summary["mean_disturbance_m"] == 0.0
    json.dumps(summary)
    assert "| s |" in markdown_table(summarize_by_scenario(attempts, rounds))


def test_cluster_bootstrap_is_seeded_and_resamples_rounds() -> None:
    sg, n = [8, 10, 9, 12, 6], [9, 11, 10, 12, 9]
    first = cluster_bootstrap_interval(sg, n)
    assert first == cluster_bootstrap_interval(sg, n)
    lo, hi = first
    assert lo < sum(sg) / sum(n) < hi and 0.0 <= lo and hi <= 1.0
    # Identical rounds: every resample gives the same ratio.
    assert cluster_bootstrap_interval([3, 3, 3], [4, 4, 4]) == pytest.approx((0.75, 0.75))
    # Two rounds, 1/1 and 0/1: resamples give 0, 1/2 or 1 -> the interval spans [0, 1].
    assert cluster_bootstrap_interval([1, 0], [1, 1]) == pytest.approx((0.0, 1.0))
    assert cluster_bootstrap_interval([1], [2]) == (0.0, 1.0)  # one round: no interval
    with pytest.raises(MetricInputError):
        cluster_bootstrap_interval([1, 2], [3])


def test_cluster_interval_is_wider_than_wilson_when_rounds_differ() -> None:
    # Rounds that are all-or-nothing: attempts within a round are strongly correlated.
    attempts, rounds = [], []
    for r in range(10):
        outcome = Outcome.SUCCESS if r % 2 else Outcome.MISSED
        own = [attempt("s", r, k, outcome) for k in range(10)]
        attempts += own
        n = 10 if outcome is Outcome.SUCCESS else 1
        rounds.append(round_record("s", r, n, own, cleared=False))
    summary = summarize(attempts, rounds)
    lo, hi = summary["completion_rate_ci95"]
    wlo, whi = summary["completion_rate_wilson95"]
    assert hi - lo > 1.5 * (whi - wlo)


def test_wilson_interval_hand_computed() -> None:
    assert wilson_interval(9, 10) == pytest.approx((0.5958, 0.9821), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    assert wilson_interval(0, 10) == pytest.approx((0.0, 3.841459 / 13.841459), abs=1e-6)
    assert wilson_interval(5, 10) == pytest.approx((0.2366, 0.7634), abs=1e-4)
    with pytest.raises(MetricInputError, match="successes"):
        wilson_interval(11, 10)


def test_summarize_by_scenario_and_markdown_layout() -> None:
    summaries = summarize_by_scenario(*all_table_iii())
    assert list(summaries)[-1] == OVERALL and summaries[OVERALL]["n_objects"] == 396
    table = markdown_table(summaries, "p")
    lines = [line for line in table.splitlines() if line.startswith("|")]
    assert len(lines) == 2 + len(TABLE_III) + 1
    cells = [c.strip() for c in next(l for l in lines if l.startswith("| similar_adjacent |")).strip("|").split("|")]
    assert cells[1:5] == ["9", "90", "97", "7"]
    assert cells[5].startswith("92.8% [") and cells[7] == "92.8%" and cells[8] == "100.0%"
    assert all(line.count("|") == lines[0].count("|") for line in lines)
    assert "not privileged" in table and "Headline" in table


def test_summary_states_the_scene_options() -> None:
    attempts = [attempt("s", 0, 0, Outcome.SUCCESS)]
    rounds = [round_record("s", 0, 1, attempts, scene={"graspable_poses": False, "friction_scale": 0.7,
                                                       "stacking": "heap"})]
    assert summarize(attempts, rounds)["scene_options"] == {"graspable_poses": [False], "friction_scale": [0.7],
                                                            "stacking": ["heap"]}
    before = [round_record("s", 0, 1, attempts, scene={"graspable_poses": False, "friction_scale": 0.7})]
    assert summarize(attempts, before)["scene_options"]["stacking"] == []  # recorded before the key


def test_privileged_planners_are_marked() -> None:
    attempts = [attempt("s", 0, 0, Outcome.SUCCESS, privileged=True)]
    rounds = [round_record("s", 0, 1, attempts, privileged=True)]
    summary = summarize(attempts, rounds)
    assert summary["privileged"] is True
    assert "PRIVILEGED" in markdown_table(summarize_by_scenario(attempts, rounds))


def test_inconsistent_records_are_rejected() -> None:
    attempts = [attempt("s", 0, 0, Outcome.SUCCESS)]
    with pytest.raises(MetricInputError, match="no round record"):
        summarize(attempts, [round_record("s", 1, 1, [])])
    with pytest.raises(MetricInputError, match="inconsistent"):
        summarize(attempts, [round_record("s", 0, 1, [])])
    with pytest.raises(SsargsimError, match="two round records"):
        summarize([], [round_record("s", 0, 1, []), round_record("s", 0, 1, [])])
    with pytest.raises(MetricInputError, match="AttemptRecord"):
        summarize([{"outcome": "success"}], [])


def test_records_round_trip_and_malformed_lines_name_the_field() -> None:
    record = attempt("s", 0, 0, Outcome.MISSED, displacement_m={2: 0.01}, lost=(3,))
    again = AttemptRecord.from_json(record.to_json())
    assert again == record and again.outcome is Outcome.MISSED and again.displacement_m == {2: 0.01}
    rounds = round_record("s", 0, 2, [record])
    assert RoundRecord.from_json(rounds.to_json()) == rounds
    data = json.loads(record.to_json())
    older = {k: v for k, v in data.items() if k != "response_timing_s"}  # written before the field existed
    assert AttemptRecord.from_json(older).response_timing_s == {}
    with pytest.raises(MetricInputError, match="exploded"):
        AttemptRecord.from_json({**data, "outcome": "exploded"})
    with pytest.raises(MetricInputError, match="collisions"):
        AttemptRecord.from_json({**data, "collisions": -1})
    with pytest.raises(MetricInputError, match="planning_time_s"):
        AttemptRecord.from_json({**data, "planning_time_s": float("nan")})
    del data["settled"]
    with pytest.raises(MetricInputError, match="settled"):
        AttemptRecord.from_json(data)
    with pytest.raises(MetricInputError, match="not valid JSON"):
        AttemptRecord.from_json('{"scenario": "s')


def test_every_outcome_but_success_is_a_failure() -> None:
    attempts = [attempt("s", 0, k, o) for k, o in enumerate(Outcome)]
    summary = summarize(attempts, [round_record("s", 0, 1, attempts)])
    assert summary["failures"] == len(Outcome) - 1
    assert set(summary["outcomes"]) == {o.value for o in Outcome}


def test_per_object_table_counts_failures_lost_and_left() -> None:
    attempts = [
        attempt("s", 0, 0, Outcome.MISSED, target=2, target_name="oo"),
        attempt("s", 0, 1, Outcome.SUCCESS, target=1, target_name="o"),
        attempt("s", 0, 2, Outcome.NO_GRASP),
    ]
    rounds = [round_record("s", 0, 3, attempts, binned=(1,), lost=(3,), remaining=(2,), cleared=False)]
    from ssargsim.bench.metrics import object_table, summarize_by_object

    table = summarize_by_object(attempts, rounds)
    assert list(table) == ["oo", "ooo", "o"]  # worst first (0 %, 0 %, 100 %), then by name
    assert table["oo"]["failures"] == {"missed": 1} and table["oo"]["left_on_table"] == 1
    assert table["ooo"]["lost"] == 1 and table["o"]["declutter_rate"] == 1.0
    assert "| oo | 1 | 0 | 0.0% | missed 1 | 0 | 1 |" in object_table(table)


def test_response_times_come_from_the_planners_stage_times() -> None:
    attempts, rounds = table_iii(next(iter(TABLE_III)))
    timed = [replace(a, response_timing_s={"segmentation": 0.1 * (k + 1), "grasp": 0.1, "response": 0.1 * (k + 2)})
             for k, a in enumerate(attempts)]
    summary = summarize(timed, rounds)
    responses = [0.1 * (k + 2) for k in range(len(timed))]
    assert summary["response_time_median_s"] == pytest.approx(float(np.median(responses)))
    assert summary["response_time_p95_s"] == pytest.approx(float(np.percentile(responses, 95)))
    assert summary["response_stage_share"]["grasp"] == pytest.approx(0.1 * len(timed) / sum(responses))
    clocked = [replace(a, capture_time_s=0.2, planning_time_s=0.3 + 0.1 * k, execution_time_s=0.4)
               for k, a in enumerate(attempts)]
    cycles = [0.9 + 0.1 * k for k, a in enumerate(attempts) if a.executed]
    clocked_summary = summarize(clocked, rounds)
    assert clocked_summary["cycle_time_median_s"] == pytest.approx(float(np.median(cycles)))
    assert clocked_summary["capture_time_median_s"] == pytest.approx(0.2)
    assert clocked_summary["execution_time_median_s"] == pytest.approx(0.4)
    untimed = summarize(attempts, rounds)
    assert untimed["response_time_median_s"] is None and untimed["response_stage_share"] == {}
    assert untimed["torch_threads"] == []  # no network ran
    threaded = [replace(r, torch_threads=2 - k % 2) for k, r in enumerate(rounds)]
    assert summarize(attempts, threaded)["torch_threads"] == sorted({2 - k % 2 for k in range(len(rounds))})


def test_target_choice_counts_the_highest_lower_and_loaded_targets() -> None:
    records = [attempt("s", 0, 0, Outcome.SUCCESS, target_height_rank=0),
               attempt("s", 0, 1, Outcome.MISSED, target_height_rank=2, target_load=(3,)),
               attempt("s", 0, 2, Outcome.SUCCESS, target_height_rank=1, target_load=(2, 4)),
               attempt("s", 0, 3, Outcome.SUCCESS)]  # no rank: recorded before the field, or hidden
    choice = target_choice(records)
    assert choice["ranked_attempts"] == 3
    assert choice["highest_target_fraction"] == pytest.approx(1 / 3)
    assert choice["lower_target_fraction"] == pytest.approx(2 / 3)
    assert choice["loaded_target_fraction"] == pytest.approx(2 / 3)
    assert choice["success_rate_highest_target"] == 1.0
    assert choice["success_rate_lower_target"] == 0.5 and choice["success_rate_loaded_target"] == 0.5
    assert target_choice(records[3:])["highest_target_fraction"] is None


def test_missed_grip_sorts_the_misses_by_how_the_fingers_met_the_target() -> None:
    def grip(index: int, outcome: Outcome, touched: bool, on: int, pinching: int, gap: float) -> AttemptRecord:
        return attempt("s", 0, index, outcome, touched_before_close=touched, fingers_on_target=on,
                       fingers_pinching=pinching, closed_gap_m=gap)

    records = [grip(0, Outcome.MISSED, True, 2, 2, 0.04),  # pinched, though it brushed the sides first
               grip(1, Outcome.MISSED, True, 2, 0, 0.002),  # fingers resting on its top
               grip(2, Outcome.MISSED, False, 1, 1, 0.0),  # one finger closed on it
               grip(3, Outcome.MISSED, False, 0, 0, 0.0),
               grip(4, Outcome.MISSED, False, 0, 0, 0.0),
               grip(5, Outcome.SUCCESS, False, 2, 2, 0.05),  # not a miss
               attempt("s", 0, 6, Outcome.MISSED)]  # no grip recorded (a run before the field)
    assert missed_grip(records) == {"pinched": 1, "came_down_on_it": 1, "grazed": 1, "closed_on_nothing": 2}
    assert missed_grip(records[5:]) is None
    assert summarize(records, [round_record("s", 0, 7, records)])["missed_grip"]["closed_on_nothing"] == 2
    line = records[1].to_json()
    assert AttemptRecord.from_json(line) == records[1]
    data = json.loads(line)
    for name in ("touched_before_close", "fingers_on_target", "fingers_pinching", "closed_gap_m"):
        del data[name]
    assert AttemptRecord.from_json(json.dumps(data)).fingers_pinching is None


def test_pile_statistics_average_the_rounds_scene_statistics() -> None:
    rounds = [round_record("s", 0, 8, [], scene={"stats": {"fraction_on_others": 0.5, "carrying_others": 2}}),
              round_record("s", 1, 10, [], scene={"stats": {"fraction_on_others": 0.3, "carrying_others": 5}}),
              round_record("s", 2, 10, [], scene={"stats": {"fraction_on_others": 0.4}})]  # before carrying_others
    piles = pile_statistics(rounds)
    assert piles["pile_fraction_on_others"] == pytest.approx(0.4)
    assert piles["pile_fraction_carrying"] == pytest.approx((2 / 8 + 5 / 10) / 2)
    assert pile_statistics([round_record("s", 0, 8, [])]) == {"pile_fraction_on_others": None,
                                                             "pile_fraction_carrying": None}
    assert summarize([], rounds)["pile_fraction_on_others"] == pytest.approx(0.4)


def test_records_written_before_the_target_fields_still_load() -> None:
    data = json.loads(attempt("s", 0, 0, Outcome.SUCCESS, target_load=(2, 3)).to_json())
    assert AttemptRecord.from_json(json.dumps(data)).target_load == (2, 3)
    del data["target_height_rank"], data["target_load"]
    old = AttemptRecord.from_json(json.dumps(data))
    assert old.target_height_rank is None and old.target_load == ()
