"""The objects the data sets are drawn from: the library of an object set and the training pool.

The training pool is the similar split, the YCB candidates the eligibility rule leaves out (in
neither split: the benchmark never uses them, a network may learn from them) and seeded procedural
shapes; it never holds an object of the unknown or adversarial split.
"""

from __future__ import annotations

from ssargsim.datasets.procedural import write_procedural_objects
from ssargsim.errors import ConfigError
from ssargsim.paths import cache_dir
from ssargsim.sim.objects import ObjectLibrary


def load_objects(objects: str, seed: int, procedural_count: int, tools: int = 0) -> tuple[ObjectLibrary, list[str]]:
    """The library for an object set and the names of its procedural shapes and `tools` tool-like
    composites (`pool` only: written once per seed under the cache, then reused; the library then
    admits the excluded candidates)."""
    if tools < 0 or (tools and objects != "pool"):
        raise ConfigError(f"tools = {tools} with objects {objects!r}: tool-like composites join the training pool "
                          "only (objects 'pool', tools >= 0); the test splits stay as they are")
    procedural_root = cache_dir() / "procedural" / (f"seed{seed}" + (f"_tools{tools}" if tools else ""))
    procedural = write_procedural_objects(procedural_root, procedural_count, seed, tools) if objects == "pool" else []
    library = ObjectLibrary.load(extra_roots=[procedural_root] if procedural else None, admit_excluded=objects == "pool")
    return library, procedural


def training_pool(library: ObjectLibrary, procedural: list[str]) -> list[str]:
    """The training pool's names: the similar split, the excluded candidates, then `procedural`."""
    return library.names("similar") + list(library.excluded()) + procedural
