"""Scenario files (TOML): which objects, how they are arranged, how many per round, which seeds.

A file holds one or more groups under `[groups.<name>]`. A group is addressed by its name (searched
in every `scenes/*.toml`) or as `path/to/file.toml:group`.

Keys of a group (defaults in brackets):
  split = "similar" | "unknown" | "adversarial" | "extra"   (or `objects`)
  objects = ["apple", ...]         list by name instead of a split (sampled without replacement)
  arrangement = "adjacent" | "stacked"
  stacking = "layer" | "heap"      how a stacked pile is built: "layer" drops the upper half onto the
                                   base layer at once; "heap" drops the upper three quarters one at a
                                   time onto the top of the settled pile (stacked only) ["layer"]
  counts = [8, 10, 12]             objects per round; round k uses counts[k % len(counts)]
  rounds = 9
  seed = 0                         base seed; round k of seed s is derived from (s, k)
  attempt_budget_factor = 3        a round ends after factor x objects attempts [3]
  consecutive_failure_limit = 0    VGN-style stop after k consecutive failures (0 = off) [0]
  extra_objects = ["dir", ...]     extra object roots, relative to the file [[]]
  friction_scale = 1.0             factor on the friction of every contact an object makes: objects, pads, table (> 0) [1.0]
  graspable_poses = false          prefer resting poses a top-down grasp fits (else piles are
                                   natural: poses drawn by their stable-pose probability) [false]
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

from ssargsim.errors import ScenarioError
from ssargsim.paths import SCENES_DIR

ARRANGEMENTS = ("adjacent", "stacked")
STACKINGS = ("layer", "heap")
_KEYS = {
    "split", "objects", "arrangement", "counts", "rounds", "seed",
    "attempt_budget_factor", "consecutive_failure_limit", "extra_objects", "description", "friction_scale",
    "graspable_poses", "stacking",
}


@dataclass(frozen=True)
class Scenario:
    """One group of a scenario file."""

    name: str
    source: str
    """File the group came from."""
    arrangement: str
    counts: tuple[int, ...]
    rounds: int
    seed: int
    split: str | None = None
    objects: tuple[str, ...] = ()
    attempt_budget_factor: int = 3
    consecutive_failure_limit: int = 0
    extra_objects: tuple[str, ...] = ()
    description: str = ""
    friction_scale: float = 1.0
    """Factor on every object's material sliding friction."""
    graspable_poses: bool = False
    """Prefer resting poses a top-down grasp fits; False draws poses by probability alone."""
    stacking: str = "layer"
    """How a stacked pile is built (`STACKINGS`): a base layer and a batch dropped on it, or a heap
    dropped one object at a time onto the settled pile's top."""

    def count(self, round_index: int) -> int:
        """Objects in round `round_index` (0-based): the counts cycle."""
        return self.counts[round_index % len(self.counts)]

    def to_dict(self) -> dict:
        return {
            "name": self.name, "source": self.source, "arrangement": self.arrangement,
            "counts": list(self.counts), "rounds": self.rounds, "seed": self.seed, "split": self.split,
            "objects": list(self.objects), "attempt_budget_factor": self.attempt_budget_factor,
            "consecutive_failure_limit": self.consecutive_failure_limit,
            "extra_objects": list(self.extra_objects), "friction_scale": self.friction_scale,
            "graspable_poses": self.graspable_poses, "stacking": self.stacking,
        }


def _bad(path: Path, group: str, key: str, value: object, why: str) -> ScenarioError:
    return ScenarioError(f"{path}: [groups.{group}] key {key!r} = {value!r}: {why}")


def _int(path: Path, group: str, table: dict, key: str, default: int | None, minimum: int) -> int:
    value = table.get(key, default)
    if value is None:
        raise _bad(path, group, key, value, "is required")
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _bad(path, group, key, value, f"must be an integer >= {minimum}")
    return value


def _friction_scale(path: Path, group: str, table: dict) -> float:
    value = table.get("friction_scale", 1.0)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not 0.0 < value < float("inf"):
        raise _bad(path, group, "friction_scale", value, "must be a number > 0 (1.0 = the materials' friction)")
    return float(value)


def _parse_group(path: Path, name: str, table: object) -> Scenario:
    if not isinstance(table, dict):
        raise _bad(path, name, "", table, "a group must be a table")
    unknown = sorted(set(table) - _KEYS)
    if unknown:
        raise _bad(path, name, unknown[0], table[unknown[0]], f"unknown key; valid keys: {sorted(_KEYS)}")
    arrangement = table.get("arrangement")
    if arrangement not in ARRANGEMENTS:
        raise _bad(path, name, "arrangement", arrangement, f"must be one of {ARRANGEMENTS}")
    counts = table.get("counts")
    if (
        not isinstance(counts, list) or not counts
        or any(isinstance(c, bool) or not isinstance(c, int) or c < 1 for c in counts)
    ):
        raise _bad(path, name, "counts", counts, "must be a non-empty list of positive integers")
    split, objects = table.get("split"), table.get("objects", [])
    if not isinstance(objects, list) or any(not isinstance(o, str) for o in objects):
        raise _bad(path, name, "objects", objects, "must be a list of object names")
    if (split is None) == (not objects):
        raise _bad(path, name, "split", split, "give exactly one of 'split' or 'objects'")
    if split is not None and not isinstance(split, str):
        raise _bad(path, name, "split", split, "must be a string")
    if objects and max(counts) > len(objects):
        raise _bad(path, name, "counts", counts, f"more objects per round than the {len(objects)} listed")
    extra = table.get("extra_objects", [])
    if not isinstance(extra, list) or any(not isinstance(e, str) for e in extra):
        raise _bad(path, name, "extra_objects", extra, "must be a list of folder paths")
    graspable = table.get("graspable_poses", False)
    if not isinstance(graspable, bool):
        raise _bad(path, name, "graspable_poses", graspable, "must be true or false")
    stacking = table.get("stacking", "layer")
    if stacking not in STACKINGS:
        raise _bad(path, name, "stacking", stacking, f"must be one of {STACKINGS}")
    if stacking != "layer" and arrangement != "stacked":
        raise _bad(path, name, "stacking", stacking, "applies to arrangement = \"stacked\" only")
    return Scenario(
        name=name,
        source=str(path),
        arrangement=arrangement,
        counts=tuple(counts),
        rounds=_int(path, name, table, "rounds", None, 1),
        seed=_int(path, name, table, "seed", 0, 0),
        split=split,
        objects=tuple(objects),
        attempt_budget_factor=_int(path, name, table, "attempt_budget_factor", 3, 1),
        consecutive_failure_limit=_int(path, name, table, "consecutive_failure_limit", 0, 0),
        extra_objects=tuple(str((path.parent / e).resolve()) for e in extra),
        description=str(table.get("description", "")),
        friction_scale=_friction_scale(path, name, table),
        graspable_poses=graspable,
        stacking=stacking,
    )


def load_scenario_file(path: Path) -> dict[str, Scenario]:
    """All groups of one scenario file, by name."""
    path = Path(path)
    if not path.is_file():
        raise ScenarioError(f"scenario file {path} does not exist")
    try:
        with path.open("rb") as handle:
            document = tomllib.load(handle)
    except tomllib.TOMLDecodeError as error:
        raise ScenarioError(f"{path}: malformed TOML: {error}") from error
    groups = document.get("groups")
    if not isinstance(groups, dict) or not groups:
        raise ScenarioError(f"{path}: no [groups.<name>] tables; see scenes/table3.toml for the layout")
    return {name: _parse_group(path, name, table) for name, table in groups.items()}


def load_scenario(ref: str, scenes_dir: Path = SCENES_DIR) -> Scenario:
    """A group by name (searched in `scenes_dir/*.toml`) or as `file.toml:group`."""
    if ":" in ref and ref.split(":", 1)[0].endswith(".toml"):
        file, group = ref.split(":", 1)
        groups = load_scenario_file(Path(file))
        if group not in groups:
            raise ScenarioError(f"{file} has no group {group!r}; groups: {sorted(groups)}")
        return groups[group]
    if ref.endswith(".toml"):
        groups = load_scenario_file(Path(ref))
        if len(groups) != 1:
            raise ScenarioError(f"{ref} holds {len(groups)} groups; name one as {ref}:<group> ({sorted(groups)})")
        return next(iter(groups.values()))
    available: dict[str, Scenario] = {}
    for file in sorted(Path(scenes_dir).glob("*.toml")):
        for name, scenario in load_scenario_file(file).items():
            available.setdefault(name, scenario)
    if ref not in available:
        raise ScenarioError(
            f"unknown scenario {ref!r}; known in {scenes_dir}: {sorted(available)} "
            "(or pass path/to/file.toml:group)"
        )
    return available[ref]
