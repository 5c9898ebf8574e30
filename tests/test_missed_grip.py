"""benchmarks/missed_grip.py: a run's misses by how the fingers met the target, with their medians."""

import pytest

from benchmark_scripts import load
from ssargsim.bench.records import AttemptRecord
from ssargsim.outcomes import Outcome

script = load("missed_grip")


def _attempt(index: int, outcome: Outcome, name: str, z: float, pinching: int, touched: bool = False,
             on: int = 0, gap: float = 0.0) -> AttemptRecord:
    return AttemptRecord(
        scenario="s", round=0, seed=0, attempt=index, planner="p", privileged=False, outcome=outcome, target=1,
        target_name=name, grasp={"position": [0.5, 0.0, z], "rotvec": [0.0, 0.0, 0.0], "width": 0.07},
        candidates=1, candidates_tried=1, candidates_skipped=0, planner_error=None, error=None, lifted=(), binned=(),
        lost=(), collisions=0, collided=(), table_contact=False, displacement_m={}, disturbance_m=0.0, remaining=1,
        settled=True, settle_time_s=0.1, sim_time_s=3.0, touched_before_close=touched, fingers_on_target=on,
        fingers_pinching=pinching, closed_gap_m=gap)


def test_misses_split_by_kind_with_their_medians_and_objects():
    attempts = [_attempt(0, Outcome.MISSED, "sponge", 0.025, 0),  # closed above it
                _attempt(1, Outcome.MISSED, "sponge", 0.027, 0),
                _attempt(2, Outcome.MISSED, "knife", 0.020, 2, on=2, gap=0.004),  # pinched, slid out
                _attempt(3, Outcome.SUCCESS, "knife", 0.020, 2, on=2, gap=0.004)]  # not a miss
    split = script.grip_split(attempts)
    assert (split["attempts"], split["misses"]) == (4, 3)
    nothing, pinched = split["kinds"]["closed_on_nothing"], split["kinds"]["pinched"]
    assert nothing["misses"] == 2 and nothing["share"] == pytest.approx(2 / 3)
    assert nothing["median_tcp_height_m"] == pytest.approx(0.026)
    assert pinched["median_closed_gap_m"] == pytest.approx(0.004)
    assert split["kinds"]["grazed"]["median_width_m"] is None
    assert split["objects"] == {"sponge": {"closed_on_nothing": 2}, "knife": {"pinched": 1}}
    assert split["endings"] == {"success": 1, "slipped": 0, "missed: closed_on_nothing": 2, "missed: pinched": 1}
    table = script.markdown({"p": split}, {"p": "runs/p"})
    assert "| p | closed_on_nothing | 2 | 66.7 % | 26.0 mm | 70.0 mm | 0.0 mm |" in table
