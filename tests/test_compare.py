"""Two run folders compared on the scenes they share: pairing, the paired difference, refusals."""

import json
from dataclasses import replace

import pytest

from cli_checks import cli_fails
from ssargsim.bench.compare import read_run, write_comparison
from ssargsim.bench.harness import RunFolder
from ssargsim.bench.tables import paired_difference
from ssargsim.cli import main
from ssargsim.errors import ConfigError, MissingDataError
from test_metrics import round_record


def _run(path, planner, rates, seed=0, objects=None, pile=None):
    """A run folder of similar-stacked rounds with (successes, attempts) each; round k has seed `seed` + k
    (and, with `pile`, the pile digest `pile`)."""
    folder = RunFolder(path)
    for k, (successes, attempts) in enumerate(rates):
        record = replace(round_record("similar-stacked", k, 3, []), planner=planner, seed=seed + k,
                         successes=successes, attempts=attempts, scene={} if pile is None else {"pile": pile})
        folder.append_round(replace(record, objects=objects) if objects else record)
    return path


def test_the_paired_difference_is_computed_on_the_shared_scenes(tmp_path):
    a = _run(tmp_path / "a", "mine", [(4, 5), (3, 4), (3, 3)])
    b = _run(tmp_path / "b", "ss-argnet", [(2, 5), (3, 6)])  # no round 2: it is left out
    result, text = write_comparison(a, b, tmp_path / "out")
    overall = result["groups"]["overall"]
    assert overall["rounds"] == 2 and result["unpaired_rounds"] == 1
    assert (overall["a"]["successes"], overall["a"]["attempts"]) == (7, 9)
    assert overall["paired"]["difference"] == pytest.approx(7 / 9 - 5 / 11)
    assert overall["paired"]["ci95_low"] <= overall["paired"]["difference"] <= overall["paired"]["ci95_high"]
    assert result["groups"]["similar-stacked"]["paired"] == overall["paired"]
    assert "| **overall** | 2 | 7 / 9 | 77.8 % | 5 / 11 | 45.5 % | +32.3 [" in text
    assert json.loads((tmp_path / "out" / "compare.json").read_text()) == json.loads(json.dumps(result))
    assert (tmp_path / "out" / "compare.md").read_text() == text


def test_runs_on_other_seeds_or_other_scenes_are_refused(tmp_path):
    a = _run(tmp_path / "a", "mine", [(4, 5), (3, 4)])
    with pytest.raises(ConfigError, match="share no round"):  # another --seed-offset: no scene in common
        write_comparison(a, _run(tmp_path / "b", "other", [(2, 5), (3, 6)], seed=1))
    with pytest.raises(ConfigError, match="the scenes differ"):
        write_comparison(a, _run(tmp_path / "c", "other", [(2, 5)], objects=("x", "y", "z")))


def test_runs_on_other_piles_of_the_same_seeds_are_refused(tmp_path):
    a = _run(tmp_path / "a", "mine", [(4, 5), (3, 4)], pile="0123")
    with pytest.raises(ConfigError, match="another pile .*0123 against 4567"):
        write_comparison(a, _run(tmp_path / "b", "other", [(2, 5)], pile="4567"))
    with pytest.raises(ConfigError, match="another pile"):
        paired_difference(read_run(a).rounds, read_run(tmp_path / "b").rounds)
    same = write_comparison(a, _run(tmp_path / "c", "other", [(2, 5)], pile="0123"))[0]
    unknown = write_comparison(a, _run(tmp_path / "d", "other", [(2, 5)]))[0]  # recorded before the digest
    assert same["groups"]["overall"]["rounds"] == unknown["groups"]["overall"]["rounds"] == 1
    assert (same["unchecked_piles"], unknown["unchecked_piles"]) == (0, 1)


def test_a_bench_folder_of_one_planner_stands_for_its_run_and_a_wrong_folder_is_named(tmp_path, capsys):
    _run(tmp_path / "bench" / "runs" / "mine", "mine", [(1, 2)])
    assert read_run(tmp_path / "bench").planner == "mine"
    _run(tmp_path / "two" / "runs" / "other", "other", [(1, 2)])
    _run(tmp_path / "two" / "runs" / "third", "third", [(1, 2)])
    with pytest.raises(MissingDataError, match="here other, third"):
        read_run(tmp_path / "two")
    line = cli_fails(["compare", str(tmp_path / "nothing"), str(tmp_path / "bench")], capsys)
    assert "nothing has no rounds.jsonl" in line


def test_the_command_prints_and_writes_the_table(tmp_path, capsys):
    a = _run(tmp_path / "a", "mine", [(4, 5)])
    b = _run(tmp_path / "b", "ss-argnet", [(2, 5)])
    assert main(["compare", str(a), str(b), "--out", str(tmp_path / "out")]) == 0
    printed = capsys.readouterr().out
    assert "`mine` (A) against `ss-argnet` (B)" in printed and "+40.0 [+40.0, +40.0]" in printed
    assert (tmp_path / "out" / "compare.md").is_file()


def test_runs_on_other_seeds_pool_into_one_comparison(tmp_path, capsys):
    a1 = _run(tmp_path / "a1", "mine", [(4, 5), (3, 4)])
    b1 = _run(tmp_path / "b1", "ss-argnet", [(2, 5), (3, 6)])
    a2 = _run(tmp_path / "a2", "mine", [(1, 4)], seed=10)  # another seed offset
    b2 = _run(tmp_path / "b2", "ss-argnet", [(2, 3)], seed=10)
    result, _ = write_comparison(a1, b1, pool=[(a2, b2)])
    overall = result["groups"]["overall"]
    assert overall["rounds"] == 3 and overall["paired"]["difference"] == pytest.approx(8 / 13 - 7 / 14)
    assert main(["compare", str(a1), str(b1), "--pool", str(a2), str(b2)]) == 0
    assert "| **overall** | 3 | 8 / 13 |" in capsys.readouterr().out
    with pytest.raises(ConfigError, match="is in both"):  # the same scenes pooled twice
        write_comparison(a1, b1, pool=[(a1, b1)])
