"""Where ssargsim finds its inputs and caches; every path can be overridden by a variable."""

from __future__ import annotations

import os
from pathlib import Path

from ssargsim.errors import MissingDataError

REPO_ROOT = Path(__file__).resolve().parent.parent
ASSETS_DIR = REPO_ROOT / "assets"
CELL_ASSETS_DIR = ASSETS_DIR / "ur5e_robotiq"
OBJECT_ASSETS_DIR = ASSETS_DIR / "objects"
SCENES_DIR = REPO_ROOT / "scenes"
SHARED_DIR = REPO_ROOT.parent / "shared"


def cache_dir() -> Path:
    """Cache for derived data (convex decompositions); `SSARGSIM_CACHE`, else ~/.cache/ssargsim."""
    path = Path(os.environ.get("SSARGSIM_CACHE", Path.home() / ".cache" / "ssargsim"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def ycb_root() -> Path:
    """The YCB object folders: `SSARGSIM_YCB_ROOT`, else ../shared/ycb beside the repository."""
    env = os.environ.get("SSARGSIM_YCB_ROOT")
    path = Path(env) if env else SHARED_DIR / "ycb"
    if not (path / "masses_kg.json").is_file():
        raise MissingDataError(
            f"YCB objects not found at {path} (no masses_kg.json). Set SSARGSIM_YCB_ROOT to a folder "
            "with one sub-folder per object (textured.obj, texture_map.png) and masses_kg.json."
        )
    return path


def ensure_menagerie_root() -> Path:
    """Points `MENAGERIE_ROOT` at ../shared/menagerie when unset and that folder exists.

    The mujoco-menagerie package reads `MENAGERIE_ROOT`; without it, it would try to download.
    """
    env = os.environ.get("MENAGERIE_ROOT")
    if env:
        root = Path(env)
    else:
        root = SHARED_DIR / "menagerie"
        if root.is_dir():
            os.environ["MENAGERIE_ROOT"] = str(root)
    for model in ("universal_robots_ur5e", "robotiq_2f85"):
        if not (root / model).is_dir():
            raise MissingDataError(
                f"MuJoCo Menagerie model {model!r} not found under {root}. Set MENAGERIE_ROOT to a "
                "menagerie checkout holding universal_robots_ur5e/ and robotiq_2f85/."
            )
    return root
