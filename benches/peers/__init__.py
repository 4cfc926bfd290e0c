"""Peers of parastab for benches/run.py: the same model in numba and in JAX."""
