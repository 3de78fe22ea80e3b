"""Shipped data (meshes, checkpoints), installed as ``crossformer_bench.assets``."""

from pathlib import Path

ASSETS_DIR = Path(__file__).parent
