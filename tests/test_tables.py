"""The Table III / IV / ablation reports: profiles, the quick profile end to end on tiny groups, the
paired difference."""

import json
from pathlib import Path

import cv2
import pytest

from ssargsim.bench import tables
from ssargsim.bench.records import RoundRecord
from ssargsim.errors import ConfigError

TINY = "\n".join(
    f'[groups.{name}]\nsplit = "{name.split("-")[0]}"\narrangement = "{name.split("-")[1]}"\n'
    f"counts = [2, 3]\nrounds = 4\nseed = {100 + k}\n"
    for k, name in enumerate(tables.TABLE3_GROUPS)
)


@pytest.fixture()
def tiny_file(tmp_path) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def test_profiles_pick_rounds_counts_and_seeds(tiny_file):
    quick = tables.groups(["similar-stacked"], tables.profile("quick"), 5, tiny_file)[0]
    assert (quick.counts, quick.rounds, quick.seed) == ((2,), 1, 106)
    paper = tables.groups(["similar-stacked"], tables.profile("paper"), 0, tiny_file)[0]
    assert (paper.counts, paper.rounds, paper.seed) == ((2, 3), 4, 101)
    with pytest.raises(ConfigError, match="profile"):
        tables.profile("full")
    with pytest.raises(ConfigError, match="no group"):
        tables.groups(["nowhere"], tables.profile("quick"), 0, tiny_file)


@pytest.mark.slow
def test_the_quick_table3_runs_every_group_and_writes_the_three_files(tiny_file, tmp_path):
    out = tmp_path / "t3"
    rows = tables.write_table3(out, "oracle-geometric", tables.profile("quick"), scenario_file=tiny_file,
                               progress=False)
    assert list(rows) == [*tables.TABLE3_GROUPS, "overall"]
    stored = json.loads((out / "table3.json").read_text())
    for group in tables.TABLE3_GROUPS:
        assert stored[group]["rounds"] == 1 and stored[group]["n_objects"] == 2
        assert "response_time_median_s" in stored[group] and "completion_rate_ci95" in stored[group]
    assert stored["_provenance"]["profile"] == "quick"
    text = (out / "table3.md").read_text()
    assert "PRIVILEGED" in text and "92.8 %" in text  # the oracle is marked; the paper's value beside ours
    assert stored["_provenance"]["grasp_weights"] is None and "grasp weights" not in text
    swapped = tables.table3_markdown(rows, "ss-argnet", tables.profile("quick"), 1, "argnet_tools5k")
    assert swapped.startswith("# Table III — `ss-argnet` (PRIVILEGED), grasp weights `argnet_tools5k`, profile `quick`, "
                              "seed offset 1")
    assert (out / "table3.csv").read_text().count("\n") == 1 + len(rows)
    assert (out / "runs" / "oracle-geometric" / "rounds.jsonl").is_file()
    assert (out / "table3.png").stat().st_size > 10_000


@pytest.mark.slow
def test_the_cli_floor_passes_a_table3_at_or_above_it(tiny_file, tmp_path):
    from ssargsim.cli import main

    out = tmp_path / "pass"
    args = ["bench", "table3", "--planner", "oracle-geometric", "--scenarios", str(tiny_file), "--quiet", "--out", str(out)]
    assert main([*args, "--fail-below", "0.0"]) == 0
    assert json.loads((out / "table3.json").read_text())["overall"]["completion_rate"] > 0.5


def test_the_cli_floor_fails_a_table3_below_it(tmp_path, monkeypatch, capsys):
    from ssargsim.cli import main

    def measured(out, planner, chosen, **kwargs):
        Path(out).mkdir(parents=True, exist_ok=True)
        (Path(out) / "table3.md").write_text("a table\n")
        return {"overall": {"completion_rate": 0.25}}

    monkeypatch.setattr(tables, "write_table3", measured)
    args = ["bench", "table3", "--planner", "oracle", "--out", str(tmp_path / "t3")]
    assert main([*args, "--fail-below", "0.3"]) == 3
    assert "25.0 % is below the floor" in capsys.readouterr().err
    assert main([*args, "--fail-below", "0.25"]) == 0
    with pytest.raises(SystemExit):
        main([*args, "--fail-below", "50"])
    assert "fraction in [0, 1]" in capsys.readouterr().err


@pytest.mark.slow
def test_a_cascade_planner_gets_a_panel_and_an_oracle_none(tiny_file, tmp_path):
    from ssargsim.bench.panels import write_panel
    from ssargsim.sim.objects import ObjectLibrary

    scenario = tables.groups(["similar-stacked"], tables.profile("quick"), 0, tiny_file)[0]
    library = ObjectLibrary.load()
    path = write_panel(scenario, "ss-argnet-oracle-masks", library, tmp_path / "panel.png")
    image = cv2.imread(str(path))
    assert image.shape[0] == 240 and image.shape[1] >= 5 * 240  # RGB, masks, depth, quality, grasps, gripper
    assert write_panel(scenario, "oracle", library, tmp_path / "oracle.png") is None
    assert not (tmp_path / "oracle.png").exists()


def _round(scenario: str, index: int, successes: int, attempts: int) -> RoundRecord:
    return RoundRecord.from_json({
        "scenario": scenario, "round": index, "seed": 0, "planner": "p", "privileged": False,
        "arrangement": "stacked", "n_objects": successes, "objects": ["o"] * successes, "attempts": attempts,
        "successes": successes, "binned": [], "lost": [], "remaining": [], "cleared": True, "end_reason": "cleared",
        "unsettled_attempts": 0, "scene_tries": 1, "scene": {},
    })


def test_the_paired_difference_is_over_shared_rounds():
    with_cf = [_round("s", 0, 4, 4), _round("s", 1, 4, 5), _round("s", 2, 4, 4)]
    without = [_round("s", 0, 4, 8), _round("s", 1, 4, 8)]
    paired = tables.paired_difference(with_cf, without, resamples=200)
    assert paired["paired_rounds"] == 2
    assert paired["difference"] == pytest.approx(8 / 9 - 8 / 16)
    assert paired["ci95_low"] <= paired["difference"] <= paired["ci95_high"]
    with pytest.raises(ConfigError, match="no round"):
        tables.paired_difference(with_cf, [_round("t", 0, 1, 1)])


def test_bench_refuses_unknown_planners_and_profiles_before_writing(tmp_path, capsys):
    from cli_checks import cli_fails

    from ssargsim.cli import main

    out = tmp_path / "bench"
    assert "unknown planner" in cli_fails(["bench", "table3", "--planner", "nope", "--out", str(out)], capsys)
    assert "one planner" in cli_fails(["bench", "table3", "--planner", "oracle", "--planner", "oracle-geometric",
                                       "--out", str(out)], capsys)
    assert "two planners" in cli_fails(["bench", "collision-ablation", "--planner", "oracle", "--out", str(out)], capsys)
    with pytest.raises(SystemExit):
        main(["bench", "table4", "--profile", "full", "--out", str(out)])
    assert "invalid choice: 'full'" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.slow
def test_table4_runs_its_groups_and_the_ablation_report_reads_only_the_stacked_ones(tiny_file, tmp_path):
    out = tmp_path / "t4"
    pair = ("oracle-geometric", "oracle")
    results = tables.write_table4(out, pair, tables.profile("quick"), scenario_file=tiny_file, progress=False)
    assert set(results) == set(pair)
    assert all(list(rows) == [*tables.TABLE4_GROUPS, "overall"] for rows in results.values())
    assert results["oracle"]["overall"]["rounds"] == len(tables.TABLE4_GROUPS)
    written = json.loads((out / "table4.json").read_text())
    assert written["_paired"]["reference"] == "oracle-geometric"  # no ss-argnet: the first planner
    assert written["_paired"]["planners"]["oracle"]["paired_rounds"] == len(tables.TABLE4_GROUPS)
    assert "not run here" in (out / "table4.md").read_text()
    assert "minus `oracle-geometric`, paired" in (out / "table4.md").read_text()
    assert not (out / "collision_ablation.md").exists()  # Table IV writes it only with both cascade arms
    report = tables.collision_ablation_report(out, tables.profile("quick"), 0, pair)
    assert report["paired_difference"]["paired_rounds"] == len(tables.STACKED_GROUPS)
    assert list(report["by_planner"]["oracle"]) == [*tables.STACKED_GROUPS, "overall"]
    overall = report["by_planner"]["oracle"]["overall"]
    assert overall["rounds"] == 2 and overall["n_objects"] == 4  # unknown-adjacent is left out
    assert "Paired difference" in (out / "collision_ablation.md").read_text()
    tables.collision_ablation_report(out, tables.profile("quick"), 0, pair, stem="collision_ablation_oracle-geometric")
    assert {"collision_ablation_oracle-geometric.md", "collision_ablation_oracle-geometric.json"} <= {
        f.name for f in out.iterdir()}
