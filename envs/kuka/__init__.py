"""KUKA LBR iiwa (a stand-in for the paper's "Kuka" QT-Opt bin-grasping data, data only)."""
