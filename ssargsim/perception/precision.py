"""The numeric precision of network inference on the CPU: float32, or bfloat16 through autocast.

bfloat16 runs the convolutions, matrix products and attention of the networks in bfloat16 (torch's
CPU autocast); on a CPU with AVX-512 BF16 or AMX it is markedly faster, elsewhere it may be slower.
Outputs are returned in float32 either way. Weights stay float32 (autocast casts per operation).
torch is imported only when a network runs: configs that hold a precision (PlannerContext,
HarnessConfig) load without it, so a benchmark worker can set its thread budget before torch starts.
"""

from __future__ import annotations

import contextlib
import functools
import warnings
from collections.abc import Iterator
from typing import TYPE_CHECKING

from ssargsim.errors import ConfigError
from ssargsim.provenance import cpu_vector_extensions

if TYPE_CHECKING:
    import torch

PRECISIONS = ("float32", "bfloat16")
"""`float32`: the networks as trained; `bfloat16`: torch CPU autocast to bfloat16."""


def check_precision(precision: str) -> str:
    """`precision` if it is one of PRECISIONS, else a ConfigError saying which are."""
    if precision not in PRECISIONS:
        raise ConfigError(f"precision {precision!r}: expected one of {', '.join(PRECISIONS)}")
    return precision


BFLOAT16_UNITS = ("avx512_bf16", "amx_bf16")
"""CPU flags (Linux /proc/cpuinfo) of bfloat16 arithmetic units; without one, bfloat16 is emulated."""


def has_bfloat16_units(extensions: list[str] | None) -> bool | None:
    """Whether vector extensions (`ssargsim.provenance.cpu_vector_extensions`) include a bfloat16
    unit; None if they are unknown."""
    return None if extensions is None else any(flag in extensions for flag in BFLOAT16_UNITS)


@functools.cache
def _warn_if_emulated() -> None:
    """Warns, once per process, that bfloat16 runs emulated on this CPU."""
    extensions = cpu_vector_extensions()
    if has_bfloat16_units(extensions) is False:
        warnings.warn(f"precision bfloat16 on a CPU without AVX-512 BF16 or AMX (it has {', '.join(extensions) or 'none'}): "
                      "the cascade ran 12.5 to 16.5 times slower than in float32 on an AVX2 host "
                      "(benchmarks/results/response_time_avx2); use --precision float32", RuntimeWarning, stacklevel=3)


def autocast(precision: str) -> "torch.autocast":
    """CPU autocast to bfloat16 when `precision` is `bfloat16`, a no-op for float32 (training and
    inference). bfloat16 warns once on a CPU without bfloat16 units, where it is slower."""
    import torch

    check_precision(precision)
    if precision == "bfloat16":
        _warn_if_emulated()
    return torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bfloat16")


@contextlib.contextmanager
def inference(precision: str) -> Iterator[None]:
    """Inference mode, under `autocast(precision)`."""
    import torch

    with torch.inference_mode(), autocast(precision):
        yield


def as_float32(tensor: "torch.Tensor") -> "torch.Tensor":
    """A floating tensor in float32 (others unchanged): what autocast's outputs are turned back into."""
    return tensor.float() if tensor.is_floating_point() else tensor
