"""numpy's BLAS kernels, pinned, so that an episode does not depend on the CPU's model.

The arms' IK (``envs/arm.py``) multiplies and inverts small matrices with numpy every control
step, and OpenBLAS picks its kernels by CPU model: SkylakeX's AVX-512 ones on a Zen 4 EPYC,
Haswell's on an AVX2 EPYC or a Zen 5 one. Their last bits differ, and an arm episode with them
(docs/REPRODUCIBILITY.md). OpenBLAS reads ``OPENBLAS_CORETYPE`` once, when numpy loads it: the
package sets it to Haswell's, which every CPU with AVX2 and FMA runs, before it imports numpy,
unless the user named a core type. Imports nothing but the standard library.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path

BLAS_CORETYPE = "Haswell"
BLAS_VAR = "OPENBLAS_CORETYPE"


def runs_haswell_kernels(cpuinfo: str | None = None) -> bool:
    """Whether this CPU (``/proc/cpuinfo``'s text) has AVX2 and FMA, which Haswell's kernels use."""
    if cpuinfo is None:
        if platform.machine() not in ("x86_64", "AMD64"):
            return False
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return False
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "flags":
            return {"avx2", "fma"} <= set(value.split())
    return False


def pin_blas_kernels() -> None:
    """Set ``OPENBLAS_CORETYPE`` to Haswell's kernels where the CPU runs them and the user has
    not set it. Has no effect on a numpy imported before it (``machine_info``'s ``blas`` says
    which kernels a process ran)."""
    if BLAS_VAR not in os.environ and runs_haswell_kernels():
        os.environ[BLAS_VAR] = BLAS_CORETYPE
