"""Compiled (numba) kernels, their on-disk cache and the loader that chooses between them and the
numpy paths (``loader``: a cold cache never makes a call wait)."""

from stability._numba import loader as loader  # registers the loader with ``cache``
