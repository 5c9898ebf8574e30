"""The C_R bar chart (one colour per planner, the legend beside the axes when many planners share
it) and the stacked bars of how attempts ended."""

import cv2
import pytest

from ssargsim.bench.figures import LEGEND_INSIDE_MAX, completion_bars, ending_bars
from ssargsim.errors import InputError


def _summary(rate: float) -> dict:
    return {"completion_rate": rate, "completion_rate_ci95": [rate - 0.05, rate + 0.05]}


def _results(n: int) -> dict:
    return {f"planner-{k}": {"stacked": _summary(0.1 + 0.03 * k), "adjacent": _summary(0.5)} for k in range(n)}


def test_many_planners_widen_the_figure_and_put_the_legend_beside_it(tmp_path):
    few = cv2.imread(str(completion_bars(_results(LEGEND_INSIDE_MAX), tmp_path / "few.png", "few")))
    many = cv2.imread(str(completion_bars(_results(21), tmp_path / "many.png", "many")))  # hatched past 20
    assert few.shape[0] == many.shape[0]
    assert many.shape[1] > few.shape[1] + 3 * 120  # the legend's 3.6 inches at 120 dpi, and wider bars


def test_no_planner_is_an_error(tmp_path):
    with pytest.raises(InputError, match="no planner"):
        completion_bars({}, tmp_path / "none.png", "none")


def test_ending_bars_stack_each_run_to_its_shares(tmp_path):
    endings = {"a": {"success": 1, "missed": 3}, "b": {"success": 2, "missed": 2}}
    image = cv2.imread(str(ending_bars(endings, tmp_path / "endings.png", "endings")))
    assert image is not None and image.shape[1] > image.shape[0]
    # the same shares drawn from other counts give the same picture
    same = cv2.imread(str(ending_bars({"a": {"success": 10, "missed": 30}, "b": {"success": 5, "missed": 5}},
                                      tmp_path / "same.png", "endings")))
    assert (same == image).all()
    with pytest.raises(InputError, match="no runs"):
        ending_bars({}, tmp_path / "none.png", "none")
