"""The machine a run recorded its episodes on: CPU model and the instruction sets its kernels use.

MKL and oneDNN choose kernels by instruction set, so a learned policy's episodes can differ in
their last bits between CPUs (``evaluation.audit`` measures by how much). Every evaluation writes
``machine.json`` beside its ``run.json``: the distinct machines that recorded its episodes.
"""

from __future__ import annotations

import json
import platform
from pathlib import Path
from typing import Any

from crossformer_bench.fileio import atomic_write

MACHINE_FILE = "machine.json"
# Instruction-set flags that decide which CPU kernels MKL and oneDNN run.
ISA_FLAGS = ("avx2", "fma", "avx512f", "avx512bw", "avx512vl", "avx512_vnni", "amx_tile")


def machine_info() -> dict[str, Any]:
    """This machine's CPU model, vendor and the instruction sets its kernels may use
    (``/proc/cpuinfo`` on Linux)."""
    model, vendor, flags = platform.processor() or platform.machine(), "", set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "model name":
                model = value.strip()
            elif key == "vendor_id":
                vendor = value.strip()
            elif key == "flags":
                flags = set(value.split())
    except OSError:
        pass
    isa = [f for f in ISA_FLAGS if f in flags]
    return {"cpu": model, "vendor": vendor, "machine": platform.machine(), "isa": isa}


def isa_label(info: dict[str, Any]) -> str:
    """The CPU kind of ``machine_info``: vendor and widest vector instruction set, as
    ``intel-avx512``, ``amd-avx2``, ... (MKL runs its AVX2 kernels on AMD CPUs that have
    AVX-512, so the vendor is part of the kind)."""
    isa = set(info.get("isa", ()))
    width = "avx512" if "avx512f" in isa else ("avx2" if "avx2" in isa else "other")
    vendor = {"GenuineIntel": "intel", "AuthenticAMD": "amd"}.get(info.get("vendor", ""), "other")
    return f"{vendor}-{width}"


def record_machine(out_dir: str | Path) -> None:
    """Add this machine to ``out_dir/machine.json`` unless it is listed there already."""
    path = Path(out_dir) / MACHINE_FILE
    machines = json.loads(path.read_text())["machines"] if path.exists() else []
    here = machine_info()
    if here not in machines:
        atomic_write(path, json.dumps({"machines": [*machines, here]}, indent=2) + "\n")


def run_isa(out_dir: str | Path) -> str:
    """The kinds (``isa_label``) of the machines that recorded the run in ``out_dir``, joined
    by ``+`` (``amd-avx512+intel-avx512``), or ``""`` for a run recorded before machines were."""
    path = Path(out_dir) / MACHINE_FILE
    if not path.exists():
        return ""
    labels = sorted({isa_label(m) for m in json.loads(path.read_text())["machines"]})
    return "+".join(labels)
