"""Unitree Go1-size quadruped: ``CrossFormer/Go1-Walk-v0`` and its PPO expert."""
