"""Procedural training objects: seeded boxes, cylinders, capsules, spheres and cones, and, on
request, tool-like composites (a handle and a head), written as an object root
(`<root>/<name>/mesh.obj` + `<root>/masses_kg.json`) the library reads as extras.

Sizes are drawn so that most shapes can be pinched by the 2F-85 (10-80 mm across) and some cannot;
masses from the volume at a density of 300-1200 kg/m^3. Metres and kilograms.

The composites stand in for the unknown split's tools (hammer, clamps, knife, spatula, drill),
which no other pool object resembles: each is two or three boxes or cylinders meeting face to
face (not overlapping, so their volumes add up to the mass), a long handle with a head across one
end (`hammer`), two bars at a right angle (`ell`), a thin blade in line with a round handle
(`blade`), a spine with a jaw at each end (`clamp`).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import trimesh

from ssargsim import seeding
from ssargsim.errors import InputError
from ssargsim.seeding import Stream
from ssargsim.sim.meshes import atomic_write

KINDS = ("box", "cylinder", "capsule", "sphere", "cone")
TOOL_KINDS = ("hammer", "ell", "blade", "clamp")


def procedural_mesh(kind: str, rng: np.random.Generator) -> trimesh.Trimesh:
    """One shape of `kind`, centred on its bounding box, metres."""
    small, large = rng.uniform(0.01, 0.08, size=2), rng.uniform(0.04, 0.20)
    if kind == "box":
        mesh = trimesh.creation.box(extents=(small[0], small[1], large))
    elif kind == "cylinder":
        mesh = trimesh.creation.cylinder(radius=small[0] / 2 + 0.005, height=large, sections=32)
    elif kind == "capsule":
        mesh = trimesh.creation.capsule(radius=small[0] / 2 + 0.005, height=large, count=[16, 16])
    elif kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=3, radius=small[0] / 2 + 0.01)
    elif kind == "cone":
        mesh = trimesh.creation.cone(radius=small[0] / 2 + 0.01, height=large / 2 + 0.02, sections=32)
    else:
        raise InputError(f"unknown shape kind {kind!r}; use one of {KINDS}")
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    return mesh


def _bar(extents: tuple[float, float, float], centre: tuple[float, float, float]) -> trimesh.Trimesh:
    part = trimesh.creation.box(extents=extents)
    part.apply_translation(centre)
    return part


def tool_parts(kind: str, rng: np.random.Generator) -> list[trimesh.Trimesh]:
    """The parts of one composite of `kind` (metres; the long axis along x, meeting face to face)."""
    if kind == "hammer":  # a handle along x, a head across y at its end
        length, thick = rng.uniform(0.10, 0.22), rng.uniform(0.015, 0.03)
        head, side = rng.uniform(0.05, 0.11), rng.uniform(0.02, 0.045)
        handle = _bar((length, thick, thick), (length / 2, 0.0, 0.0))
        return [handle, _bar((side, head, side), (length + side / 2, 0.0, 0.0))]
    if kind == "ell":  # two flat bars at a right angle
        a, b = rng.uniform(0.06, 0.16, size=2)
        width, thick = rng.uniform(0.015, 0.035), rng.uniform(0.01, 0.03)
        return [_bar((a, width, thick), (a / 2, 0.0, 0.0)),
                _bar((width, b, thick), (a + width / 2, (b - width) / 2, 0.0))]
    if kind == "blade":  # a round handle, then a thin blade in line
        grip, radius = rng.uniform(0.08, 0.13), rng.uniform(0.008, 0.016)
        blade, width, thick = rng.uniform(0.06, 0.14), rng.uniform(0.015, 0.06), rng.uniform(0.003, 0.006)
        handle = trimesh.creation.cylinder(radius=radius, height=grip, sections=24)
        handle.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, (0.0, 1.0, 0.0)))
        handle.apply_translation((grip / 2, 0.0, 0.0))
        return [handle, _bar((blade, width, thick), (grip + blade / 2, 0.0, 0.0))]
    if kind == "clamp":  # a spine along x, a jaw along y at each end (a U)
        spine, jaw = rng.uniform(0.07, 0.16), rng.uniform(0.04, 0.09)
        width, thick = rng.uniform(0.012, 0.03), rng.uniform(0.012, 0.03)
        parts = [_bar((spine, width, thick), (spine / 2, 0.0, 0.0))]
        for x in (-width / 2, spine + width / 2):
            parts.append(_bar((width, jaw, thick), (x, (jaw - width) / 2, 0.0)))
        return parts
    raise InputError(f"unknown tool kind {kind!r}; use one of {TOOL_KINDS}")


def tool_mesh(kind: str, rng: np.random.Generator) -> tuple[trimesh.Trimesh, float]:
    """One composite of `kind`, centred on its bounding box, and its volume (m^3, the parts' sum)."""
    parts = tool_parts(kind, rng)
    mesh = trimesh.util.concatenate(parts)
    mesh.apply_translation(-mesh.bounds.mean(axis=0))
    return mesh, float(sum(part.volume for part in parts))


def write_procedural_objects(root: Path, count: int, seed: int = 0, tools: int = 0) -> list[str]:
    """Writes `count` seeded shapes and `tools` composites under `root` (kept if already there);
    their names (the shapes first, so a root with `tools` = 0 holds what it always held)."""
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    masses, names = {}, []
    for k in range(count + tools):
        rng = seeding.rng(Stream.GRASP_DATA, seed, 1_000_000 + k)
        if k < count:
            kind = KINDS[k % len(KINDS)]
            name = f"proc_{kind}_{k:03d}"
            mesh = procedural_mesh(kind, rng)
            volume = mesh.volume
        else:
            kind = TOOL_KINDS[(k - count) % len(TOOL_KINDS)]
            name = f"proc_tool_{kind}_{k - count:03d}"
            mesh, volume = tool_mesh(kind, rng)
        folder = root / name
        folder.mkdir(exist_ok=True)
        if not (folder / "mesh.obj").is_file():
            atomic_write(folder / "mesh.obj", mesh.export(file_type="obj").encode())
        masses[name] = float(volume * rng.uniform(300.0, 1200.0))
        names.append(name)
    atomic_write(root / "masses_kg.json", json.dumps(masses, indent=1).encode())
    return names
