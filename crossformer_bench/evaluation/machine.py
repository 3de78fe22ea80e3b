"""The machine a run recorded its episodes on: CPU model and the instruction sets its kernels use.

ATen, MKL, oneDNN (torch's) and OpenBLAS (numpy's) choose kernels by CPU, so a learned policy's
episodes can differ in their last bits between CPUs (``evaluation.audit`` measures by how much).
Every evaluation writes ``machine.json`` beside its ``run.json``: the distinct machines that
recorded its episodes, with the instruction set torch's kernels ran (``kernels``) and OpenBLAS's
kernel family (``blas``, pinned to Haswell's by the package: ``crossformer_bench.kernels``). Each
of torch's libraries reads a variable that caps it (``KERNEL_CAPS``), once, when the process
starts: with them an AVX-512 machine runs the AVX2 kernels, and reproduces an AVX2 machine's
records bit for bit (docs/REPRODUCIBILITY.md).
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path
from typing import Any

from crossformer_bench.fileio import atomic_write
from crossformer_bench.kernels import cpuinfo_fields, openblas_cores

MACHINE_FILE = "machine.json"
# Instruction-set flags that decide which CPU kernels MKL and oneDNN run.
ISA_FLAGS = ("avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_vnni", "amx_tile")
# The variables that cap each kernel library's instruction set, by the set they cap it to.
KERNEL_CAPS = {
    "avx2": {
        "ATEN_CPU_CAPABILITY": "avx2",
        "MKL_ENABLE_INSTRUCTIONS": "AVX2",
        "ONEDNN_MAX_CPU_ISA": "AVX2",
    }
}
CAP_VARS = sorted({var for caps in KERNEL_CAPS.values() for var in caps})


def kernel_isa() -> str:
    """The instruction set torch's vectorised CPU kernels run in this process (``avx512``,
    ``avx2``, ``default``): the CPU's widest, unless ``ATEN_CPU_CAPABILITY`` capped it."""
    import torch

    return torch.backends.cpu.get_cpu_capability().lower()


def blas_kernels() -> str:
    """The kernel family numpy's OpenBLAS runs in this process (``Haswell``, ``SkylakeX``, ...;
    ``""`` where numpy links another BLAS): chosen by CPU unless ``OPENBLAS_CORETYPE`` names one."""
    return next(iter(openblas_cores()), "")


def caps_command(kind: str) -> str:
    """The variables to set before a command so that it runs ``kind``'s kernels (``avx2``)."""
    return " ".join(f"{var}={value}" for var, value in KERNEL_CAPS[kind].items())


def machine_info() -> dict[str, Any]:
    """This machine's CPU model, vendor and the instruction sets its kernels may use
    (``/proc/cpuinfo`` on Linux)."""
    fields = cpuinfo_fields()
    model = fields.get("model name", platform.processor() or platform.machine())
    vendor, flags = fields.get("vendor_id", ""), set(fields.get("flags", "").split())
    isa = [f for f in ISA_FLAGS if f in flags]
    caps = {var: os.environ[var] for var in CAP_VARS if var in os.environ}
    info = {"cpu": model, "vendor": vendor, "machine": platform.machine(), "isa": isa}
    kernels = {"kernels": kernel_isa(), "blas": blas_kernels()}
    return {**info, **kernels, **({"kernel_caps": caps} if caps else {})}


def isa_label(info: dict[str, Any]) -> str:
    """The CPU kind of ``machine_info``: vendor and the vector instruction set its kernels ran,
    as ``intel-avx512``, ``amd-avx2``, ... (an AVX-512 machine capped to AVX2 is ``amd-avx2``;
    records from before ``kernels`` was kept read the CPU's widest set). The vendor is part of
    the kind: MKL takes other paths on AMD CPUs than on Intel ones."""
    isa = set(info.get("isa", ()))
    kernels = info.get("kernels")
    if kernels is None:
        width = "avx512" if "avx512f" in isa else ("avx2" if "avx2" in isa else "other")
    else:
        width = kernels if kernels in ("avx512", "avx2") else "other"
    vendor = {"GenuineIntel": "intel", "AuthenticAMD": "amd"}.get(info.get("vendor", ""), "other")
    return f"{vendor}-{width}"


def record_machine(out_dir: str | Path) -> None:
    """Add this machine to ``out_dir/machine.json`` unless it is listed there already (an entry
    from before ``blas`` was kept is this machine where every other field agrees)."""
    path = Path(out_dir) / MACHINE_FILE
    machines = json.loads(path.read_text())["machines"] if path.exists() else []
    here = machine_info()
    if not any(m == {k: v for k, v in here.items() if k in m or k != "blas"} for m in machines):
        atomic_write(path, json.dumps({"machines": [*machines, here]}, indent=2) + "\n")


def run_isa(out_dir: str | Path) -> str:
    """The kinds (``isa_label``) of the machines that recorded the run in ``out_dir``, joined
    by ``+`` (``amd-avx512+intel-avx512``), or ``""`` for a run recorded before machines were."""
    path = Path(out_dir) / MACHINE_FILE
    if not path.exists():
        return ""
    labels = sorted({isa_label(m) for m in json.loads(path.read_text())["machines"]})
    return "+".join(labels)
