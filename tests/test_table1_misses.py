"""benchmarks/table1_misses.py: which of the Jacquard metric's tests a wrong top grasp fails."""

import math

import numpy as np
import pytest

from benchmark_scripts import load
from ssargsim.datasets.jacquard import write_jacquard_sample
from ssargsim.datasets.sample import GraspSample
from ssargsim.perception.structures import GraspRectangles

misses_script = load("table1_misses")

LABEL = GraspRectangles(np.array([[50.0, 50.0]]), np.array([0.0]), np.array([40.0]), np.array([11.0]))


def _record(name: str, x: float, y: float, angle_deg: float, correct: bool) -> dict:
    return {"name": name, "correct": correct,
            "predicted": {"x": x, "y": y, "angle_deg": angle_deg, "opening": 40.0, "jaw_size": 20.0,
                          "quality": 1.0}}


def _prediction(x: float, y: float, angle_deg: float) -> GraspRectangles:
    return misses_script.predicted_rectangle(_record("0_a", x, y, angle_deg, False))


@pytest.mark.parametrize(("x", "angle_deg", "kind"), [
    (50.0, 0.0, None),        # on the label: correct
    (50.0, 40.0, "angle"),    # overlaps it (IoU about 0.4), turned 40 deg
    (90.0, 0.0, "overlap"),   # parallel to it, 40 px along its closing axis: no overlap
    (90.0, 90.0, "both"),     # neither
])
def test_a_miss_is_put_down_to_the_test_it_fails(x, angle_deg, kind):
    assert misses_script.miss_kind(_prediction(x, 50.0, angle_deg), LABEL) == kind


def test_a_turned_rectangle_counts_as_a_miss_on_the_angle_only_when_it_still_overlaps():
    # Turned 90 deg about the label's centre: a cross of 20 x 11 px in 800 + 440 - 220, IoU 0.22.
    assert misses_script.miss_kind(_prediction(50.0, 50.0, 90.0), LABEL) == "both"


def test_totals_count_the_misses_and_rescore_under_every_jaw_rule(tmp_path):
    mask = np.zeros((100, 100), dtype=bool)
    mask[40:61, 30:71] = True
    for view in range(3):
        write_jacquard_sample(tmp_path / f"{view}_box", GraspSample(
            name=f"{view}_box", rgb=np.zeros((100, 100, 3), np.uint8), depth=np.ones((100, 100), np.float32),
            mask=mask, grasps=LABEL))
    records = [_record("0_box", 50.0, 50.0, 0.0, True), _record("1_box", 50.0, 50.0, 40.0, False),
               _record("2_box", 90.0, 50.0, 90.0, False)]
    rows, totals = misses_script.misses(records, tmp_path)
    assert [r["object"] for r in rows] == ["box"]
    assert (rows[0]["missed_angle"], rows[0]["missed_overlap"], rows[0]["missed_both"]) == (1, 0, 1)
    assert totals["images"] == 3 and totals["accuracy"] == pytest.approx(1 / 3)
    assert totals["accuracy_by_jaw_rule"]["half_opening"] == pytest.approx(1 / 3)
    assert set(totals["accuracy_by_jaw_rule"]) == {"half_opening", "ground_truth", "prediction"}
    text = misses_script.markdown(rows, totals, "test")
    assert "| 1 / 0 / 1 |" in text and "missed on the angle 1, the overlap 0, both 1" in text


def test_the_prediction_keeps_its_angle_in_radians():
    assert _prediction(1.0, 2.0, 45.0).angles[0] == pytest.approx(math.pi / 4)
