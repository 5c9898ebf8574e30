"""A finished training run as the small weights file the repository ships: `ssargsim train export`.

The file (`ssargsim.perception.grasping.weights`) carries, as metadata, what a model card needs:
the command lines of every piece of the run (`commands.txt`), its validation log (`log.jsonl`),
its cumulative training time, and the data it learnt from with its data card (`data.json`).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from ssargsim.errors import InputError, MissingDataError
from ssargsim.perception.grasping.weights import export_grasp_network, load_grasp_network
from ssargsim.provenance import git_commit


def export_run(run: Path, out: Path) -> Path:
    """Exports `run/last.pt` with the run's provenance to `out`; returns `out`."""
    run = Path(run)
    checkpoint = run / "last.pt"
    if not checkpoint.is_file():
        raise MissingDataError(f"{run}: no last.pt; give the --out folder of `ssargsim train argnet`")
    load_grasp_network(checkpoint)  # a clear error for a file that is no grasp network
    state = torch.load(checkpoint, map_location="cpu", weights_only=False)
    config = state.get("config")
    if not isinstance(config, dict):
        raise InputError(f"{checkpoint} has no training configuration; it was not written by `ssargsim train argnet`")
    log = run / "log.jsonl"
    commands = run / "commands.txt"
    data = run / "data.json"
    metadata = {
        "run": str(run),
        "commands": commands.read_text().splitlines() if commands.is_file() else [],
        "log": [json.loads(line) for line in log.read_text().splitlines()] if log.is_file() else [],
        "elapsed_s": float(state.get("elapsed_s", float("nan"))),
        "data": json.loads(data.read_text()) if data.is_file() else None,
        "exported_at_commit": git_commit(),
    }
    return export_grasp_network(checkpoint, out, metadata)
