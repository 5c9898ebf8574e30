"""The `--run NAME=DIR` arguments of the scripts that tabulate run folders side by side."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_run_argument(parser: argparse.ArgumentParser) -> None:
    """--run NAME=DIR, repeatable and required (a bare DIR is named after its folder)."""
    parser.add_argument("--run", action="append", required=True, metavar="NAME=DIR",
                        help="a run folder holding attempts.jsonl (repeatable)")


def attempt_lines(parser: argparse.ArgumentParser, items: list[str]) -> tuple[dict[str, str], dict[str, list[str]]]:
    """The runs' sources (name -> folder) and the non-empty lines of each one's attempts.jsonl,
    by name; `parser.error` names a folder without that file."""
    sources = dict(item.split("=", 1) if "=" in item else (Path(item).name, item) for item in items)
    lines = {}
    for name, folder in sources.items():
        path = Path(folder) / "attempts.jsonl"
        if not path.is_file():
            parser.error(f"{path} does not exist; give a run folder (runs/<planner> of a bench)")
        lines[name] = [line for line in path.read_text().splitlines() if line.strip()]
    return sources, lines
