"""The CrossFormer policy (paper section 3): config, model and the inference wrapper."""
