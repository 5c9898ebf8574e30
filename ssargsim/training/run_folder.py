"""The provenance a training run keeps beside its checkpoint, shared by `train argnet` and `train
ssnet`: `data.json` (the data folder and its data card) and `commands.txt` (one line per resumed
piece). `ssargsim.training.export` reads them back; checkpoints are written with
`ssargsim.perception.weights_file.save_atomic`."""

from __future__ import annotations

import json
from pathlib import Path


def record_data_and_command(out: Path, data: Path, command: str | None, **extra: object) -> dict | None:
    """Writes `out/data.json` (data path, its `dataset.json` card, `extra`) and appends `command` to
    `out/commands.txt`; returns the card (None if the data has none)."""
    card_path = Path(data) / "dataset.json"
    card = json.loads(card_path.read_text()) if card_path.is_file() else None
    (out / "data.json").write_text(json.dumps({"path": str(Path(data).resolve()), **extra, "card": card}, indent=1))
    if command:
        with (out / "commands.txt").open("a") as commands:
            commands.write(command + "\n")
    return card
