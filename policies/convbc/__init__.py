"""A conv behaviour-cloning policy: a small FiLM conv encoder per camera view, a short frame
history, proprio where the embodiment has it, and an MLP head per action head. The fast,
CPU-sized reference that the transformer policies are measured against on the manipulation rows."""
