"""benchmarks/attempt_split.py: the attempts spent on objects held in the end and on the others."""

import pytest

from benchmark_scripts import load

script = load("attempt_split")


def _attempt(round_, target, outcome, scenario="similar-stacked"):
    return {"scenario": scenario, "round": round_, "target": target, "outcome": outcome}


def test_attempts_split_by_whether_their_object_is_held_in_the_end():
    attempts = [_attempt(0, 1, "missed"), _attempt(0, 1, "success"),  # held on the second attempt
                _attempt(0, 2, "success"),                              # held on the first
                _attempt(0, 3, "missed"), _attempt(0, 3, "slipped"), _attempt(0, 3, "missed"),  # never
                _attempt(0, None, "missed"),                            # aimed at no object
                _attempt(1, 1, "success")]                              # another round: another object
    split = script.attempt_split(attempts)
    assert (split["attempts"], split["aimed_at_nothing"], split["objects"], split["held"]) == (8, 1, 4, 3)
    assert split["first_attempt_success"] == pytest.approx(2 / 4)
    assert (split["attempts_on_held"], split["attempts_on_never_held"], split["never_held"]) == (4, 3, 1)
    assert split["attempts_per_held"] == pytest.approx(4 / 3) and split["attempts_per_never_held"] == 3.0
