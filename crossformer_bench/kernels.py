"""numpy's BLAS kernels, pinned, so that an episode does not depend on the CPU's model.

The arms' IK (``envs/arm.py``), ALOHA's, the Tello's and the rough Go1's envs multiply small
matrices with numpy every control step, and OpenBLAS picks its kernels by CPU model: SkylakeX's
AVX-512 ones on a Zen 4 EPYC, Haswell's on an AVX2 EPYC or a Zen 5 one. Their last bits differ,
and those episodes with them (``bench/rollout_digests.py``; docs/REPRODUCIBILITY.md). OpenBLAS
reads ``OPENBLAS_CORETYPE`` once, when numpy loads it: the package sets it to Haswell's, which
every CPU with AVX2 and FMA runs, before it imports numpy, unless the user named a core type.
The module imports only the standard library; threadpoolctl only to name loaded kernels.
"""

from __future__ import annotations

import os
import platform
import sys
import warnings
from pathlib import Path

BLAS_CORETYPE = "Haswell"
BLAS_VAR = "OPENBLAS_CORETYPE"


def cpuinfo_fields(cpuinfo: str | None = None) -> dict[str, str]:
    """The first processor's fields of ``/proc/cpuinfo`` (``cpuinfo``, its text; by default the
    file's, ``{}`` where there is none): ``model name``, ``vendor_id``, ``flags``, ..."""
    if cpuinfo is None:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            return {}
    fields: dict[str, str] = {}
    for line in cpuinfo.splitlines():
        key, _, value = line.partition(":")
        fields.setdefault(key.strip(), value.strip())
    return fields


def runs_haswell_kernels(cpuinfo: str | None = None) -> bool:
    """Whether this CPU (``/proc/cpuinfo``'s text) has AVX2 and FMA, which Haswell's kernels use."""
    if cpuinfo is None and platform.machine() not in ("x86_64", "AMD64"):
        return False
    return {"avx2", "fma"} <= set(cpuinfo_fields(cpuinfo).get("flags", "").split())


def openblas_cores() -> list[str]:
    """The kernel family each OpenBLAS loaded in this process runs (``Haswell``, ``SkylakeX``,
    ...; ``""`` where it does not say). Loads numpy, which loads its OpenBLAS."""
    import numpy  # noqa: F401
    from threadpoolctl import threadpool_info

    libs = [lib for lib in threadpool_info() if lib.get("internal_api") == "openblas"]
    return [str(lib.get("architecture") or "") for lib in libs]


def pin_blas_kernels() -> None:
    """Set ``OPENBLAS_CORETYPE`` to Haswell's kernels where the CPU runs them and the user has
    not set it. A numpy imported before it keeps the kernels it loaded: a warning says so where
    they are others (``machine_info``'s ``blas`` says which kernels a process ran)."""
    if BLAS_VAR in os.environ or not runs_haswell_kernels():
        return
    os.environ[BLAS_VAR] = BLAS_CORETYPE
    if "numpy" in sys.modules:
        loaded = set(openblas_cores()) - {BLAS_CORETYPE, ""}
        if loaded:
            kinds = ", ".join(sorted(loaded))
            warnings.warn(
                f"numpy was imported before crossformer_bench: its BLAS runs {kinds}'s kernels "
                f"in this process, not {BLAS_CORETYPE}'s (as new processes will), so an arm "
                "episode here can differ in its last bits from other CPUs' and processes'; "
                f"import crossformer_bench first or set {BLAS_VAR}={BLAS_CORETYPE}",
                stacklevel=3,
            )
