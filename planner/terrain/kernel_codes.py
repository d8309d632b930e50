"""The kind codes of the compiled terrain queries (``planner.terrain.height_kernels``), in a
module of their own so that the kinds name them without importing numba."""

FLAT, SLOPE, STAIRS, GAPS, STONES, ROUGH = 0, 1, 2, 3, 4, 5
