"""Panels like the paper's Fig. 13/14 (`ssargsim.bench.panels`), one per Table III group, for any
planner with the cascade's stages. `ssargsim bench table3` writes the same panels beside its tables.

    MUJOCO_GL=egl python benchmarks/cascade_panels.py --planner ss-argnet-oracle-masks --out benchmarks/results/panels
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ssargsim.bench.panels import write_panel
from ssargsim.bench.tables import TABLE3_GROUPS, groups, profile
from ssargsim.sim.objects import ObjectLibrary


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--planner", default="ss-argnet")
    parser.add_argument("--groups", nargs="+", default=list(TABLE3_GROUPS))
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/panels"))
    args = parser.parse_args()
    library = ObjectLibrary.load()
    for group in args.groups:
        print(write_panel(groups([group], profile("quick"))[0], args.planner, library, args.out / f"{group}.png"))


if __name__ == "__main__":
    main()
