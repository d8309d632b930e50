"""Compiled (numba) kernels and their on-disk cache."""
