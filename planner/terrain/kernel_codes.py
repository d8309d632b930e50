"""The kind codes of the compiled terrain queries (``planner.terrain.height_kernels``), in a
module of their own so that the kinds name them without importing numba."""

FLAT, SLOPE, STAIRS, GAPS, STONES, ROUGH, HEIGHTMAP = 0, 1, 2, 3, 4, 5, 6

#: A height map's numbers (``planner.terrain.grid.HeightGrid.kernel_numbers``): a header of
#: ``MAP_HEADER`` values (x0, y0, dx, dy, nx, ny, window, 0), then five (ny, nx) layers, each in
#: row order: the filled heights, the tread labels (-1 on unknown cells), the rim lower bound
#: (m), the edges between columns j and j + 1 (1 or 0; column nx - 1 unused) and the edges
#: between rows i and i + 1 (row ny - 1 unused).
MAP_HEADER = 8
