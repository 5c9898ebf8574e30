"""Another CPU's numeric kernels, emulated on this one: for tests that run work in a subprocess under them."""

from __future__ import annotations

import os

OTHER_KERNELS = {
    "OPENBLAS_CORETYPE": "Nehalem",  # OpenBLAS's SSE kernels instead of the host's AVX2 / AVX-512 ones
    "GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2_Usable,-FMA_Usable,-AVX_Fast_Unaligned_Load",  # glibc's non-FMA maths
}


def other_kernels_env() -> dict[str, str]:
    """This process's environment with `OTHER_KERNELS` set."""
    return dict(os.environ, **OTHER_KERNELS)
