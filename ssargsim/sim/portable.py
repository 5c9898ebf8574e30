"""Numbers entering the physics rounded to a fixed grid, so that a seed gives the same piles on every host.

Contact-rich simulation is chaotic: one last bit of difference in an initial pose grows into another
pile within a second of settling. The poses, masses and inertias the cell hands MuJoCo are computed
with numpy, and numpy's matrix products run in the host's BLAS kernels (AVX2 or AVX-512, with or
without FMA), which round differently in the last bit. Snapping every such number to a grid far
coarser than that (1 nm, 1e-9 of a unit quaternion, nine significant digits) and far finer than any
physical effect makes the inputs, and so MuJoCo's deterministic stepping, the same on every host,
except in the rare case where a value lies within its error of a grid line (about 1e-7 per number
for the scene, about 3e-8 per joint target).
"""

from __future__ import annotations

from collections.abc import Iterable
import math

import numpy as np

LENGTH_STEP_M = 1e-9
"""Grid of positions (metres)."""
QUATERNION_STEP = 1e-9
"""Grid of unit-quaternion components."""
JOINT_STEP_RAD = 1e-6
"""Grid of the arm's joint targets (rad; 1 µm at the TCP): the IK's iterations leave errors of about
1e-14 rad, which would cross a finer grid line in a few percent of the attempts."""
GRASP_POSITION_STEP_M = 1e-5
"""Grid of a planner's grasp position and width (m)."""
GRASP_ANGLE_STEP_RAD = 1e-3
"""Grid of a planner's grasp axis-angle (rad). A float32 network's outputs differ between CPUs' kernels
by far more than a last bit (measured: up to 3e-6 rad and 2e-8 m in the cascade's grasps), so the
grasp grid is the coarsest that is still nothing to a gripper (10 µm, 0.06 degrees): such a grasp then
crosses a grid line in about 2 % of the attempts instead of nearly all."""
SIGNIFICANT_DIGITS = 9
"""Significant digits kept of a mass (kg) and of an inertia's largest element (kg m^2)."""


def snap(values: Iterable[float], step: float) -> list[float]:
    """`values` rounded to the nearest multiple of `step` (half to even), as Python floats."""
    return snap_array(np.fromiter(values, dtype=float), step).tolist()


def snap_array(values: np.ndarray, step: float) -> np.ndarray:
    """An array rounded to the nearest multiple of `step` (half to even; elementwise IEEE arithmetic only)."""
    return np.rint(np.asarray(values, dtype=float) / step) * step


def snap_position(position: Iterable[float]) -> list[float]:
    """A position (m) on the `LENGTH_STEP_M` grid."""
    return snap(position, LENGTH_STEP_M)


def snap_quaternion(quaternion: Iterable[float]) -> list[float]:
    """A unit quaternion (w, x, y, z) on the `QUATERNION_STEP` grid (MuJoCo renormalises it)."""
    return snap(quaternion, QUATERNION_STEP)


def snap_mass(mass: float) -> float:
    """A mass (kg) rounded to `SIGNIFICANT_DIGITS` significant digits."""
    return float(f"{float(mass):.{SIGNIFICANT_DIGITS}g}")


def snap_inertia(inertia: np.ndarray) -> list[float]:
    """MuJoCo's `fullinertia` (Ixx, Iyy, Izz, Ixy, Ixz, Iyz; kg m^2) of a 3x3 inertia, every element on one
    power-of-ten grid `SIGNIFICANT_DIGITS` digits below the largest diagonal element (so products
    of inertia that are round-off around zero become zero)."""
    inertia = np.asarray(inertia, dtype=float)
    scale = max(float(np.max(np.abs(np.diag(inertia)))), 1e-300)
    step = 10.0 ** (math.floor(math.log10(scale)) - SIGNIFICANT_DIGITS + 1)
    elements = (inertia[0, 0], inertia[1, 1], inertia[2, 2], inertia[0, 1], inertia[0, 2], inertia[1, 2])
    return snap(elements, step)
