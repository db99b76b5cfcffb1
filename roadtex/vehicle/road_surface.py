"""The road as a tyre model sees it: heights, slopes and friction at arbitrary points.

A :class:`RoadSurface` wraps a hole-free :class:`~roadtex.surface.grid.RoadGrid`
and answers vectorised point queries in road coordinates (``x`` along the
track, ``y`` to the left, ``z`` up; the vehicle stage uses them as world
coordinates):

* :meth:`RoadSurface.height` and :meth:`RoadSurface.height_and_slope`: the
  bilinear interpolant of the node heights and its exact gradient. Inside a
  cell the gradient is that of the bilinear patch; on a cell boundary the cell
  on the positive side is used (the gradient of a bilinear surface is
  discontinuous there).
* :meth:`RoadSurface.mu`: the tyre-road friction coefficient (uniform, a grid
  of the same shape as the heights, a function of ``(x, y)``, or along-track
  sections).
* :meth:`RoadSurface.height_upper_bound`: a cheap, conservative upper bound
  of the height over small boxes (block maxima), so a tyre can skip the parts
  of its circumference that cannot touch the road.
* :meth:`RoadSurface.box_averaged`: the road averaged over a box at every node
  (exact for the bilinear surface), what a contact element of that footprint
  feels.

Points outside the grid
-----------------------
With ``out_of_grid="clamp"`` (the default) a point outside the grid takes the
height of the nearest point of the grid edge (its coordinates are clamped to
the grid extent), so the road continues as a level extension of its border,
and the slope component across the clamped edge is zero. Every such query is
counted in :attr:`RoadSurface.out_of_grid_queries` (against
:attr:`RoadSurface.queries`), so a simulation can report how much of its run
left the measured road. ``out_of_grid="raise"`` raises :class:`ValueError`
instead.

Cost
----
A lookup is a handful of numpy operations on flat arrays (four gathers and a
few multiply-adds per point); no scipy call is made per query. Measured:
0.03-0.09 us per point for ``height_and_slope`` on a 5 m x 0.4 m road at 1 mm,
in batches of 500 to 200 000 points.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from roadtex.surface import chunks
from roadtex.surface.grid import RoadGrid

DEFAULT_MU = 1.0
"""Default friction coefficient: dry asphalt or dry stone setts with a
passenger or light-truck tyre peak at about 0.9-1.1; 1.0 is the customary
round value when nothing was measured."""

OUT_OF_GRID_RULES = ("clamp", "raise")


def _bilinear_setup(x, y, x0, y0, inv_dx, inv_dy, nx, ny):
    """Cell indices, fractions and out-of-grid masks of query points (clamped)."""
    fx = (x - x0) * inv_dx
    fy = (y - y0) * inv_dy
    out_x = (fx < 0.0) | (fx > nx - 1)
    out_y = (fy < 0.0) | (fy > ny - 1)
    fx = np.clip(fx, 0.0, nx - 1)
    fy = np.clip(fy, 0.0, ny - 1)
    ix = np.minimum(fx.astype(np.intp), nx - 2)
    iy = np.minimum(fy.astype(np.intp), ny - 2)
    tx = fx - ix
    ty = fy - iy
    return ix * ny + iy, tx, ty, out_x, out_y


def _box_average_axis0(z: np.ndarray, step: float, length: float, out: np.ndarray | None = None) -> np.ndarray:
    """Exact mean of the piecewise-linear interpolant of ``z`` along axis 0 over a
    window of ``length`` centred on every node, the ends extended at constant level.

    The integral of a piecewise-linear function is piecewise quadratic, so the
    mean over any window is exact from the cumulative trapezoid sums. Columns are
    independent: they are averaged block by block (at most
    :data:`roadtex.surface.chunks.CHUNK_CELLS` nodes with their padding), which gives the
    same numbers as the whole array at once and bounds the temporaries on a long road.
    ``out`` may be ``z`` itself (each block is read whole before it is written).
    """
    half = 0.5 * length / step  # half window in cells
    if out is None:
        out = np.empty_like(z)
    if half <= 0.0:
        out[...] = z
        return out
    n = z.shape[0]
    pad = int(np.ceil(half)) + 2
    k_hi, k_lo = int(np.floor(half)), int(np.floor(-half))
    t_hi, t_lo = half - k_hi, -half - k_lo
    cols = z.shape[1] if z.ndim > 1 else 1
    for cs in chunks.column_blocks(n + 2 * pad, cols):
        block = z[:, cs] if z.ndim > 1 else z
        zp = np.concatenate([np.repeat(block[:1], pad, axis=0), block, np.repeat(block[-1:], pad, axis=0)], axis=0)
        cum = np.zeros_like(zp)
        cum[1:] = np.cumsum(0.5 * (zp[:-1] + zp[1:]), axis=0)

        def integral(k: int, t: float) -> np.ndarray:
            idx = pad + np.arange(n) + k
            return cum[idx] + zp[idx] * t + 0.5 * (zp[idx + 1] - zp[idx]) * t * t

        mean = (integral(k_hi, t_hi) - integral(k_lo, t_lo)) / (2.0 * half)
        if z.ndim > 1:
            out[:, cs] = mean
        else:
            out[...] = mean
    return out


def _block_max_axis0(z: np.ndarray, block: int) -> np.ndarray:
    """Maximum of ``z`` over node blocks ``b*block .. (b+1)*block`` (inclusive) along axis 0.

    Slab by slab of blocks (at most :data:`roadtex.surface.chunks.CHUNK_CELLS` nodes each), so a
    long road is never copied whole; the maxima are exact, whatever the slabs.
    """
    n = z.shape[0]
    rest = z.shape[1:]
    nb = max(1, -(-(n - 1) // block))
    out = np.empty((nb,) + rest)
    row_cells = max(1, int(np.prod(rest)))
    for slab in chunks.column_blocks(block * row_cells, nb):
        b0, b1 = slab.start, slab.stop
        rows = z[b0 * block: min(n, b1 * block + 1)]
        padded = np.full(((b1 - b0) * block + 1,) + rest, -np.inf)
        padded[: rows.shape[0]] = rows
        body = padded[:-1].reshape((b1 - b0, block) + rest).max(axis=1)
        out[b0:b1] = np.maximum(body, padded[block::block][: b1 - b0])
    return out


class _MuSections:
    """Piecewise-constant friction along the track: ``[(x_start_m, mu), ...]``."""

    def __init__(self, sections: Sequence[Sequence[float]]):
        arr = np.asarray(sections, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != 2 or arr.shape[0] < 1:
            raise ValueError("mu sections must be a list of (x_start_m, mu) pairs")
        if not np.isfinite(arr).all():
            raise ValueError("mu sections must hold finite numbers")
        if np.any(np.diff(arr[:, 0]) <= 0):
            raise ValueError("mu sections must have strictly increasing x_start_m")
        if np.any(arr[:, 1] < 0):
            raise ValueError(f"mu must be >= 0, got {arr[:, 1].min()}")
        self.x_start = arr[:, 0]
        self.values = arr[:, 1]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        # A point before the first start takes the first section's value.
        k = np.searchsorted(self.x_start, x, side="right") - 1
        return self.values[np.clip(k, 0, self.values.size - 1)]


class RoadSurface:
    """Height, slope and friction queries on a hole-free road grid.

    Parameters
    ----------
    grid : RoadGrid
        Heights in metres; holes (NaN) must already be filled
        (e.g. :func:`roadtex.surface.holes.fill_holes`).
    mu : float, ndarray, callable or sequence of (x_start_m, mu), optional
        Friction coefficient: a number (uniform); an array of the grid's shape
        (interpolated bilinearly, clamped like the heights); a function
        ``mu(x, y) -> array`` of the query shape; or along-track sections, each
        ``(x_start_m, mu)`` holding from its start to the next start (points
        before the first start take its value). Default :data:`DEFAULT_MU`.
    out_of_grid : {"clamp", "raise"}
        Rule for points outside the grid (see the module docstring).

    Raises
    ------
    ValueError
        If heights hold NaN (the message says how many) or infinite values, or
        the friction description is malformed.
    """

    def __init__(self, grid: RoadGrid, mu=DEFAULT_MU, out_of_grid: str = "clamp"):
        z = np.asarray(grid.z, dtype=np.float64)
        n_nan = int(np.isnan(z).sum())
        if n_nan:
            raise ValueError(
                f"road grid holds {n_nan} NaN height(s) (holes); fill them before building a RoadSurface "
                "(roadtex.surface.holes.fill_holes)"
            )
        if not np.isfinite(z).all():
            raise ValueError(f"road grid holds {int(np.isinf(z).sum())} infinite height(s)")
        if out_of_grid not in OUT_OF_GRID_RULES:
            raise ValueError(f"out_of_grid must be one of {OUT_OF_GRID_RULES}, got {out_of_grid!r}")
        self.grid = grid
        self._z = np.ascontiguousarray(z)
        self._zf = self._z.ravel()
        self.nx, self.ny = self._z.shape
        self.dx, self.dy, self.x0, self.y0 = grid.dx, grid.dy, grid.x0, grid.y0
        self._inv_dx, self._inv_dy = 1.0 / self.dx, 1.0 / self.dy
        self.out_of_grid = out_of_grid
        self._mu_spec = mu
        self._mu_kind, self._mu_data = self._parse_mu(mu)
        self.averaging_box_m: tuple[float, float] | None = None
        self.queries = 0
        self.out_of_grid_queries = 0
        self._plane = None
        self._block_max: dict[tuple[int, int], np.ndarray] = {}

    # ------------------------------------------------------------------ construction helpers

    @classmethod
    def flat(cls, length_m: float, width_m: float, step_m: float, z_m: float = 0.0,
             x0_m: float = 0.0, y0_m: float | None = None, mu=DEFAULT_MU) -> RoadSurface:
        """A level road ``length_m`` x ``width_m`` at height ``z_m``, for tests.

        ``y0_m`` defaults to ``-width_m / 2`` so the road is centred on ``y = 0``.
        """
        for name, value in (("length_m", length_m), ("width_m", width_m), ("step_m", step_m)):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
        nx = round(length_m / step_m) + 1
        ny = round(width_m / step_m) + 1
        if min(nx, ny) < 2:
            raise ValueError(f"step_m={step_m} is longer than the road (need at least 2 x 2 nodes)")
        y0 = -0.5 * width_m if y0_m is None else y0_m
        z = np.full((nx, ny), float(z_m))
        return cls(RoadGrid(z, step_m, step_m, x0_m, y0, meta={"source": "flat"}), mu=mu)

    def _parse_mu(self, mu):
        if callable(mu):
            return "callable", mu
        if np.isscalar(mu):
            value = float(mu)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"mu must be a finite number >= 0, got {mu!r}")
            return "uniform", value
        arr = np.asarray(mu, dtype=np.float64)
        if arr.shape == self._z.shape:
            if not np.isfinite(arr).all() or (arr < 0).any():
                raise ValueError("mu grid must hold finite values >= 0")
            return "grid", np.ascontiguousarray(arr).ravel()
        if arr.ndim == 2 and arr.shape[1] == 2:
            return "sections", _MuSections(arr)
        raise ValueError(
            f"mu must be a number, a grid of shape {self._z.shape}, a callable mu(x, y) "
            f"or a list of (x_start_m, mu) sections; got an array of shape {arr.shape}"
        )

    def box_averaged(self, length_x_m: float, length_y_m: float) -> RoadSurface:
        """The same road with every node height replaced by the mean of the
        bilinear surface over a ``length_x_m`` x ``length_y_m`` box centred on it.

        This is what a contact element of that footprint feels: road detail
        shorter than the footprint is averaged instead of point-sampled
        (aliased). The mean is exact for the bilinear interpolant (it is
        separable); beyond the grid edges the level extension of the clamping
        rule is averaged. The box is aligned with the road axes. Friction,
        the out-of-grid rule, the counters' meaning and :attr:`mean_plane`
        (that of this road) are kept.
        """
        for name, value in (("length_x_m", length_x_m), ("length_y_m", length_y_m)):
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
        z = _box_average_axis0(self._z, self.dx, length_x_m)
        _box_average_axis0(z.T, self.dy, length_y_m, out=z.T)  # in place: one copy of the road, not three
        out = RoadSurface(self.grid.with_z(z, box_average_m=[length_x_m, length_y_m]),
                          mu=self._mu_spec, out_of_grid=self.out_of_grid)
        out.averaging_box_m = (float(length_x_m), float(length_y_m))
        # The road plane stays that of the measured road (averaging bends the plane's edges).
        out._plane = self.mean_plane
        return out

    # ------------------------------------------------------------------ geometry

    @property
    def x_range(self) -> tuple[float, float]:
        return self.x0, self.x0 + self.dx * (self.nx - 1)

    @property
    def y_range(self) -> tuple[float, float]:
        return self.y0, self.y0 + self.dy * (self.ny - 1)

    @property
    def mean_plane(self) -> tuple[float, float, float]:
        """Least-squares plane of all node heights: ``(z at x=y=0, dz/dx, dz/dy)``.

        The reference for "the road plane" (tyre force axes): test sections are
        short enough for their grade and cross slope to be constant.
        """
        if self._plane is None:
            x = self.grid.x - self.grid.x.mean()
            y = self.grid.y - self.grid.y.mean()
            zc = self._z - self._z.mean()
            sx = float((x[:, None] * zc).sum() / (self.ny * (x * x).sum())) if self.nx > 1 else 0.0
            sy = float((y[None, :] * zc).sum() / (self.nx * (y * y).sum())) if self.ny > 1 else 0.0
            z0 = float(self._z.mean() - sx * self.grid.x.mean() - sy * self.grid.y.mean())
            self._plane = (z0, sx, sy)
        return self._plane

    @property
    def mean_normal(self) -> np.ndarray:
        """Upward unit normal of :attr:`mean_plane`."""
        _, sx, sy = self.mean_plane
        n = np.array([-sx, -sy, 1.0])
        return n / np.linalg.norm(n)

    # ------------------------------------------------------------------ queries

    def reset_counters(self) -> None:
        """Zero :attr:`queries` and :attr:`out_of_grid_queries`."""
        self.queries = 0
        self.out_of_grid_queries = 0

    def _locate(self, x, y):
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        if x.shape != y.shape:
            x, y = np.broadcast_arrays(x, y)
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ValueError("road query coordinates must be finite")
        k, tx, ty, out_x, out_y = _bilinear_setup(
            x, y, self.x0, self.y0, self._inv_dx, self._inv_dy, self.nx, self.ny)
        n_out = int(np.count_nonzero(out_x | out_y))
        if n_out and self.out_of_grid == "raise":
            xr, yr = self.x_range, self.y_range
            raise ValueError(
                f"{n_out} query point(s) outside the road grid x in [{xr[0]}, {xr[1]}] m, "
                f"y in [{yr[0]}, {yr[1]}] m"
            )
        self.queries += x.size
        self.out_of_grid_queries += n_out
        return k, tx, ty, out_x, out_y

    def _corners(self, k):
        """Node heights of the cells whose lower corner has flat index ``k``: (ix, iy),
        (ix, iy + 1), (ix + 1, iy), (ix + 1, iy + 1)."""
        zf, ny = self._zf, self.ny
        return zf[k], zf[k + 1], zf[k + ny], zf[k + ny + 1]

    def height(self, x, y) -> np.ndarray:
        """Bilinear road height (m) at points ``(x, y)`` (m), any matching shapes."""
        k, tx, ty, _, _ = self._locate(x, y)
        z00, z01, z10, z11 = self._corners(k)
        a = z00 + (z10 - z00) * tx
        b = z01 + (z11 - z01) * tx
        return a + (b - a) * ty

    def height_and_slope(self, x, y) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Height (m) and its gradient ``dz/dx``, ``dz/dy`` (m/m) at points ``(x, y)``.

        The gradient is the exact derivative of the bilinear interpolant; it is
        zero across an edge the point was clamped to.
        """
        k, tx, ty, out_x, out_y = self._locate(x, y)
        z00, z01, z10, z11 = self._corners(k)
        ex0 = z10 - z00  # rise along x on the iy edge of the cell
        ex1 = z11 - z01  # ... and on the iy + 1 edge
        a = z00 + ex0 * tx
        b = z01 + ex1 * tx
        z = a + (b - a) * ty
        dzdx = (ex0 + (ex1 - ex0) * ty) * self._inv_dx
        dzdy = (b - a) * self._inv_dy
        if out_x.any():
            dzdx = np.where(out_x, 0.0, dzdx)
        if out_y.any():
            dzdy = np.where(out_y, 0.0, dzdy)
        return z, dzdx, dzdy

    def _blocks(self, bx: int, by: int) -> np.ndarray:
        """Maxima of node heights over blocks of ``bx`` x ``by`` cells; block ``b``
        spans nodes ``b*B .. (b+1)*B`` inclusive, so a cell is inside a block."""
        if (bx, by) not in self._block_max:
            m = _block_max_axis0(self._z, bx)
            self._block_max[(bx, by)] = _block_max_axis0(m.T, by).T
        return self._block_max[(bx, by)]

    def height_upper_bound(self, x_lo, x_hi, y_lo, y_hi, max_box_m: float) -> np.ndarray:
        """Upper bound of the road height (m) over axis-aligned boxes.

        Each box ``[x_lo, x_hi] x [y_lo, y_hi]`` must be at most ``max_box_m``
        on a side; the bound is the highest node of the grid blocks (of about
        ``max_box_m``, built once per size) that the box touches, so it is never
        below the bilinear surface inside the box (boxes outside the grid are
        clamped like point queries). Not counted as height queries.
        """
        x_lo, x_hi, y_lo, y_hi = (np.asarray(a, dtype=np.float64) for a in (x_lo, x_hi, y_lo, y_hi))
        if not (np.isfinite(max_box_m) and max_box_m > 0):
            raise ValueError(f"max_box_m must be a finite number > 0, got {max_box_m!r}")
        if np.any(x_hi - x_lo > max_box_m * (1 + 1e-9)) or np.any(y_hi - y_lo > max_box_m * (1 + 1e-9)):
            raise ValueError(f"height_upper_bound boxes must be at most max_box_m={max_box_m} m on a side")
        # Blocks at least two cells longer than a box, so a box touches at most 2 x 2 blocks.
        bx = int(np.ceil(max_box_m * self._inv_dx)) + 2
        by = int(np.ceil(max_box_m * self._inv_dy)) + 2
        blocks = self._blocks(bx, by)
        nbx, nby = blocks.shape
        i_lo = np.clip(np.floor((x_lo - self.x0) * self._inv_dx), 0, self.nx - 1).astype(np.intp) // bx
        i_hi = np.clip(np.ceil((x_hi - self.x0) * self._inv_dx), 0, self.nx - 1).astype(np.intp) // bx
        j_lo = np.clip(np.floor((y_lo - self.y0) * self._inv_dy), 0, self.ny - 1).astype(np.intp) // by
        j_hi = np.clip(np.ceil((y_hi - self.y0) * self._inv_dy), 0, self.ny - 1).astype(np.intp) // by
        i_hi = np.minimum(i_hi, nbx - 1)
        j_hi = np.minimum(j_hi, nby - 1)
        return np.maximum(np.maximum(blocks[i_lo, j_lo], blocks[i_hi, j_lo]),
                          np.maximum(blocks[i_lo, j_hi], blocks[i_hi, j_hi]))

    def mu(self, x, y) -> np.ndarray:
        """Friction coefficient at points ``(x, y)``; not counted as height queries."""
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        shape = np.broadcast_shapes(x.shape, y.shape)
        if self._mu_kind == "uniform":
            return np.full(shape, self._mu_data)
        if self._mu_kind == "sections":
            return self._mu_data(np.broadcast_to(x, shape))
        if self._mu_kind == "grid":
            k, tx, ty, _, _ = _bilinear_setup(np.broadcast_to(x, shape), np.broadcast_to(y, shape), self.x0,
                                              self.y0, self._inv_dx, self._inv_dy, self.nx, self.ny)
            m, ny = self._mu_data, self.ny
            a = m[k] + (m[k + ny] - m[k]) * tx
            b = m[k + 1] + (m[k + ny + 1] - m[k + 1]) * tx
            return a + (b - a) * ty
        value = np.asarray(self._mu_data(np.broadcast_to(x, shape), np.broadcast_to(y, shape)), dtype=np.float64)
        if value.shape != shape:
            value = np.broadcast_to(value, shape).copy() if value.ndim == 0 else value
        if value.shape != shape or not np.isfinite(value).all() or (value < 0).any():
            raise ValueError(f"mu callable must return finite values >= 0 of shape {shape}")
        return value
