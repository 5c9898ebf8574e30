"""Scenario files: the shipped Table III groups, addressing, and every malformed-input error."""

from pathlib import Path

import pytest

from ssargsim.errors import ScenarioError
from ssargsim.sim.scenario import load_scenario, load_scenario_file

GOOD = """
[groups.tiny]
split = "similar"
arrangement = "stacked"
counts = [2, 3]
rounds = 4
seed = 5
"""


def test_table3_has_the_paper_groups():
    groups = load_scenario_file(Path(__file__).parent.parent / "scenes" / "table3.toml")
    assert set(groups) == {
        "similar-adjacent", "similar-stacked", "unknown-adjacent", "unknown-stacked", "adversarial-adjacent",
    }
    for name in ("similar-adjacent", "similar-stacked", "unknown-adjacent", "unknown-stacked"):
        g = groups[name]
        assert g.counts == (8, 10, 12) and g.rounds == 9
        assert sum(g.count(k) for k in range(g.rounds)) == 90  # 90 objects per group, as in Table III
    adv = groups["adversarial-adjacent"]
    assert adv.counts == (3, 4, 5) and sum(adv.count(k) for k in range(adv.rounds)) == 36


def test_lookup_by_name_and_by_file_group(tmp_path):
    assert load_scenario("similar-stacked").arrangement == "stacked"
    f = tmp_path / "mine.toml"
    f.write_text(GOOD)
    s = load_scenario(f"{f}:tiny")
    assert (s.split, s.counts, s.rounds, s.seed) == ("similar", (2, 3), 4, 5)
    assert [s.count(k) for k in range(4)] == [2, 3, 2, 3]  # counts cycle
    assert load_scenario(str(f)).name == "tiny"


def test_unknown_scenario_lists_known_ones():
    with pytest.raises(ScenarioError, match="similar-adjacent"):
        load_scenario("no-such-group")


def test_unknown_group_in_file(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(GOOD)
    with pytest.raises(ScenarioError, match="no group 'other'"):
        load_scenario(f"{f}:other")


def test_malformed_toml_names_the_file(tmp_path):
    f = tmp_path / "broken.toml"
    f.write_text("[groups.a\nsplit = ")
    with pytest.raises(ScenarioError, match="broken.toml: malformed TOML"):
        load_scenario_file(f)


@pytest.mark.parametrize(
    "line, key",
    [
        ('arrangement = "heaped"', "arrangement"),
        ("counts = []", "counts"),
        ('counts = [3, "x"]', "counts"),
        ("rounds = 0", "rounds"),
        ("seed = -1", "seed"),
        ("colour = 3", "colour"),
        ("friction_scale = 0", "friction_scale"),
        ('friction_scale = "low"', "friction_scale"),
        ("graspable_poses = 1", "graspable_poses"),
        ('stacking = "tower"', "stacking"),
        ('arrangement = "adjacent"\nstacking = "heap"', "stacking"),
    ],
)
def test_bad_values_name_file_key_and_value(tmp_path, line, key):
    body = {
        "arrangement": 'arrangement = "stacked"', "counts": "counts = [2]", "rounds": "rounds = 1", "seed": "seed = 0",
    }
    first = line.split("=")[0].strip()
    body[first] = line
    f = tmp_path / "bad.toml"
    f.write_text("[groups.g]\nsplit = \"similar\"\n" + "\n".join(body.values()) + "\n")
    with pytest.raises(ScenarioError) as info:
        load_scenario_file(f)
    message = str(info.value)
    assert "bad.toml" in message and f"'{key}'" in message and "[groups.g]" in message


def test_friction_scale_and_graspable_poses(tmp_path):
    f = tmp_path / "mine.toml"
    f.write_text(GOOD + "friction_scale = 0.5\ngraspable_poses = true\n")
    s = load_scenario(f"{f}:tiny")
    assert (s.friction_scale, s.graspable_poses) == (0.5, True)
    assert s.to_dict()["friction_scale"] == 0.5 and s.to_dict()["graspable_poses"] is True
    default = load_scenario("similar-stacked")
    assert (default.friction_scale, default.graspable_poses) == (1.0, False)


def test_stacking_defaults_to_layer_and_heaps_are_read(tmp_path):
    assert load_scenario("similar-stacked").stacking == "layer"
    f = tmp_path / "heap.toml"
    f.write_text(GOOD + 'stacking = "heap"\n')
    s = load_scenario(f"{f}:tiny")
    assert s.stacking == "heap" and s.to_dict()["stacking"] == "heap"


def test_the_heap_file_holds_the_stacked_groups_as_heaps():
    table3 = load_scenario_file(Path(__file__).parent.parent / "scenes" / "table3.toml")
    heaps = load_scenario_file(Path(__file__).parent.parent / "scenes" / "heaps" / "stacked.toml")
    assert set(heaps) == {"similar-stacked", "unknown-stacked"}
    for name, heap in heaps.items():
        assert heap.stacking == "heap"
        layer = table3[name]
        assert (heap.split, heap.counts, heap.rounds, heap.seed) == (layer.split, layer.counts, layer.rounds, layer.seed)


def test_split_and_objects_are_exclusive(tmp_path):
    f = tmp_path / "both.toml"
    f.write_text('[groups.g]\nsplit = "similar"\nobjects = ["apple"]\narrangement = "adjacent"\ncounts = [1]\nrounds = 1\n')
    with pytest.raises(ScenarioError, match="exactly one of"):
        load_scenario_file(f)


def test_more_objects_than_listed(tmp_path):
    f = tmp_path / "few.toml"
    f.write_text('[groups.g]\nobjects = ["apple", "banana"]\narrangement = "adjacent"\ncounts = [3]\nrounds = 1\n')
    with pytest.raises(ScenarioError, match="more objects per round"):
        load_scenario_file(f)


def test_missing_file():
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario_file(Path("/nonexistent/x.toml"))
