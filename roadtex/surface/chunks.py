"""Column blocks of a road grid small enough to keep a long road's products in memory.

A 100 m road at 1 mm and 0.5 m wide is 5e7 cells, 400 MB per float64 copy; the vectorised
lane computations (IRI, Welch PSD) hold ten or more temporaries of their input, so they work
on blocks of lanes of at most :data:`CHUNK_CELLS` cells instead of the whole grid. Lanes are
independent in those computations, so the blocking changes no result beyond the order of
floating-point sums.
"""

from __future__ import annotations

#: Cells per block: 2**21 float64 cells are 16 MB per temporary, so the working set of a
#: block stays a few hundred MB whatever the road's length.
CHUNK_CELLS = 2**21


def column_blocks(n_rows: int, n_cols: int, max_cells: int | None = None) -> list[slice]:
    """Consecutive column slices covering ``range(n_cols)`` with at most ``max_cells`` cells each.

    ``max_cells`` defaults to :data:`CHUNK_CELLS`; a block holds at least one column, however
    long it is. Any items will do: for blocks of rows of a ``(nx, ny)`` grid call
    ``column_blocks(ny, nx)``, for blocks of lanes' Welch segments ``column_blocks(cells per
    lane, lanes)``.
    """
    if max_cells is None:
        max_cells = CHUNK_CELLS
    if n_rows < 0 or n_cols < 0 or max_cells < 1:
        raise ValueError(f"need n_rows, n_cols >= 0 and max_cells >= 1, got {n_rows}, {n_cols}, {max_cells}")
    width = max(1, max_cells // max(n_rows, 1))
    return [slice(s, min(s + width, n_cols)) for s in range(0, n_cols, width)]
