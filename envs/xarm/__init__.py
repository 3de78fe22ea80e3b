"""UFACTORY xArm 6 (a stand-in for the paper's "Fractal" Google Robot data, data only)."""
