"""Clearpath Husky (a GNM stand-in, data only): skid-steer navigation on outdoor-ish paths."""
