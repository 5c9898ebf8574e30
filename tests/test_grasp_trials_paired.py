"""benchmarks/grasp_trials_paired.py: Table I by execution compared target by target."""

import json

import pytest

from benchmark_scripts import load

script = load("grasp_trials_paired")


def _write(folder, trials):
    folder.mkdir()
    (folder / "trials.jsonl").write_text("".join(json.dumps(t) + "\n" for t in trials))


def _trial(scene, network, outcome, pose="top-down", name="mug"):
    return {"scene": scene, "object": name, "arrangement": "stacked", "network": network, "pose": pose,
            "outcome": outcome}


def test_rows_of_two_runs_pair_on_the_targets_both_executed(tmp_path):
    _write(tmp_path / "a", [_trial(0, "labels", "success"), _trial(0, "a", "success"), _trial(1, "a", "missed"),
                            _trial(2, "a", "success"), _trial(3, "a", "no_grasp"), _trial(3, "a", "success", "7-dof")])
    _write(tmp_path / "b", [_trial(0, "labels", "success"), _trial(0, "b", "missed"), _trial(1, "b", "success"),
                            _trial(2, "b", "missed"), _trial(3, "b", "success"), _trial(3, "b", "missed", "7-dof")])
    rows = script.executed_trials([tmp_path / "a", tmp_path / "b"])
    assert rows["a", "top-down"] == {"0/mug": True, "1/mug": False, "2/mug": True}  # no_grasp aside
    results = {(r["pose"], r["a"], r["b"]): r for r in script.compare(rows)}
    top = results["top-down", "a", "b"]
    assert (top["images"], top["only_a"], top["only_b"]) == (3, 2, 1)  # scene 3: a had no grasp
    assert top["accuracy_a"] == pytest.approx(2 / 3) and top["difference_points"] == pytest.approx(100 / 3)
    assert results["7-dof", "a", "b"]["only_a"] == 1
    assert ("top-down", "a", "labels") in results and not any(r["pose"] != r_pose for (r_pose, _, _), r in results.items())


def test_a_row_that_differs_between_runs_is_refused(tmp_path):
    _write(tmp_path / "a", [_trial(0, "labels", "success")])
    _write(tmp_path / "b", [_trial(0, "labels", "missed")])
    with pytest.raises(ValueError, match="same scenes"):
        script.executed_trials([tmp_path / "a", tmp_path / "b"])
