"""The numeric precision of network inference on the CPU: float32, or bfloat16 through autocast.

bfloat16 runs the convolutions, matrix products and attention of the networks in bfloat16 (torch's
CPU autocast); on a CPU with AVX-512 BF16 or AMX it is markedly faster, elsewhere it may be slower.
Outputs are returned in float32 either way. Weights stay float32 (autocast casts per operation).
torch is imported only when a network runs: configs that hold a precision (PlannerContext,
HarnessConfig) load without it, so a benchmark worker can set its thread budget before torch starts.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import TYPE_CHECKING

from ssargsim.errors import ConfigError

if TYPE_CHECKING:
    import torch

PRECISIONS = ("float32", "bfloat16")
"""`float32`: the networks as trained; `bfloat16`: torch CPU autocast to bfloat16."""


def check_precision(precision: str) -> str:
    """`precision` if it is one of PRECISIONS, else a ConfigError saying which are."""
    if precision not in PRECISIONS:
        raise ConfigError(f"precision {precision!r}: expected one of {', '.join(PRECISIONS)}")
    return precision


def autocast(precision: str) -> "torch.autocast":
    """CPU autocast to bfloat16 when `precision` is `bfloat16`, a no-op for float32 (training and inference)."""
    import torch

    check_precision(precision)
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
