"""A uniform box as an object asset, for tests that need exact, hand-computable geometry."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ssargsim.sim.objects import ObjectAsset

IDENTITY = (1.0, 0.0, 0.0, 0.0)


def box_asset(folder: Path, name: str, size: tuple[float, float, float], mass: float) -> ObjectAsset:
    """A uniform box centred at its origin (OBJ written to `folder`)."""
    hx, hy, hz = (s / 2.0 for s in size)
    corners = [(sx * hx, sy * hy, sz * hz) for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]
    quads = [(1, 3, 4, 2), (5, 6, 8, 7), (1, 2, 6, 5), (3, 7, 8, 4), (1, 5, 7, 3), (2, 4, 8, 6)]
    lines = [f"v {x} {y} {z}" for x, y, z in corners]
    lines += [f"f {a} {b} {c}\nf {a} {c} {d}" for a, b, c, d in quads]
    path = folder / f"{name}.obj"
    path.write_text("\n".join(lines) + "\n")
    inertia = mass / 3.0 * np.diag([hy * hy + hz * hz, hx * hx + hz * hz, hx * hx + hy * hy])
    return ObjectAsset(
        name=name, split="extra", visual_mesh=path, texture=None, rgba=(0.8, 0.4, 0.2, 1.0), mass=mass,
        hull_meshes=(path,), extents=tuple(size), com=np.zeros(3), inertia=inertia,
        stable_poses=((IDENTITY, 1.0),),
    )
