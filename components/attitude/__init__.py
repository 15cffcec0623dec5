"""Nonlinear rigid-body attitude relative to the orbital frame (gravity gradient + coupling torque)."""
