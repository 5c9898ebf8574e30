"""A cycle's candidates as the executor draws them: lists, lazy plans and planners' errors."""

import numpy as np
import pytest

from ssargsim.bench.candidates import Candidates
from ssargsim.errors import PrivilegeError
from ssargsim.grasp import Grasp


def _grasp(k: int) -> Grasp:
    return Grasp(np.array([0.1 * k, 0.0, 0.1]), np.zeros(3), 0.04, info={"timing": {"grasp": 0.01 * k, "response": 0.1 * k}})


class _Planner:
    def __init__(self, plan) -> None:
        self._plan = plan

    def plan(self, observation):
        return self._plan()


def test_a_list_is_offered_whole_and_drawn_best_first():
    candidates = Candidates.plan(_Planner(lambda: [_grasp(1), _grasp(2), _grasp(3)]), None)
    assert [g.position[0] for g in candidates.draw(2)] == pytest.approx([0.1, 0.2])
    assert candidates.offered == 3 and len(candidates.drawn) == 2 and candidates.error is None
    assert candidates.timing(1) == {"grasp": 0.02, "response": 0.2}
    assert candidates.timing(2) == {} and candidates.timing(-1) == {}  # not drawn


def test_a_lazy_plan_is_computed_only_as_far_as_it_is_drawn():
    made = []

    def lazy():
        for k in range(1, 4):
            made.append(k)
            yield _grasp(k)

    candidates = Candidates.plan(_Planner(lazy), None)
    assert made == []
    first = next(candidates.draw(5))
    assert made == [1] and first.info["timing"]["response"] == pytest.approx(0.1)
    assert candidates.offered == 1  # a lazy plan offers what was drawn
    assert len(list(candidates.draw(5))) == 2  # the rest: each grasp is handed out once
    assert made == [1, 2, 3] and candidates.offered == 3 and len(candidates.drawn) == 3
    assert candidates.seconds >= 0.0


def test_a_planners_errors_become_the_cycles_planner_error():
    def broken():
        raise ValueError("no depth")

    raised = Candidates.plan(_Planner(broken), None)
    assert "ValueError: no depth" in raised.error and list(raised.draw(5)) == [] and raised.offered == 0
    wrong = Candidates.plan(_Planner(lambda: {"x": 1}), None)
    assert "returned dict, not a list or an iterator of Grasp" in wrong.error
    mixed = Candidates.plan(_Planner(lambda: [_grasp(1), "grasp"]), None)
    assert mixed.error is not None and list(mixed.draw(5)) == []

    def fails_later():
        yield _grasp(1)
        raise RuntimeError("the network died")

    later = Candidates.plan(_Planner(fails_later), None)
    assert len(list(later.draw(5))) == 1 and "RuntimeError: the network died" in later.error

    def yields_junk():
        yield _grasp(1)
        yield 42

    junk = Candidates.plan(_Planner(yields_junk), None)
    assert len(list(junk.draw(5))) == 1 and "yielded int, not a Grasp" in junk.error


def test_a_privilege_error_stops_the_run_even_while_drawing():
    def peeks():
        yield _grasp(1)
        raise PrivilegeError("observation.segmentation needs Privilege.GROUND_TRUTH")

    with pytest.raises(PrivilegeError):
        Candidates.plan(_Planner(lambda: (_ for _ in ()).throw(PrivilegeError("x"))), None)
    candidates = Candidates.plan(_Planner(peeks), None)
    with pytest.raises(PrivilegeError):
        list(candidates.draw(5))
