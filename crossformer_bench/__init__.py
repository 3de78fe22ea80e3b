"""crossformer-bench: the CrossFormer (CoRL 2024) evaluation, rebuilt in simulation.

Importing the package registers every built env of ``spec.ENVS`` with Gymnasium, so
``gym.make("CrossFormer/WidowX-CarrotOnPlate-v0")`` works after ``import crossformer_bench``, and
``gym.make("crossformer_bench:CrossFormer/...")`` works without it.
"""

from __future__ import annotations

import os

from crossformer_bench.kernels import pin_blas_kernels

# Headless rendering: EGL unless the user chose another backend (e.g. MUJOCO_GL=osmesa).
os.environ.setdefault("MUJOCO_GL", "egl")
# The same numpy BLAS kernels on every x86 CPU, before anything imports numpy (kernels.py).
pin_blas_kernels()

from crossformer_bench.registration import register_envs  # noqa: E402

__version__ = "0.1.0"

register_envs()
