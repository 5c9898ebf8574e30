"""The weights files of the project's networks (grasp and segmentation): reading, the shipped
folder and names, and the small shipped form.

A file (torch.save) is a dict with at least `network` (`kind` and `config`) and `model` (the state
dict); each network family adds its own records (`ssargsim.perception.grasping.weights`,
`ssargsim.perception.segmentation.weights`). The shipped form keeps the records, the step, the
training `config` and an exporter's `metadata`, without the optimiser; with `half`, the weights
in float16 (half the bytes; they load into a float32 model) and the batch-norm running statistics
in float32 (a variance of 1e-5 is below float16's normal range). The grasp networks ship in
float32 (a few MB: their predictions stay exact), the segmentation networks in float16 (< 30 MB).
"""

from __future__ import annotations

import os
import pickle
from collections.abc import Iterable
from pathlib import Path

import torch

from ssargsim.errors import InputError, MissingDataError
from ssargsim.paths import ASSETS_DIR

_FULL_PRECISION = ("running_mean", "running_var")


def weights_dir() -> Path:
    """The folder of the shipped weights (`<name>.pt`, each with a model card `<name>.md`):
    `SSARGSIM_WEIGHTS_DIR`, else the repository's assets/weights."""
    return Path(os.environ.get("SSARGSIM_WEIGHTS_DIR", ASSETS_DIR / "weights"))


def resolve_shipped(text: str, shipped: tuple[str, ...], default: str, trainer: str) -> Path:
    """The file of a `--weights` value: a shipped name (`default` means `default`) or a path."""
    name = default if text == "default" else text
    if name not in shipped:
        return Path(text)
    path = weights_dir() / f"{name}.pt"
    if not path.is_file():
        raise MissingDataError(f"the shipped {name} weights are missing ({path}); restore them from the repository "
                               f"or pass --weights <run>/last.pt from `{trainer}`")
    return path


def read_network_file(path: Path | str) -> dict:
    """The dict of a network weights file, or a clear MissingDataError / InputError."""
    path = Path(path)
    if not path.is_file():
        raise MissingDataError(f"{path}: no such weights file; give a last.pt of `ssargsim train ...` or a file "
                               "under assets/weights/")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except (OSError, EOFError, pickle.UnpicklingError, RuntimeError, ValueError) as error:
        raise InputError(f"{path} is not a network weights file ({type(error).__name__}: "
                         f"{str(error).splitlines()[0] if str(error) else 'unreadable'})") from None
    if not isinstance(state, dict) or not isinstance(state.get("network"), dict) or "model" not in state:
        raise InputError(f"{path} is not a network weights file (no 'network' and 'model' entries)")
    return state


def write_shipped(state: dict, records: Iterable[str], out: Path | str, metadata: dict | None = None,
                  half: bool = False) -> Path:
    """Writes the shipped form of a checkpoint's dict to `out` (atomically); returns `out`."""
    out = Path(out)
    shipped = {key: state[key] for key in (*records, "step", "config", "parameters") if key in state}
    shipped["model"] = {k: v.half() if half and v.is_floating_point() and not k.endswith(_FULL_PRECISION) else v
                        for k, v in state["model"].items()}
    shipped["metadata"] = dict(metadata or {})
    out.parent.mkdir(parents=True, exist_ok=True)
    save_atomic(shipped, out)
    return out


def save_atomic(obj: object, path: Path | str) -> None:
    """torch.save through a temporary file and a rename: a kill leaves the previous file whole."""
    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)
