"""A self-contained static HTML report of run folders and bench folders.

`write_report` reads each input through the project's readers (`RunFolder`, summary.json, the
bench JSON files), renders one page, and writes `<out>/index.html` with copies of the images and
MP4s it shows under `<out>/media/` (relative links only: no server, no network). The page holds,
per run, its provenance and a Table III style table (the Markdown tables' number formats), a
Table IV table and the collision ablation's paired difference for bench folders that have them,
the bar charts and panels, and a gallery of attempts (key frames, outcome, target, the 7-DoF
grasp, the round's video) with planner / group / outcome filters. Privileged planners carry a
PRIVILEGED badge wherever they appear.
"""

from __future__ import annotations

import html
import json
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ssargsim import __version__
from ssargsim.bench.harness import RunFolder
from ssargsim.bench.metrics import OVERALL
from ssargsim.bench.records import AttemptRecord, RoundRecord
from ssargsim.bench.tables import PAPER_TABLE3, format_interval, format_value, table3_rows
from ssargsim.errors import InputError, MetricInputError, UnknownPlannerError
from ssargsim.outcomes import NOT_EXECUTED, Outcome
from ssargsim.planning.registry import degrees_of_freedom

RUN_FILES = ("run.json", "summary.json", "attempts.jsonl", "rounds.jsonl")
BENCH_FILES = ("table3.json", "table4.json", "collision_ablation.json")
KEY_FRAMES = ("before", "grasp", "lift")
EXPECTED = (f"a run folder ({', '.join(RUN_FILES)}; written by `ssargsim run`) or a bench folder "
            f"({' or '.join(BENCH_FILES)} and runs/<planner>/; written by `ssargsim bench`)")


@dataclass(frozen=True)
class ReportConfig:
    """Options of the report."""

    max_attempts_per_group: int = 24
    """Attempt cards shown per run and group; the rest are counted, not shown."""

    def __post_init__(self) -> None:
        if isinstance(self.max_attempts_per_group, bool) or not isinstance(self.max_attempts_per_group, int) \
                or self.max_attempts_per_group < 0:
            raise InputError(f"max_attempts_per_group must be a whole number >= 0, got {self.max_attempts_per_group!r}")


@dataclass(frozen=True)
class RunInput:
    """One run folder: run.json, summary.json and its finished rounds and their attempts."""

    path: Path
    run: dict[str, Any]
    summary: dict[str, Any]
    rounds: tuple[RoundRecord, ...]
    attempts: tuple[AttemptRecord, ...]

    @property
    def planner(self) -> str:
        return str(self.run.get("config", {}).get("planner") or self.summary.get("planner") or self.path.name)

    @property
    def privileged(self) -> bool:
        return bool(self.run.get("config", {}).get("privileged", self.summary.get("privileged", False)))


@dataclass(frozen=True)
class BenchInput:
    """One bench folder: its table JSON files, bar charts, panels and run folders."""

    path: Path
    tables: dict[str, dict[str, Any]]
    """File stem (table3, table4, collision_ablation) -> its parsed JSON."""
    charts: tuple[Path, ...]
    panels: tuple[Path, ...]
    runs: tuple[RunInput, ...]


def _json(path: Path, folder: Path) -> dict[str, Any]:
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise InputError(f"{folder}: {path.name} cannot be read ({error}); expected {EXPECTED}") from None
    if not isinstance(data, dict):
        raise InputError(f"{folder}: {path.name} is not a JSON object; expected {EXPECTED}")
    return data


def read_run(path: Path) -> RunInput:
    """A run folder's files; InputError if one is missing, malformed or it has no finished round."""
    missing = [name for name in RUN_FILES if not (path / name).is_file()]
    if missing:
        raise InputError(f"{path} is not a complete run folder: {', '.join(missing)} missing; expected {EXPECTED}")
    folder = RunFolder(path)  # the folder exists: nothing is created
    try:
        rounds = folder.finished_rounds()
        attempts = folder.attempts()
    except MetricInputError as error:
        raise InputError(f"{path}: {error}") from None
    if not rounds:
        raise InputError(f"{path} has no finished round in rounds.jsonl; expected a run folder with results")
    summary = _json(path / "summary.json", path)
    if not isinstance(summary.get("by_scenario"), dict) or OVERALL not in summary["by_scenario"]:
        raise InputError(f"{path}: summary.json has no by_scenario table; was it written by `ssargsim run`?")
    done = {r.key for r in rounds}
    kept = sorted((a for a in attempts if (a.scenario, a.round) in done), key=lambda a: (a.scenario, a.round, a.attempt))
    return RunInput(path, _json(path / "run.json", path), summary, tuple(sorted(rounds, key=lambda r: r.key)),
                    tuple(kept))


def read_bench(path: Path) -> BenchInput:
    """A bench folder's table JSON files, charts, panels and run folders (runs/<planner>/)."""
    tables = {name[: -len(".json")]: _json(path / name, path) for name in BENCH_FILES if (path / name).is_file()}
    runs_dir = path / "runs"
    run_dirs = sorted(p for p in runs_dir.iterdir() if p.is_dir()) if runs_dir.is_dir() else []
    if not run_dirs:
        raise InputError(f"{path} has {', '.join(f'{t}.json' for t in tables)} but no run folder under runs/<planner>/; "
                         f"expected {EXPECTED}")
    return BenchInput(path, tables, tuple(sorted(path.glob("*.png"))), tuple(sorted((path / "panels").glob("*.png"))),
                      tuple(read_run(p) for p in run_dirs))


def read_input(path: Path) -> RunInput | BenchInput:
    """The run folder or bench folder at `path`; InputError naming it if it is neither."""
    path = Path(path)
    if not path.is_dir():
        raise InputError(f"{path} is not a folder; expected {EXPECTED}")
    if any((path / name).is_file() for name in BENCH_FILES):
        return read_bench(path)
    if any((path / name).is_file() for name in RUN_FILES):
        return read_run(path)
    why = "it is empty" if not any(path.iterdir()) else "none of the files named below is in it"
    raise InputError(f"{path} holds no run or bench results ({why}); expected {EXPECTED}")


def _e(value: Any) -> str:
    return html.escape(str(value))


def _badge(privileged: bool) -> str:
    return ' <span class="badge">PRIVILEGED</span>' if privileged else ""


def _attrs(**values: Any) -> str:
    return "".join(f' data-{k}="{_e(v)}"' for k, v in values.items())


class _Media:
    """The files the page shows: each copied once to media/<source folder number>/<name>."""

    def __init__(self) -> None:
        self.copies: dict[Path, str] = {}
        self._prefixes: dict[Path, str] = {}

    def link(self, source: Path) -> str:
        """The page's relative link to a copy of `source`."""
        source = source.resolve()
        if source not in self.copies:
            prefix = self._prefixes.setdefault(source.parent, f"{len(self._prefixes):03d}")
            self.copies[source] = f"media/{prefix}/{source.name}"
        return html.escape(self.copies[source])

    def write(self, out: Path) -> None:
        for source, target in self.copies.items():
            (out / target).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(source, out / target)


def _commit(entry: Any) -> str:
    if entry is None:
        return "n/a"
    if isinstance(entry, dict):
        return f"{entry.get('commit')}{' (dirty)' if entry.get('dirty') else ''}"
    return str(entry)


def _definitions(items: Sequence[tuple[str, str]]) -> str:
    """A <dl> of already escaped values."""
    return '<dl class="provenance">' + "".join(f"<dt>{_e(k)}</dt><dd>{v}</dd>" for k, v in items) + "</dl>"


def _run_provenance(run: RunInput, label: str) -> str:
    config = run.run.get("config", {})
    privileges = ", ".join(str(p) for p in config.get("privileges", [])) or "none"
    versions = run.run.get("versions", {})
    weights = "<br>".join(f"{_e(role)}: <code>{_e(w.get('file', '?'))}</code> "
                          f"sha256 <code>{_e(str(w.get('sha256', '?'))[:16])}</code>"
                          for role, w in config.get("weights", {}).items())
    items = [("planner", f"<code>{_e(label)}</code>{_badge(run.privileged)}"),
             ("privileges", _e(privileges)),
             ("weights", weights or ("none" if "weights" in config else "not recorded (a run from before they were)")),
             ("folder", f"<code>{_e(run.path)}</code>"),
             ("commits", "<br>".join(f"<code>{_e(_commit(c))}</code>" for c in run.run.get("commits", [])) or "n/a"),
             ("versions", ", ".join(f"{_e(k)} {_e(v)}" for k, v in versions.items()) or "n/a"),
             ("python", _e(run.run.get("python", "n/a"))),
             ("rounds / attempts", f"{len(run.rounds)} / {len(run.attempts)}")]
    return _definitions(items)


def _completion(s: dict[str, Any], planner: str, group: str) -> str:
    """A C_R cell with its interval and the raw value in data attributes."""
    value = s.get("completion_rate")
    raw = "" if value is None else repr(float(value))
    return (f'<td class="cr"{_attrs(metric="completion_rate", planner=planner, group=group)} data-value="{raw}">'
            f'{_e(format_value(s, "completion_rate"))} <span class="ci">{_e(format_interval(s))}</span></td>')


def _table3(run: RunInput, label: str) -> str:
    head = ("Objects / Scene", "Rounds", "N_O", "SG+FG", "FG", "C_R [95 %]", "DR", "Lost", "Collisions / attempt",
            "Disturbance (mm)", "Response median / p95 (s)", "Paper: scenes, N_O, SG+FG, FG, C_R")
    rows = []
    for group, s in table3_rows(run.summary).items():
        paper = PAPER_TABLE3.get(group)
        paper_cell = "" if paper is None else f"{paper[0]}, {paper[1]}, {paper[2]}, {paper[3]}, {100 * paper[4]:.1f} %"
        response = "n/a" if s.get("response_time_median_s") is None else \
            f"{s['response_time_median_s']:.3f} / {s['response_time_p95_s']:.3f}"
        cells = [s["rounds"], s["n_objects"], s["attempts"], s["failures"]]
        rows.append(
            f'<tr class="{"overall" if group == OVERALL else ""}"><th>{_e(group)}</th>'
            + "".join(f"<td>{_e(c)}</td>" for c in cells) + _completion(s, label, group)
            + "".join(f"<td>{_e(c)}</td>" for c in (
                format_value(s, "declutter_rate"), s["lost"], format_value(s, "collisions_per_attempt", 2, 1.0, ""),
                format_value(s, "mean_disturbance_m", 1, 1000.0, ""), response))
            + f'<td class="paper">{_e(paper_cell)}</td></tr>')
    return (f'<div class="scroll"><table><caption>Table III — <code>{_e(label)}</code>{_badge(run.privileged)}</caption>'
            "<thead><tr>" + "".join(f"<th>{_e(h)}</th>" for h in head) + "</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table></div>")


def _dof(planner: str) -> str:
    """The planner's grasp DoF, or n/a when its module is not importable where the report is made."""
    try:
        return str(degrees_of_freedom(planner))
    except UnknownPlannerError:
        return "n/a"


def _table4(results: dict[str, Any]) -> str:
    planners = {p: rows for p, rows in results.items() if not p.startswith("_") and isinstance(rows, dict)}
    groups = list(dict.fromkeys(g for rows in planners.values() for g in rows))
    lines = []
    for planner, rows in planners.items():
        privileged = any(s.get("privileged") for s in rows.values())
        cells = "".join(_completion(rows[g], planner, g) if g in rows else "<td>n/a</td>" for g in groups)
        lines.append(f"<tr><th><code>{_e(planner)}</code>{_badge(privileged)}</th><td>{'yes' if privileged else 'no'}</td>"
                     f"<td>{_dof(planner)}</td>{cells}</tr>")
    return ('<div class="scroll"><table><caption>Table IV — C_R per planner and group</caption><thead><tr>'
            "<th>Method</th><th>Privileged</th><th>DoF</th>" + "".join(f"<th>{_e(g)} C_R [95 %]</th>" for g in groups)
            + "</tr></thead><tbody>" + "".join(lines) + "</tbody></table></div>")


def _ablation(result: dict[str, Any]) -> str:
    lines = []
    for planner, rows in result.get("by_planner", {}).items():
        privileged = any(s.get("privileged") for s in rows.values())
        for group, s in rows.items():
            lines.append(f'<tr><th><code>{_e(planner)}</code>{_badge(privileged)}</th><td class="name">{_e(group)}</td>'
                         + _completion(s, planner, group)
                         + "".join(f"<td>{_e(c)}</td>" for c in (
                             format_value(s, "collisions_per_attempt", 2, 1.0, ""), format_value(s, "collision_attempt_fraction"),
                             format_value(s, "mean_disturbance_m", 1, 1000.0, ""))) + "</tr>")
    paired, planners = result.get("paired_difference"), result.get("planners", ["?", "?"])
    text = "" if not isinstance(paired, dict) else (
        f"<p>Paired difference of C_R (<code>{_e(planners[0])}</code> minus <code>{_e(planners[-1])}</code>, same "
        f"scenes): {100 * paired['difference']:+.1f} points, 95 % paired cluster bootstrap "
        f"[{100 * paired['ci95_low']:+.1f}, {100 * paired['ci95_high']:+.1f}] over {_e(paired['paired_rounds'])} rounds.</p>")
    return ('<div class="scroll"><table><caption>Collision-free strategy ablation</caption><thead><tr><th>Planner</th>'
            "<th>Group</th><th>C_R [95 %]</th><th>Collisions / attempt</th><th>Attempts with a collision</th>"
            "<th>Disturbance (mm)</th></tr></thead><tbody>" + "".join(lines) + "</tbody></table></div>" + text)


def _figures(paths: Sequence[Path], media: _Media, kind: str) -> str:
    return f'<div class="{kind}">' + "".join(
        f'<figure><a href="{media.link(p)}"><img src="{media.link(p)}" alt="{_e(p.stem)}"></a>'
        f"<figcaption>{_e(p.name)}</figcaption></figure>" for p in paths) + "</div>"


def _numbers(values: Any, digits: int = 3) -> str:
    try:
        return ", ".join(f"{float(v):.{digits}f}" for v in values)
    except (TypeError, ValueError):
        return _e(values)


def _card(a: AttemptRecord, label: str, videos: Path, media: _Media) -> str:
    stem = f"{a.scenario}_r{a.round:02d}_a{a.attempt:02d}"
    paths = [(phase, videos / f"{stem}_{phase}.png") for phase in KEY_FRAMES]
    frames = "".join(f'<figure><a href="{media.link(p)}"><img loading="lazy" src="{media.link(p)}" alt="{phase}"></a>'
                     f"<figcaption>{phase}</figcaption></figure>" for phase, p in paths if p.is_file())
    grasp = a.grasp or {}
    rows = [("position (m)", _numbers(grasp["position"])) if "position" in grasp else None,
            ("rotvec (rad)", _numbers(grasp["rotvec"])) if "rotvec" in grasp else None,
            ("width (m)", _numbers([grasp["width"]])) if "width" in grasp else None,
            ("collisions", _e(a.collisions)) if a.executed else None,
            ("disturbance (mm)", f"{1000 * a.disturbance_m:.1f}") if a.disturbance_m is not None and a.executed else None,
            ("error", _e(a.planner_error or a.error)) if a.planner_error or a.error else None]
    table = "".join(f"<tr><th>{k}</th><td>{v}</td></tr>" for k, v in filter(None, rows))
    kind = "success" if a.outcome is Outcome.SUCCESS else "idle" if a.outcome in NOT_EXECUTED else "failure"
    return (f'<article class="card"{_attrs(planner=label, group=a.scenario, outcome=a.outcome.value)}>'
            f'<div class="frames">{frames or "<p class=note>no key frames</p>"}</div>'
            f'<p><span class="outcome {kind}">{_e(a.outcome.value)}</span> attempt {a.attempt} · target '
            f"<b>{_e(a.target_name or 'none')}</b></p>"
            f'<table class="grasp">{table or "<tr><td>no grasp</td></tr>"}</table></article>')


def _gallery(run: RunInput, label: str, media: _Media, config: ReportConfig) -> str:
    videos = run.path / "videos"
    blocks = []
    for group in (g for g in table3_rows(run.summary) if g != OVERALL):
        attempts = [a for a in run.attempts if a.scenario == group]
        shown = attempts[: config.max_attempts_per_group]
        left = len(attempts) - len(shown)
        note = f"{len(shown)} of {len(attempts)} attempts shown" + (
            f"; {left} left out (--max-attempts {config.max_attempts_per_group})" if left else "")
        rounds = []
        for r in (r for r in run.rounds if r.scenario == group):
            cards = [_card(a, label, videos, media) for a in shown if a.round == r.round]
            if not cards:
                continue
            video = videos / f"{group}_r{r.round:02d}.mp4"
            player = (f'<video controls preload="metadata" src="{media.link(video)}"></video>'
                      f' <a href="{media.link(video)}">{_e(video.name)}</a>' if video.is_file() else "")
            rounds.append(f'<div class="round"><div class="round-head"><p>round {r.round} · seed {r.seed} · '
                          f"{r.n_objects} objects · {r.successes} of {r.attempts} attempts succeeded · "
                          f'{_e(r.end_reason)}</p>{player}</div><div class="cards">{"".join(cards)}</div></div>')
        blocks.append(f'<div class="gallery"{_attrs(planner=label, group=group)}><h4>{_e(group)} '
                      f'<span class="note">{note}</span></h4>{"".join(rounds)}</div>')
    return "".join(blocks)


def _run_summary(run: RunInput, label: str) -> str:
    return (f'<section class="run"><h3>Run <code>{_e(label)}</code>{_badge(run.privileged)}</h3>'
            f"{_run_provenance(run, label)}{_table3(run, label)}</section>")


def _run_gallery(run: RunInput, label: str, media: _Media, config: ReportConfig) -> str:
    return (f'<section class="run"><h3>Attempts of <code>{_e(label)}</code>{_badge(run.privileged)}</h3>'
            f"{_gallery(run, label, media, config)}</section>")


def _bench_section(bench: BenchInput, labels: dict[Path, str], media: _Media, config: ReportConfig) -> str:
    provenance = next((t["_provenance"] for t in bench.tables.values() if isinstance(t.get("_provenance"), dict)), {})
    items = [("folder", f"<code>{_e(bench.path)}</code>"), ("tables", _e(", ".join(f"{t}.json" for t in bench.tables)))]
    items += [(key.replace("_", " "), _e(_commit(value) if key == "commit" else
                                         ", ".join(map(str, value)) if isinstance(value, list) else value))
              for key, value in provenance.items()]
    parts = [f'<section class="bench"><h2>Bench folder <code>{_e(bench.path.name)}</code></h2>', _definitions(items)]
    if "table4" in bench.tables:
        parts.append(_table4(bench.tables["table4"]))
    if "collision_ablation" in bench.tables:
        parts.append(_ablation(bench.tables["collision_ablation"]))
    parts += [_run_summary(run, labels[run.path]) for run in bench.runs]
    if bench.charts:
        parts.append("<h3>Bar charts</h3>" + _figures(bench.charts, media, "charts"))
    if bench.panels:
        parts.append("<h3>Panels</h3>" + _figures(bench.panels, media, "panels"))
    parts += [_run_gallery(run, labels[run.path], media, config) for run in bench.runs]
    return "".join(parts) + "</section>"


def _run_folder_section(run: RunInput, label: str, media: _Media, config: ReportConfig) -> str:
    return (f'<section class="bench"><h2>Run folder <code>{_e(run.path.name)}</code></h2>'
            f"{_run_summary(run, label)}{_run_gallery(run, label, media, config)}</section>")


def _labels(runs: Sequence[RunInput]) -> dict[Path, str]:
    """Each run's name on the page: its planner, with its folder where two folders share a planner."""
    folders: dict[str, set[Path]] = {}
    for run in runs:
        folders.setdefault(run.planner, set()).add(run.path.resolve())
    return {run.path: run.planner if len(folders[run.planner]) == 1 else f"{run.planner} ({run.path})" for run in runs}


def _select(name: str, values: Sequence[str]) -> str:
    options = "".join(f'<option value="{_e(v)}">{_e(v)}</option>' for v in values)
    return f'<label>{name} <select data-filter="{name}"><option value="">all</option>{options}</select></label>'


STYLE = """
body{font:14px/1.45 system-ui,-apple-system,"Segoe UI",Roboto,sans-serif;margin:0;color:#1d2330;background:#f5f6f8}
main{max-width:1400px;margin:0 auto;padding:0 20px 40px}
header{position:sticky;top:0;z-index:2;background:#1d2330;color:#fff;padding:10px 20px}
header h1{font-size:18px;margin:0 12px 0 0;display:inline}
header .filters{display:inline-flex;gap:14px;flex-wrap:wrap;align-items:center}
header select{font:inherit;padding:2px 4px}
h2{font-size:20px;border-bottom:2px solid #1d2330;padding-bottom:4px;margin-top:32px}
h3{font-size:16px;margin:24px 0 8px}
h4{font-size:15px;margin:18px 0 6px}
section.run{background:#fff;border:1px solid #d8dbe2;border-radius:6px;padding:4px 16px 12px;margin:16px 0}
code{font:12px ui-monospace,Menlo,Consolas,monospace;background:#eef0f4;padding:1px 4px;border-radius:3px}
.badge{display:inline-block;background:#b42318;color:#fff;font-size:11px;font-weight:700;letter-spacing:.04em;
padding:1px 6px;border-radius:3px;vertical-align:middle}
dl.provenance{display:grid;grid-template-columns:max-content 1fr;gap:2px 12px;margin:8px 0;font-size:13px}
dl.provenance dt{font-weight:600;color:#555}dl.provenance dd{margin:0}
.scroll{overflow-x:auto}
table{border-collapse:collapse;margin:8px 0;font-size:13px;background:#fff}
caption{text-align:left;font-weight:600;padding:4px 0}
th,td{border:1px solid #d8dbe2;padding:3px 8px;text-align:right;white-space:nowrap}
th:first-child,thead th{text-align:left}thead th{background:#eef0f4;white-space:normal;vertical-align:bottom}
tr.overall{font-weight:700;background:#f7f8fa}td.cr{background:#f0f6ff}.ci{color:#555;font-weight:400}
td.paper{color:#777}td.name{text-align:left}
.charts,.panels{display:flex;flex-direction:column;gap:12px}
figure{margin:0}.charts img{max-width:min(100%,960px)}.panels img{max-width:100%}
.charts img,.panels img{border:1px solid #d8dbe2;background:#fff}
figcaption{font-size:12px;color:#555}
.note{font-size:12px;color:#666;font-weight:400}
.round-head{display:flex;gap:12px;align-items:center;flex-wrap:wrap;margin:10px 0 6px}
.round-head p{margin:0;font-weight:600}.round-head video{width:320px;max-width:100%;background:#000}
.cards{display:grid;grid-template-columns:repeat(auto-fill,minmax(380px,1fr));gap:10px}
.card{border:1px solid #d8dbe2;border-radius:6px;padding:8px;background:#fafbfc}
.card p{margin:6px 0}
.frames{display:flex;gap:4px}.frames figure{flex:1;min-width:0}.frames img{width:100%;display:block;border-radius:3px}
.outcome{display:inline-block;padding:0 6px;border-radius:3px;color:#fff;font-weight:600}
.outcome.success{background:#1a7f37}.outcome.failure{background:#c4501b}.outcome.idle{background:#6e7781}
table.grasp{margin:0}table.grasp th{font-weight:500;color:#555;text-align:left}
table.grasp th,table.grasp td{border:none;padding:0 8px 0 0;font-size:12px}
[hidden]{display:none!important}
"""

SCRIPT = """
const selects = [...document.querySelectorAll("select[data-filter]")];
function applyFilters() {
  const wanted = selects.map(s => [s.dataset.filter, s.value]);
  let shown = 0;
  for (const card of document.querySelectorAll(".card")) {
    card.hidden = !wanted.every(([key, value]) => !value || card.dataset[key] === value);
    shown += card.hidden ? 0 : 1;
  }
  for (const block of document.querySelectorAll(".round, .gallery")) {
    const matches = wanted.every(([key, value]) => !value || !(key in block.dataset) || block.dataset[key] === value);
    block.hidden = !matches || (block.querySelector(".card") !== null && !block.querySelector(".card:not([hidden])"));
  }
  document.getElementById("shown").textContent = shown + " attempt cards shown";
}
selects.forEach(s => s.addEventListener("change", applyFilters));
applyFilters();
"""


def _render(inputs: Sequence[RunInput | BenchInput], media: _Media, config: ReportConfig = ReportConfig()) -> str:
    """The page of the inputs; registers in `media` the files it links to."""
    runs = [run for item in inputs for run in (item.runs if isinstance(item, BenchInput) else (item,))]
    labels = _labels(runs)
    sections = [_bench_section(item, labels, media, config) if isinstance(item, BenchInput)
                else _run_folder_section(item, labels[item.path], media, config)
                for item in inputs]
    planners = list(dict.fromkeys(labels[run.path] for run in runs))
    groups = list(dict.fromkeys(a.scenario for run in runs for a in run.attempts))
    outcomes = [o.value for o in Outcome if any(a.outcome is o for run in runs for a in run.attempts)]
    privileged = list(dict.fromkeys(labels[run.path] for run in runs if run.privileged))
    warning = "" if not privileged else (
        f'<p><span class="badge">PRIVILEGED</span> {_e(", ".join(privileged))}: ground truth or simulator access; '
        "not comparable with the perception planners.</p>")
    listing = "".join(f"<li><code>{_e(item.path)}</code></li>" for item in inputs)
    return ('<!doctype html>\n<html lang="en"><head><meta charset="utf-8">'
            '<meta name="viewport" content="width=device-width, initial-scale=1"><title>ssargsim report</title>'
            f"<style>{STYLE}</style></head><body><header><h1>ssargsim report</h1><span class=\"filters\">"
            f'{_select("planner", planners)}{_select("group", groups)}{_select("outcome", outcomes)}'
            '<span id="shown" class="note"></span></span></header><main>'
            f"<p>Made by ssargsim {_e(__version__)} from:</p><ul>{listing}</ul>{warning}"
            "<p class=\"note\">C_R = SG/(SG+FG): successful grasps over attempts, every planning cycle counted; "
            "the interval is a 95 % cluster bootstrap over rounds. The paper's values are its real-robot results, "
            "for comparison only.</p>"
            + "".join(sections) + f"</main><script>{SCRIPT}</script></body></html>\n")


def write_report(inputs: Sequence[Path], out: Path, config: ReportConfig = ReportConfig()) -> Path:
    """Reads every input (all checked before anything is written), writes `out/index.html` and the
    media it shows under `out/media/`; returns the index.html path."""
    if not inputs:
        raise InputError(f"no input folder given; give one or more, each {EXPECTED}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError(f"--out {out} is a file; give a folder path")
    items = [read_input(Path(p)) for p in inputs]
    media = _Media()
    page = _render(items, media, config)
    out.mkdir(parents=True, exist_ok=True)
    media.write(out)
    index = out / "index.html"
    index.write_text(page, encoding="utf-8")
    return index
