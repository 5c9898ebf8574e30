"""Rounds as Ray tasks (`--executor ray`): one CPU each, on a local Ray instance or a cluster.

The driver keeps the run folder: it submits every pending round, writes each round's records as
its task finishes (the same records the local executor writes: a round depends only on scenario,
round and seed), and resumes like any run after it is killed. A task whose worker dies is retried
by Ray (`max_retries`); it returns its records only when the round is finished, so a retry never
duplicates or loses one. The shipped network weights travel once through Ray's object store:
each node writes them to a local folder named by their content hash and points
`SSARGSIM_WEIGHTS_DIR` there, so a node needs the package but not the repository's assets.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from ssargsim.parallel import MAX_RETRIES, start_ray


def weights_bundle(folder: Path) -> dict[str, bytes]:
    """The shipped weight files of `folder` (`*.pt`), by file name."""
    return {p.name: p.read_bytes() for p in sorted(Path(folder).glob("*.pt"))}


def install_weights(bundle: dict[str, bytes]) -> Path:
    """Writes a weights bundle once per node (a folder named by its hash) and points
    `SSARGSIM_WEIGHTS_DIR` at it; the folder."""
    digest = hashlib.sha256()
    for name in sorted(bundle):
        digest.update(name.encode())
        digest.update(hashlib.sha256(bundle[name]).digest())
    folder = Path(tempfile.gettempdir()) / f"ssargsim-weights-{digest.hexdigest()[:16]}"
    folder.mkdir(parents=True, exist_ok=True)
    for name, data in bundle.items():
        path = folder / name
        if not path.is_file() or path.stat().st_size != len(data):
            partial = path.with_suffix(f".{os.getpid()}.part")
            partial.write_bytes(data)
            partial.replace(path)
    os.environ["SSARGSIM_WEIGHTS_DIR"] = str(folder)
    return folder


def _ray_round(bundle: dict[str, bytes], job: tuple) -> Any:
    """A Ray task: the weights in place, then the round (`ssargsim.bench.harness._round_job`)."""
    from ssargsim.bench.harness import _round_job

    install_weights(bundle)
    return _round_job(job)


def ray_rounds(jobs: Sequence[tuple], workers: int, address: str | None, weights: Path) -> Iterator[Any]:
    """Runs the round jobs as Ray tasks; yields each `RoundResult` as its task finishes."""
    ray = start_ray(address, workers)
    bundle = ray.put(weights_bundle(weights))
    task = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(_ray_round)
    pending = [task.remote(bundle, job) for job in jobs]
    while pending:
        done, pending = ray.wait(pending, num_returns=1)
        yield ray.get(done[0])
