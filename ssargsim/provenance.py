"""What produced a result: commit, versions, machine."""

from __future__ import annotations

import hashlib
import platform
import subprocess
from importlib import metadata
from pathlib import Path

from ssargsim.paths import REPO_ROOT

_PACKAGES = ("ssargsim", "mujoco", "mink", "mujoco-menagerie", "numpy", "scipy", "torch", "torchvision", "trimesh", "coacd", "opencv-python-headless", "av")


def git_commit() -> dict:
    """HEAD commit of the repository and whether the work tree had uncommitted changes."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, check=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO_ROOT,
                                    capture_output=True, text=True, check=True).stdout.strip())
    except (OSError, subprocess.CalledProcessError):
        return {"commit": None, "dirty": None}
    return {"commit": commit, "dirty": dirty}


def file_digest(path: Path) -> str:
    """The SHA-256 of a file's bytes, in hex."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def package_versions() -> dict[str, str | None]:
    """Installed version of each package a result depends on (None: not installed). Physics (mujoco)
    and decomposition (coacd) versions change settled poses, so data made under other versions may
    differ in detail."""
    versions: dict[str, str | None] = {}
    for name in _PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _cpuinfo() -> dict[str, str]:
    """The first value of each field of /proc/cpuinfo (Linux); empty where it cannot be read."""
    try:
        lines = Path("/proc/cpuinfo").read_text().splitlines()
    except OSError:
        return {}
    fields: dict[str, str] = {}
    for line in lines:
        if ":" in line:
            key, value = line.split(":", 1)
            fields.setdefault(key.strip(), value.strip())
    return fields


def cpu_model(cpuinfo: dict[str, str] | None = None) -> str | None:
    """The CPU's model name (Linux: /proc/cpuinfo), None where it cannot be read. Network outputs,
    and so grasps, can differ in the last bits between CPU models (other vector kernels)."""
    return (_cpuinfo() if cpuinfo is None else cpuinfo).get("model name")


_VECTOR_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16", "amx_bf16", "asimd", "sve")


def cpu_vector_extensions(cpuinfo: dict[str, str] | None = None) -> list[str] | None:
    """The vector instruction sets among `_VECTOR_FLAGS` the CPU reports (Linux: /proc/cpuinfo),
    None where it cannot be read. A virtual machine's model name ("AMD EPYC") need not tell which
    vector kernels run, and network outputs and physics can differ in the last bits with them: for
    one seed, settled piles and grasps can then differ between hosts."""
    cpuinfo = _cpuinfo() if cpuinfo is None else cpuinfo
    flags = cpuinfo.get("flags", cpuinfo.get("Features"))
    return None if flags is None else [flag for flag in _VECTOR_FLAGS if flag in flags.split()]


def provenance() -> dict:
    """Commit, package versions, Python and machine of this process."""
    cpuinfo = _cpuinfo()
    return {
        "git": git_commit(),
        "versions": package_versions(),
        "python": platform.python_version(),
        "machine": {"platform": platform.platform(), "processor": platform.machine(), "cpu": cpu_model(cpuinfo),
                    "vector_extensions": cpu_vector_extensions(cpuinfo)},
    }
