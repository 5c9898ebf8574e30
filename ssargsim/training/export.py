"""A finished training run as the small weights file the repository ships: `ssargsim train export`.

The run's kind is told by its checkpoint: a grasp network (`ssargsim train argnet`, written by
`ssargsim.perception.grasping.weights`) or a segmentation network (`ssargsim train ssnet`,
`ssargsim.perception.segmentation.weights`). The file carries, as metadata, what a model card needs:
the command lines of every piece of the run (`commands.txt`), its validation log (`log.jsonl`),
its cumulative training time, the data it learnt from with its data card (`data.json`) and, for
a run started from other weights, their provenance (`init.json`).
"""

from __future__ import annotations

import json
from pathlib import Path

from ssargsim.errors import InputError, MissingDataError
from ssargsim.perception.grasping.weights import export_grasp_network, load_grasp_network
from ssargsim.perception.segmentation.weights import (
    KINDS as SEGMENTATION_KINDS, export_segmentation_network, load_segmentation_network,
)
from ssargsim.perception.weights_file import read_network_file
from ssargsim.provenance import git_commit


def export_run(run: Path, out: Path) -> Path:
    """Exports `run/last.pt` with the run's provenance to `out`; returns `out`."""
    run = Path(run)
    checkpoint = run / "last.pt"
    if not checkpoint.is_file():
        raise MissingDataError(f"{run}: no last.pt; give the --out folder of `ssargsim train argnet` or "
                               "`ssargsim train ssnet`")
    try:
        state = read_network_file(checkpoint)
    except InputError:  # no network file at all: the grasp loader below names the problem, as it did
        state = {"network": {}}
    segmentation = state["network"].get("kind") in SEGMENTATION_KINDS
    load, export = ((load_segmentation_network, export_segmentation_network) if segmentation
                    else (load_grasp_network, export_grasp_network))
    load(checkpoint)  # a clear error for a file that is no network of its kind
    config = state.get("config")
    if not isinstance(config, dict):
        raise InputError(f"{checkpoint} has no training configuration; it was not written by `ssargsim train "
                         f"{'ssnet' if segmentation else 'argnet'}`")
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
    if (start := run / "init.json").is_file():  # a fine-tuned run: where it started
        metadata["init"] = json.loads(start.read_text())
    return export(checkpoint, out, metadata)
