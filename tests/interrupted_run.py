"""Shared test helper: a training run killed right after its step-2 checkpoint, then resumed."""

import shutil
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest


def run_whole_and_resumed(module: ModuleType, train: Callable, data: Path, tmp_path: Path, config: object,
                          monkeypatch: pytest.MonkeyPatch) -> tuple[Path, Path]:
    """Trains `config` uninterrupted into tmp_path/a, keeping the checkpoint written at step 2; then
    resumes that checkpoint to the end in tmp_path/b, as if killed right after step 2. `module` is
    the training module whose `save_atomic` writes the checkpoints. Returns (a, b)."""
    saved = module.save_atomic

    def keep_step_two(state, path):
        saved(state, path)
        if state["step"] == 2:
            shutil.copy(path, tmp_path / "step2.pt")

    monkeypatch.setattr(module, "save_atomic", keep_step_two)
    train(data, tmp_path / "a", config, progress=False)
    resumed = tmp_path / "b"
    resumed.mkdir()
    shutil.copy(tmp_path / "step2.pt", resumed / "last.pt")
    train(data, resumed, config, progress=False)
    return tmp_path / "a", resumed
