"""The static HTML report: its numbers against summary.json, its inputs checked before anything is
written, and the page as a real browser renders it. The inputs are tiny folders written by hand
(no simulator)."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import cv2
import numpy as np
import pytest

from cli_checks import cli_fails
from ssargsim.bench.harness import RunFolder
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.bench.report import ReportConfig, write_report
from ssargsim.cli import main
from ssargsim.errors import InputError

PLANNER = "oracle"
# group -> outcomes of each round's attempts
GROUPS = {
    "similar-stacked": [["success", "missed", "success"], ["slipped", "success", "success", "no_grasp"]],
    "unknown-adjacent": [["success", "multi_pick", "success"]],
}


def _attempt(group: str, round_index: int, index: int, outcome: str) -> AttemptRecord:
    executed = outcome not in ("no_grasp", "unreachable")
    return AttemptRecord.from_json({
        "scenario": group, "round": round_index, "seed": 7, "attempt": index, "planner": PLANNER, "privileged": True,
        "outcome": outcome, "target": 1 if executed else None, "target_name": "mug <b>" if executed else None,
        "grasp": {"position": [0.4, -0.01, 0.03], "rotvec": [3.1, 0.0, 0.2], "width": 0.05, "quality": 0.9,
                  "target": None} if executed else None,
        "candidates": 2, "candidates_tried": 1, "candidates_skipped": 0,
        "planner_error": None if executed else "no mask", "error": None,
        "lifted": [1] if outcome == "success" else [], "binned": [1] if outcome == "success" else [], "lost": [],
        "collisions": 1, "collided": [2], "table_contact": False, "displacement_m": {"2": 0.004},
        "disturbance_m": 0.004, "remaining": 1, "settled": True, "settle_time_s": 0.2, "sim_time_s": 5.0,
        "planning_time_s": 0.3, "execution_time_s": 6.0,
        "response_timing_s": {"segmentation": 0.05, "grasp": 0.1, "response": 0.15 + 0.01 * index},
    })


def _round(group: str, round_index: int, attempts: list[AttemptRecord]) -> RoundRecord:
    successes = sum(a.outcome.value == "success" for a in attempts)
    return RoundRecord.from_json({
        "scenario": group, "round": round_index, "seed": 7, "planner": PLANNER, "privileged": True,
        "arrangement": group.split("-")[1], "n_objects": successes, "objects": [f"o{k}" for k in range(successes)],
        "attempts": len(attempts), "successes": successes, "binned": list(range(1, successes + 1)), "lost": [],
        "remaining": [], "cleared": True, "end_reason": "cleared", "unsettled_attempts": 0, "scene_tries": 1,
        "scene": {"friction_scale": 1.0},
    })


def _png(path: Path, seed: int = 0) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), np.random.default_rng(seed).integers(0, 255, (48, 64, 3), dtype=np.uint8))


def _run_folder(path: Path) -> dict:
    """A run folder by hand: records, summary.json, run.json, one key frame and one video; its summary."""
    folder = RunFolder(path)
    for group, rounds in GROUPS.items():
        for k, outcomes in enumerate(rounds):
            attempts = [_attempt(group, k, i, o) for i, o in enumerate(outcomes)]
            for a in attempts:
                folder.append_attempt(a)
            folder.append_round(_round(group, k, attempts))
    (path / "run.json").write_text(json.dumps({
        "config": {"planner": PLANNER, "privileged": True, "privileges": ["ground_truth"],
                   "weights": {"grasp": {"file": "argnet.pt", "sha256": "ab" * 32}}},
        "commits": [{"commit": "0123456789abcdef", "dirty": True}], "versions": {"ssargsim": "0.1.0", "mujoco": "9"},
        "python": "3.11.7"}))
    _png(path / "videos" / "similar-stacked_r00_a00_before.png")
    (path / "videos" / "similar-stacked_r00.mp4").write_bytes(b"\x00\x00\x00\x18ftypmp42")
    return folder.write_summary(PLANNER)


class _Page(HTMLParser):
    """The C_R cells, attempt cards, links and text of a page."""

    def __init__(self, text: str):
        super().__init__()
        self.completion: dict[tuple[str, str], float] = {}
        self.cards: list[dict[str, str]] = []
        self.links: list[str] = []
        self.tables: list[str] = []
        self.text: list[str] = []
        self._table: list[str] | None = None
        self.feed(text)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if a.get("data-metric") == "completion_rate":
            self.completion[a["data-planner"], a["data-group"]] = float(a["data-value"])
        if "card" in a.get("class", "").split():
            self.cards.append(a)
        self.links += [a[k] for k in ("src", "href", "poster") if k in a]
        if tag == "table":
            self._table = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "table" and self._table is not None:
            self.tables.append("".join(self._table))
            self._table = None

    def handle_data(self, data: str) -> None:
        self.text.append(data)
        if self._table is not None:
            self._table.append(data)

    def result_tables(self) -> list[str]:
        """The text of each table with a C_R column."""
        return [t for t in self.tables if "C_R" in t]


def _check_completion(page: _Page, summary: dict, planner: str = PLANNER) -> None:
    expected = {(planner, g): s["completion_rate"] for g, s in summary["by_scenario"].items()}
    assert set(expected) <= set(page.completion)
    for key, value in expected.items():
        assert abs(page.completion[key] - value) < 1e-9, key


def test_the_page_holds_every_groups_completion_rate_and_marks_the_privileged_planner(tmp_path):
    summary = _run_folder(tmp_path / "run")
    index = write_report([tmp_path / "run"], tmp_path / "report")
    assert index == tmp_path / "report" / "index.html"
    page = _Page(index.read_text())
    _check_completion(page, summary)
    assert {g for _, g in page.completion} == {*GROUPS, "overall"}
    text = "".join(page.text)
    assert f"{100 * summary['by_scenario']['similar-stacked']['completion_rate']:.1f} %" in text  # tables.py's format
    assert page.result_tables() and all("PRIVILEGED" in t for t in page.result_tables())
    assert "0123456789abcdef (dirty)" in text
    assert "grasp: argnet.pt sha256 " + "ab" * 8 in text  # the weights the run used, by role
    assert "mug <b>" in text and "<b>mug <b>" not in index.read_text()  # strings from files are escaped
    assert len(page.cards) == sum(len(r) for rounds in GROUPS.values() for r in rounds)
    assert {c["data-outcome"] for c in page.cards} == {"success", "missed", "slipped", "no_grasp", "multi_pick"}
    assert all(c["data-planner"] == PLANNER for c in page.cards)
    for link in page.links:  # relative, and copied beside the page
        assert "://" not in link and not link.startswith("/")
        assert (index.parent / link).is_file(), link
    assert any(link.endswith("similar-stacked_r00_a00_before.png") for link in page.links)
    assert any(link.endswith("similar-stacked_r00.mp4") for link in page.links)


def test_the_gallery_is_capped_per_group_and_says_how_many_were_left_out(tmp_path):
    _run_folder(tmp_path / "run")
    page = _Page(write_report([tmp_path / "run"], tmp_path / "report", ReportConfig(max_attempts_per_group=2)).read_text())
    assert [c["data-group"] for c in page.cards] == ["similar-stacked"] * 2 + ["unknown-adjacent"] * 2
    text = "".join(page.text)
    assert "2 of 7 attempts shown; 5 left out" in text and "2 of 3 attempts shown; 1 left out" in text
    with pytest.raises(InputError, match="max_attempts_per_group"):
        ReportConfig(max_attempts_per_group=-1)


def test_a_bench_folder_shows_its_provenance_table4_charts_and_panels(tmp_path):
    bench = tmp_path / "bench"
    summary = _run_folder(bench / "runs" / PLANNER)
    groups = {g: s for g, s in summary["by_scenario"].items() if g != "overall"}
    provenance = {"profile": "quick", "seed_offset": 3, "planners": [PLANNER], "commit": {"commit": "feedbeef", "dirty": False}}
    paired = {"reference": PLANNER, "planners": {}}  # metadata beside the planners: not a row
    (bench / "table4.json").write_text(json.dumps({PLANNER: groups, "_paired": paired, "_provenance": provenance}))
    _png(bench / "table4.png", 1)
    _png(bench / "panels" / "similar-stacked.png", 2)
    index = write_report([bench], tmp_path / "report")
    page = _Page(index.read_text())
    _check_completion(page, summary)
    text = "".join(page.text)
    assert "quick" in text and "feedbeef" in text and "seed offset" in text
    tables = page.result_tables()
    assert len(tables) == 2 and tables[0].startswith("Table IV") and all("PRIVILEGED" in t for t in tables)
    for name in ("table4.png", "similar-stacked.png"):
        assert any(link.endswith(name) and (index.parent / link).is_file() for link in page.links)


@pytest.mark.parametrize("kind", ["empty", "unknown", "missing", "incomplete", "no rounds", "bench without runs"])
def test_an_empty_or_unknown_folder_fails_naming_it_and_writes_nothing(tmp_path, kind):
    folder = tmp_path / "in"
    if kind != "missing":
        folder.mkdir()
    if kind == "unknown":
        (folder / "notes.txt").write_text("hello")
    if kind == "incomplete":
        _run_folder(folder)
        (folder / "rounds.jsonl").unlink()
    if kind == "no rounds":
        for name in ("run.json", "summary.json", "attempts.jsonl", "rounds.jsonl"):
            (folder / name).write_text("{}" if name.endswith(".json") else "")
    if kind == "bench without runs":
        (folder / "table3.json").write_text("{}")
    good = tmp_path / "good"
    _run_folder(good)
    out = tmp_path / "report"
    with pytest.raises(InputError, match=re.escape(str(folder))) as error:
        write_report([good, folder], out)
    assert "run folder" in str(error.value)
    assert not out.exists()
    assert kind != "missing" or not folder.exists()  # reading never creates the folder


def test_the_cli_writes_the_report_and_fails_cleanly_on_a_bad_folder(tmp_path, capsys):
    _run_folder(tmp_path / "run")
    assert main(["report", str(tmp_path / "run"), "--max-attempts", "1", "--out", str(tmp_path / "report")]) == 0
    assert (tmp_path / "report" / "index.html").is_file()
    capsys.readouterr()
    (tmp_path / "empty").mkdir()
    assert "it is empty" in cli_fails(["report", str(tmp_path / "empty"), "--out", str(tmp_path / "r2")], capsys)
    assert not (tmp_path / "r2").exists()


def test_a_real_browser_renders_the_completion_rates_and_the_page(tmp_path):
    chromium = shutil.which("chromium")
    if chromium is None:
        pytest.skip("Chromium is not installed (apt-get install chromium); the browser test is skipped")
    summary = _run_folder(tmp_path / "run")
    url = write_report([tmp_path / "run"], tmp_path / "report").resolve().as_uri()
    flags = [chromium, "--headless=new", "--no-sandbox", "--disable-gpu"]
    dom = subprocess.run([*flags, "--dump-dom", url], capture_output=True, text=True, timeout=180, check=True).stdout
    page = _Page(dom)
    _check_completion(page, summary)
    assert "attempt cards shown" in "".join(page.text)  # the filter script ran
    shot = tmp_path / "report.png"
    subprocess.run([*flags, f"--screenshot={shot}", "--window-size=1280,900", url], capture_output=True, timeout=180,
                   check=True)
    assert shot.is_file() and shot.stat().st_size > 10_000
