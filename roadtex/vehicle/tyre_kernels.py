"""Compiled kernels of the multi-element tyre (:mod:`roadtex.vehicle.tyre`).

Why numba
---------
One tyre step evaluates a few thousand contact elements (standard resolution:
about 5 000 kept by the culling, 2 000-4 000 in contact), each a few dozen
floating-point operations, about three times per step (once per Newton
iterate). Written as numpy array expressions, a step was some 150 numpy calls
(gathers, ``bincount``, ``where``, reductions, small dense solves), each of
which costs a fixed 1-20 us of call overhead whatever the size of its
arrays: on a few thousand elements the overhead, not the arithmetic,
dominated (3-4 ms per step at standard resolution). Here the same arithmetic
runs in compiled loops, one pass over the elements per Newton iterate (road
lookup, tangent plane, assembly), and a step is one call of :func:`step` plus
the Python of ``Tyre._evaluate`` (validation and the result): 0.14-0.25 ms at
standard resolution on flat and 1 mm roads (see *Cost* below).

The equations, tolerances and the Newton / line-search logic are those of the
numpy implementation they replaced (see the :mod:`~roadtex.vehicle.tyre`
docstring). Implementation details that only change rounding: the Newton
system (banded belt plus the ring's border row) is solved by a banded
Cholesky factorisation with the border eliminated (a dense LU before), and
sums are taken in element order (numpy: pairwise or BLAS order). Elements
out of contact, which add exactly zero to the sums, are skipped there. Forces
and moments agree with the numpy implementation to about 2e-13 relative
(hundreds of steps on flat and 1 mm roads at the three resolutions; element
counts, lookups and culling identical).

Numerics
--------
Compiled with ``fastmath`` off and numpy's error model (a division by zero
gives inf or NaN as in numpy, no exception): every element-wise expression is
evaluated with the IEEE operations numpy used, in the same order (except the
brush's few reciprocals, below); only reductions (sums, dot products) may
round differently.

Cost
----
Measured on the project machine (one core, medians of repeated runs,
standard resolution, 5 km/h): ``bench/tyre_bench.py`` (1 ms steps) 0.14 ms per
step on a flat road, 0.18 ms on the qc_track 1 mm road, 0.25 ms on the
trailer_block one (0.23, 0.28 and 0.36-0.41 ms before the changes below); in
the trailer at 0.5 ms steps 0.19 ms for the wheel on trailer_block and
0.15 ms for the one on the level track (0.26 and 0.21 ms before), a
real-time factor of 1.07 (0.77-0.85). Where the time goes: the
first road sample of a step reads every element kept by the culling
(3 000-5 000; about 8 ns each), the later samples of the line search only
those that may be in contact, the brush costs about 20 ns per element in
contact, the culling 15-25 us, the Newton systems a few us per iteration,
the Python of ``Tyre._evaluate`` and the call about 15 us.

What made it so, and why none of it changes the result:

* **Skipping cells that cannot touch the road** in the line-search samples
  (:func:`_newton`, :func:`skip_field`): a rigorous bound (the largest road
  slope near the element times the base's movement since the first sample)
  proves their compression negative; they add exactly nothing to any sum
  and their lookups could change nothing, so iterates and results are bit
  for bit those of reading them (their lookups are still counted). Most
  steps need three samples on a rough road; the second and third now read
  little more than the cells in contact, about half of those the culling
  keeps.
* **Simple loops** instead of one fused loop per element (:func:`_pass`,
  :func:`_brush`): bases per culling cell, grid cells and fractions, heights
  and slopes, then the elements in contact; the brush over blocks of
  ``CHUNK`` contacts. The compiler vectorises the loops without lookups. The
  arithmetic of each element and the order of every sum are unchanged, so
  the sample is bit for bit the same. The brush multiplies by one
  reciprocal where it divided three or four times by the same number (the
  road normal ``(-h_x, -h_y, 1) / s``, the unit belt tangent, ``mu f / k_t``):
  that rounds differently in the last bit; forces agree with the divisions to
  about 1e-14 relative, far inside the solver's tolerances.
* **Culling** (:func:`_cull`): the tread points' sines and cosines from a table
  per resolution (:func:`tip_trig`, the same values), block indices from a
  table instead of a division per box (:func:`block_table`, the same
  integers), a cell's box from its two tread points and two strip offsets
  (the smallest of the four corner sums is the sum of the two smaller terms:
  exact, as rounding is monotonic), and the elements' group numbers written
  directly. The same cells are kept.
* **Sums two segments at a time** in the Newton system's assembly
  (:func:`_hessian_sums`, :func:`_scatter_groups`): the same additions in the
  same order, twice as many in flight.
* **Bristles stored strip by strip** (``Tyre._d``, ``(strip, row, 3)``): the
  elements of a culling cell are consecutive rows of one strip, so their
  bristles are contiguous; ``Tyre.get_state`` / ``set_state`` keep the
  ``(row, strip, 3)`` layout.
* **Less Python per step** (``Tyre._evaluate``): float64 arrays of the right
  shape go to the kernel as they are and the kernel checks that they are
  finite (status ``E_INPUT``); anything else is validated as before, with the
  same errors in the same order. The result is built without the dataclass's
  generated ``__init__`` and with views of the step's own output array.
* The road's skip field is computed once per road (about 30 ms for a 3 m x
  0.6 m grid at 2 mm, beside 200 ms for the footprint averaging of
  ``Tyre.prepare_road``) and shared by the tyres given that same road.

Levers tried and left: a smaller culling margin (0.3-0.5 mm instead of
1 mm) evaluates only 3-10 % fewer elements at 5 km/h and makes most steps at
60 km/h redo the culling; a better warm start cannot save a Newton sample
without stopping short of the converged result (the last step is needed to
reach the tolerance the reference reaches), and a single fused loop per
contact runs slower than the split loops.

Forces and moments of 300-step runs (flat road, both 1 mm roads, a 10 x 10 mm
cleat; half, standard and double resolution; 5 and 60 km/h; with and without
slip, lateral sliding and a vertical oscillation) agree with the previous
implementation to 3.4e-11 N (1e-14 relative), with identical element,
contact, sliding and lookup counts.

First call
----------
The kernels are compiled with ``cache=True``: the first use in a fresh
environment compiles them, about 40 s on the project machine (the ring-law
calibration kernel at the first ``Tyre()``, :func:`step` and
:func:`skip_field` at the first step), and writes the machine code to
``__pycache__`` beside this file (or ``NUMBA_CACHE_DIR``); later processes load
it from there in well under a second. The cache is invalidated automatically
when this file or numba changes. One compiled version serves all tyres and
roads: the callers pass contiguous float64 / int64 arrays only (another
layout would compile another version).
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["block_table", "height_and_slope", "newton_flat", "road_arrays", "skip_field", "step", "tip_trig"]

_jit = numba.njit(cache=True, nogil=True, error_model="numpy")

# Status codes of :func:`step` (iout[0]); detail in iout[1] and the float outputs.
OK = 0
NO_CULL = 1  # no element may touch the road: the caller relaxes the belt
NO_TOUCH = 2  # elements were evaluated, none is in contact (state updated, bristles forgotten)
NEED_BLOCKS = 3  # the culling needs block maxima of another size (iout[1] level, F_NEED size)
MOVED = 4  # the belt moved more than the culling allowed for: redo conservatively
NEED_MU = 5  # friction is a Python callable: mu wanted at the contact points (returned)
E_ROTATION = 10
E_FLAT = 11
E_OVERLAP = 12
E_NONFINITE = 13
E_OUT_OF_GRID = 14  # iout[1]: points outside the grid in the failing lookup
E_WINDOW = 15  # iout[1]: window size
E_LINE_SEARCH = 16
E_NEWTON = 17  # iout[1]: elements in contact
E_SINGULAR = 18
E_INPUT = 19  # a non-finite wheel position, rotation, velocity or angular velocity

# Friction kinds.
MU_UNIFORM = 0
MU_GRID = 1
MU_SECTIONS = 2
MU_CALLABLE = 3
MU_GIVEN = 4  # values precomputed by the caller, one per contact element

# Integer outputs.
I_STATUS, I_DETAIL, I_EVAL, I_CONTACT, I_SLIDING, I_QUERIES, I_OUT, I_NODES = range(8)
N_IOUT = 8
# Float outputs.
(F_SPIN, F_PHI, F_OVERLAP, F_S, F_NEED, F_FX, F_FY, F_FZ, F_MX, F_MY, F_MZ, F_LOADED, F_LENGTH, F_MAXW,
 F_DW) = range(15)
F_FORCE = 15  # 3: force, world
F_TORQUE = 18  # 3: torque about the centre, world
F_FROAD = 21  # 3: force, road axes
F_POINT = 24  # 3: contact point
N_FOUT = 27



def road_arrays(road):
    """The fields of a :class:`~roadtex.vehicle.road_surface.RoadSurface` the kernels
    read: ``(zf, geometry (x0, y0, 1/dx, 1/dy), (nx, ny, raise?))``."""
    return (road._zf, np.array([road.x0, road.y0, road._inv_dx, road._inv_dy]),
            np.array([road.nx, road.ny, road.out_of_grid == "raise"], dtype=np.int64))


def tip_trig(n_seg, q, dphi):
    """``sin`` and ``cos`` of the culling's tread points ``t dphi``, ``t = i + j / q``
    (``i`` from ``-n_seg`` to ``n_seg``, ``j`` from 0 to ``q - 1``), at index
    ``(i + n_seg) q + j``: the values :func:`_tip` computed itself before (the same
    float expressions, the same ``sin`` and ``cos``), constant per resolution."""
    out = np.empty((2, 2 * n_seg * q + 1))
    for i in range(-n_seg, n_seg + 1):
        for j in range(q if i < n_seg else 1):
            phi = (i + j / q) * dphi
            out[0, (i + n_seg) * q + j] = math.sin(phi)
            out[1, (i + n_seg) * q + j] = math.cos(phi)
    return out


def block_table(nx, ny, bx, by):
    """Node index to block index of the culling's block maxima: ``ix // bx`` at ``ix``,
    ``iy // by`` at ``nx + iy`` (:func:`_upper_bound`)."""
    return np.concatenate([np.arange(nx) // bx, np.arange(ny) // by]).astype(np.int64)


SKIP_CELLS = 2
"""Radius, in grid cells, of the neighbourhood over which :func:`skip_field` bounds the
road's slope (an element moving farther within a Newton step is always read)."""


@_jit
def skip_field(zf, rg, rd):
    """Per road cell ``k = ix ny + iy`` (the index of :func:`_lookup`), a lower bound of
    ``1 / sqrt(1 + L^2)``, ``L`` the largest slope of the bilinear road over the cells
    within ``SKIP_CELLS`` of it (float32, rounded down; see :func:`_newton`).

    Inside a cell each slope component is a convex combination of two node-to-node
    rises (``dh/dx`` of the rises along its two x edges, ``dh/dy`` of its two y
    edges), so the cell's slope is at most ``sqrt(ex^2 + ey^2)`` with ``ex``, ``ey``
    the larger rise per unit length; ``h`` is continuous, so
    ``|h(p) - h(q)| <= L |p - q|`` on any segment through those cells."""
    nx, ny = rd[0], rd[1]
    inv_dx, inv_dy = rg[2], rg[3]
    r = SKIP_CELLS
    # The cells' slopes are kept for the 2 r + 1 rows a running maximum along x needs (a ring of
    # rows), not for the whole road: on a 100 m road at 1 mm two full float64 fields were 800 MB.
    m = 2 * r + 1
    ring = np.zeros((m, ny))
    row = np.zeros(ny)
    out = np.zeros(nx * ny, dtype=np.float32)
    last = nx - 2  # cells 0 .. nx - 2 along x
    for i in range(0, min(r, last) + 1):
        _slope_row(zf, ny, inv_dx, inv_dy, i, ring[i % m])
    for i in range(nx - 1):
        nxt = i + r
        if i > 0 and nxt <= last:
            _slope_row(zf, ny, inv_dx, inv_dy, nxt, ring[nxt % m])
        for j in range(ny - 1):  # running maximum along x, then along y
            acc = 0.0
            for ii in range(max(i - r, 0), min(i + r, last) + 1):
                acc = max(acc, ring[ii % m, j])
            row[j] = acc
        for j in range(ny - 1):
            acc = 0.0
            for jj in range(max(j - r, 0), min(j + r, ny - 2) + 1):
                acc = max(acc, row[jj])
            q = 1.0 / math.sqrt(1.0 + acc * acc) * (1.0 - 1e-6)  # (float32 rounds by < 6e-8)
            out[i * ny + j] = np.float32(q) if acc < np.inf else np.float32(0.0)
    return out


@_jit
def _slope_row(zf, ny, inv_dx, inv_dy, i, dest):
    """The slope bounds of the cells of row ``i`` (see :func:`skip_field`) into ``dest``."""
    for j in range(ny - 1):
        k = i * ny + j
        ex = max(abs(zf[k + ny] - zf[k]), abs(zf[k + ny + 1] - zf[k + 1])) * inv_dx
        ey = max(abs(zf[k + 1] - zf[k]), abs(zf[k + ny + 1] - zf[k + ny])) * inv_dy
        v = math.sqrt(ex * ex + ey * ey)
        dest[j] = v if math.isfinite(v) else np.inf


# ----------------------------------------------------------------------------- road


@_jit
def _lookup(zf, nx, ny, x0, y0, inv_dx, inv_dy, x, y):
    """Bilinear height and gradient at one point, as :meth:`RoadSurface.height_and_slope`
    (clamped; zero slope across a clamped edge); also 1 if the point was clamped."""
    fx = (x - x0) * inv_dx
    fy = (y - y0) * inv_dy
    out_x = fx < 0.0 or fx > nx - 1
    out_y = fy < 0.0 or fy > ny - 1
    fx = min(max(fx, 0.0), nx - 1)
    fy = min(max(fy, 0.0), ny - 1)
    ix = min(int(fx), nx - 2)
    iy = min(int(fy), ny - 2)
    tx = fx - ix
    ty = fy - iy
    k = ix * ny + iy
    z00, z01, z10, z11 = zf[k], zf[k + 1], zf[k + ny], zf[k + ny + 1]
    ex0 = z10 - z00
    ex1 = z11 - z01
    a = z00 + ex0 * tx
    b = z01 + ex1 * tx
    z = a + (b - a) * ty
    dzdx = 0.0 if out_x else (ex0 + (ex1 - ex0) * ty) * inv_dx
    dzdy = 0.0 if out_y else (b - a) * inv_dy
    return z, dzdx, dzdy, 1 if (out_x or out_y) else 0


@_jit
def height_and_slope(zf, geo, dims, x, y):
    """Bilinear height and slopes of points (1-D arrays; see :func:`road_arrays`):
    ``(h, dh/dx, dh/dy, points clamped)``, as :meth:`RoadSurface.height_and_slope`
    (which also counts the queries and applies the out-of-grid rule)."""
    n = x.size
    h = np.empty(n)
    hx = np.empty(n)
    hy = np.empty(n)
    n_out = 0
    for i in range(n):
        h[i], hx[i], hy[i], o = _lookup(zf, dims[0], dims[1], geo[0], geo[1], geo[2], geo[3], x[i], y[i])
        n_out += o
    return h, hx, hy, n_out


@_jit
def _upper_bound(blocks, tab, nx, ny, x0, y0, inv_dx, inv_dy, x_lo, x_hi, y_lo, y_hi):
    """:meth:`RoadSurface.height_upper_bound` of one box, from its block maxima; ``tab``
    maps a node index to its block index (``ix // bx``, then ``nx + iy`` to ``iy // by``).
    The box's node range is clamped to the grid first (``floor``, ``ceil`` of the clamped
    fraction: the same nodes)."""
    nbx, nby = blocks.shape
    fx_lo = min(max((x_lo - x0) * inv_dx, 0.0), nx - 1.0)
    fx_hi = min(max((x_hi - x0) * inv_dx, 0.0), nx - 1.0)
    fy_lo = min(max((y_lo - y0) * inv_dy, 0.0), ny - 1.0)
    fy_hi = min(max((y_hi - y0) * inv_dy, 0.0), ny - 1.0)
    i0 = int(fx_lo)
    i1 = int(fx_hi)
    i1 += i1 < fx_hi
    j0 = int(fy_lo)
    j1 = int(fy_hi)
    j1 += j1 < fy_hi
    # (clamped again: a NaN box has no meaningful range, but must not read out of bounds)
    i_lo = tab[min(max(i0, 0), nx - 1)]
    i_hi = min(tab[min(max(i1, 0), nx - 1)], nbx - 1)
    j_lo = tab[nx + min(max(j0, 0), ny - 1)]
    j_hi = min(tab[nx + min(max(j1, 0), ny - 1)], nby - 1)
    return max(max(blocks[i_lo, j_lo], blocks[i_hi, j_lo]), max(blocks[i_lo, j_hi], blocks[i_hi, j_hi]))


@_jit
def _block_size(base, largest):
    size = base
    while size < largest:
        size *= 2.0
    return size


# ----------------------------------------------------------------------------- ring law


@_jit
def _ring_piece(rs, rf, re, rk, s):
    """``(f0, e0, k, ds)`` of the ring law's piece holding ``s`` (:class:`_RingLaw`)."""
    if s < 0.0:
        return 0.0, 0.0, rk[0], s
    last = rs.size - 1
    j = min(np.searchsorted(rs, s, side="right") - 1, last)
    return rf[j], re[j], rk[min(j, last - 1)], s - rs[j]


# ----------------------------------------------------------------------------- belt


@_jit
def _belt_band(ke, ce, n_nodes, has_dt, dt, x_old, ab, rhs):
    """Banded (upper, 4 diagonals) ``K + C / dt`` of ``n_nodes`` belt nodes clamped beyond
    both ends (Hermite beam elements ``ke``, ``ce`` assembled as
    :meth:`_Structure.belt_matrices` did), and ``rhs = (C / dt) x_old``; static
    (``has_dt`` false): ``K`` and zero."""
    n = 2 * n_nodes
    kb = np.zeros((n, 4))
    cb = np.zeros((n, 4))
    # Element e spans ghost-system DOFs 2e .. 2e + 3, i.e. window DOFs 2e - 2 .. 2e + 1.
    for e in range(n_nodes + 1):
        for i in range(4):
            r = 2 * e - 2 + i
            if r < 0 or r >= n:
                continue
            for j in range(i, 4):
                col = 2 * e - 2 + j
                if col >= n:
                    continue
                kb[r, j - i] += ke[i, j]
                cb[r, j - i] += ce[i, j]
    for r in range(n):
        for d in range(4):
            ab[r, d] = kb[r, d] + cb[r, d] / dt if has_dt else kb[r, d]
    for r in range(n):
        acc = 0.0
        if has_dt:
            for col in range(max(0, r - 3), min(n, r + 4)):
                cv = cb[col, r - col] if col < r else cb[r, col - r]
                acc += (cv / dt) * x_old[col]
        rhs[r] = acc


@_jit
def _band_matvec(ab, x, out):
    n = x.size
    for r in range(n):
        acc = 0.0
        for col in range(max(0, r - 3), min(n, r + 4)):
            acc += (ab[col, r - col] if col < r else ab[r, col - r]) * x[col]
        out[r] = acc


@_jit
def _cholesky_band(hb, lb):
    """Banded Cholesky ``H = L L'`` (``lb[i, d] = L[i, i - d]``); False if not positive definite."""
    n = hb.shape[0]
    for i in range(n):
        for j in range(max(0, i - 3), i + 1):
            acc = hb[j, i - j]
            for k in range(max(0, i - 3), j):
                acc -= lb[i, i - k] * lb[j, j - k]
            if j == i:
                if not acc > 0.0:
                    return False
                lb[i, 0] = math.sqrt(acc)
            else:
                lb[i, i - j] = acc / lb[j, 0]
    return True


@_jit
def _cholesky_solve(lb, b, out):
    n = b.size
    for i in range(n):
        acc = b[i]
        for k in range(max(0, i - 3), i):
            acc -= lb[i, i - k] * out[k]
        out[i] = acc / lb[i, 0]
    for i in range(n - 1, -1, -1):
        acc = out[i]
        for k in range(i + 1, min(n, i + 4)):
            acc -= lb[k, k - i] * out[k]
        out[i] = acc / lb[i, 0]


@_jit
def _group_values(x, basis, n_quads, out):
    """Deflection (or slope, with the derivative basis) at every (segment, sub-position)
    group of a window with DOFs ``x = (w_0, theta_0, w_1, ...)``."""
    m = basis.shape[0]
    for a in range(n_quads):
        w0, t0, w1, t1 = x[2 * a], x[2 * a + 1], x[2 * a + 2], x[2 * a + 3]
        for k in range(m):
            out[a * m + k] = w0 * basis[k, 0] + t0 * basis[k, 1] + w1 * basis[k, 2] + t1 * basis[k, 3]


@_jit
def _hessian_sums(s1, outer, n_quads, hq):
    """``hq[a, p] = sum_k s1[a m + k] outer[k, p]`` (the groups' ``k c^2`` on the ten
    basis products of segment ``a``), each sum over the groups in order; two segments at
    a time (twenty independent sums in flight)."""
    m = outer.shape[0]
    a = 0
    while a < n_quads:
        b = min(a + 1, n_quads - 1)  # (the last segment alone when n_quads is odd)
        h0 = h1 = h2 = h3 = h4 = h5 = h6 = h7 = h8 = h9 = 0.0
        g0 = g1 = g2 = g3 = g4 = g5 = g6 = g7 = g8 = g9 = 0.0
        for kk in range(m):
            sa = s1[a * m + kk]
            sb = s1[b * m + kk]
            o0, o1, o2, o3, o4 = outer[kk, 0], outer[kk, 1], outer[kk, 2], outer[kk, 3], outer[kk, 4]
            o5, o6, o7, o8, o9 = outer[kk, 5], outer[kk, 6], outer[kk, 7], outer[kk, 8], outer[kk, 9]
            h0 += sa * o0
            h1 += sa * o1
            h2 += sa * o2
            h3 += sa * o3
            h4 += sa * o4
            h5 += sa * o5
            h6 += sa * o6
            h7 += sa * o7
            h8 += sa * o8
            h9 += sa * o9
            g0 += sb * o0
            g1 += sb * o1
            g2 += sb * o2
            g3 += sb * o3
            g4 += sb * o4
            g5 += sb * o5
            g6 += sb * o6
            g7 += sb * o7
            g8 += sb * o8
            g9 += sb * o9
        hq[a, 0], hq[a, 1], hq[a, 2], hq[a, 3], hq[a, 4] = h0, h1, h2, h3, h4
        hq[a, 5], hq[a, 6], hq[a, 7], hq[a, 8], hq[a, 9] = h5, h6, h7, h8, h9
        hq[b, 0], hq[b, 1], hq[b, 2], hq[b, 3], hq[b, 4] = g0, g1, g2, g3, g4
        hq[b, 5], hq[b, 6], hq[b, 7], hq[b, 8], hq[b, 9] = g5, g6, g7, g8, g9
        a += 2


@_jit
def _scatter_groups(sums, basis, n_quads, out, vals):
    """Add per-group sums, weighted by the group's basis, to the DOFs of its segment
    (``vals`` (n_quads, 4) workspace). Each segment's four weighted sums run over its
    groups together (independent additions in flight, each in group order)."""
    m = basis.shape[0]
    a = 0
    while a < n_quads:  # (two segments at a time, as _hessian_sums)
        b = min(a + 1, n_quads - 1)
        v0 = v1 = v2 = v3 = 0.0
        u0 = u1 = u2 = u3 = 0.0
        for k in range(m):
            sk = sums[a * m + k]
            sl = sums[b * m + k]
            b0, b1, b2, b3 = basis[k, 0], basis[k, 1], basis[k, 2], basis[k, 3]
            v0 += sk * b0
            v1 += sk * b1
            v2 += sk * b2
            v3 += sk * b3
            u0 += sl * b0
            u1 += sl * b1
            u2 += sl * b2
            u3 += sl * b3
        vals[a, 0], vals[a, 1], vals[a, 2], vals[a, 3] = v0, v1, v2, v3
        vals[b, 0], vals[b, 1], vals[b, 2], vals[b, 3] = u0, u1, u2, u3
        a += 2
    out[:] = 0.0
    for j in range(4):
        for a in range(n_quads):
            out[2 * a + j] += vals[a, j]


# ----------------------------------------------------------------------------- Newton


@_jit
def _pass_calib(defl, group, k, u_free, cos_t, u_out, sums):
    """Road sample of the calibration's flat road (:func:`newton_flat`): ``u = u_free -
    cos_t w``, ``c = cos_t``, no ring (see :func:`_pass`)."""
    sums[:, :] = 0.0
    uu = 0.0
    for e in range(group.size):
        g = group[e]
        u = u_free[e] - cos_t[e] * defl[g]
        u_out[e] = u
        if u > 0.0:  # (elements out of contact add nothing)
            c = cos_t[e]
            fe = k * u
            kc = k * c
            uu += u * u
            sums[0, g] += c * fe
            sums[1, g] += kc * c
    return OK, 0, uu, 0.0, 0.0


@_jit
def _pass(full, cells, n_cells, per, defl, s, group, strip, k, has_ring, r0, lat, er, zw, zf, rg, rd, qf, cap,
          u_out, hxy_out, sums, ws_f, ws_i, ws_g, cell_slack, cell_out):
    """One road sample of a Newton iterate, fused with its assembly.

    Element bases at the group deflections ``defl`` (of the belt DOFs of the
    iterate, :func:`_group_values`) and ring offset ``s``, their compression
    ``u`` (the vertical overlap of the tread with the road, into ``u_out``)
    and, for the elements in contact (``u > 0``, force ``f = k u``), its
    losses per unit belt deflection (``c``) and ring offset (``cs``), i.e.
    the tangent planes of the road, summed per (segment, sub-position) group
    (the group's weights on the four DOFs of its segment are shared):
    ``sums[0] = sum c f``, ``sums[1] = sum k c^2``, ``sums[2] = sum k c cs``.
    Returns ``(status, points outside the grid, sum u^2, sum cs f, sum k cs^2)``
    (sums over the elements in contact); the road's slopes at the elements in
    contact go to ``hxy_out``.

    The elements come in culling cells of ``per``: element ``c per + p`` of cell
    ``c`` has group ``group[c per] + p`` and the cell's strip. ``full``: every
    cell (the first sample of a step), which also records per cell how far its
    elements' bases may move before one can touch the road or cross a grid line
    of the edge (``cell_slack``), and how many are outside the grid
    (``cell_out``; see :func:`_newton`). Otherwise the ``n_cells`` cells
    ``cells`` only (the caller sets ``u_out`` of the others).

    Element ``e`` of group ``g`` in strip ``j`` has its base at
    ``lat[:, j] + s z_w + (r0 - w_g) er[:, g]`` (``lat = C + y_j e_y``,
    ``er = e_r`` of the group's row), computed in that order; its bilinear
    lookup is :func:`_lookup`'s arithmetic. The work is split into simple
    loops over the elements sampled (bases; grid cells and fractions; heights
    and slopes; the elements in contact), which the compiler vectorises where
    no lookup is involved; ``ws_f`` (5, n), ``ws_i`` (2, n) and ``ws_g`` (3, groups)
    are their workspace.
    """
    nx, ny = rd[0], rd[1]
    x0, y0, inv_dx, inv_dy = rg[0], rg[1], rg[2], rg[3]
    xmax = nx - 1
    ymax = ny - 1
    dx_m = 1.0 / inv_dx
    dy_m = 1.0 / inv_dy
    sz0, sz1, sz2 = s * zw[0], s * zw[1], s * zw[2]
    zw0, zw1, zw2 = zw[0], zw[1], zw[2]
    n_g = defl.size
    gx = ws_g[0]
    gy = ws_g[1]
    gz = ws_g[2]
    erx = er[0]
    ery = er[1]
    erz = er[2]
    for g in range(n_g):
        rad = r0 - defl[g]
        gx[g] = rad * erx[g]
        gy[g] = rad * ery[g]
        gz[g] = rad * erz[g]
    bxa = ws_f[0]
    bya = ws_f[1]
    bza = ws_f[2]
    txa = ws_f[3]
    tya = ws_f[4]
    kza = ws_i[0]
    ofa = ws_i[1]
    n = 0
    for ci in range(n_cells):
        cell = ci if full else cells[ci]
        e0 = cell * per
        g0 = group[e0]
        j = strip[e0]
        lx = lat[0, j] + sz0
        ly = lat[1, j] + sz1
        lz = lat[2, j] + sz2
        for p in range(per):
            bxa[n + p] = lx + gx[g0 + p]
            bya[n + p] = ly + gy[g0 + p]
            bza[n + p] = lz + gz[g0 + p]
        n += per
    n_bad = 0
    n_out = 0
    nx2 = nx - 2
    ny2 = ny - 2
    for i in range(n):
        bx = bxa[i]
        by = bya[i]
        n_bad += not (math.isfinite(bx) and math.isfinite(by))
        fx = (bx - x0) * inv_dx
        fy = (by - y0) * inv_dy
        out_x = (fx < 0.0) | (fx > xmax)
        out_y = (fy < 0.0) | (fy > ymax)
        n_out += out_x | out_y
        if full:  # distance to the nearest grid line of the edge, m (into bya: read above)
            bya[i] = min(min(abs(fx), abs(fx - xmax)) * dx_m, min(abs(fy), abs(fy - ymax)) * dy_m)
        fx = min(max(fx, 0.0), xmax)
        fy = min(max(fy, 0.0), ymax)
        ix = min(int(fx), nx2)
        iy = min(int(fy), ny2)
        txa[i] = fx - ix
        tya[i] = fy - iy
        kza[i] = ix * ny + iy
        ofa[i] = out_x + 2 * out_y
    if n_bad:  # (before any height is read: a non-finite point has no cell)
        return E_NONFINITE, 0, 0.0, 0.0, 0.0
    if n_out and rd[2]:
        return E_OUT_OF_GRID, n_out, 0.0, 0.0, 0.0
    # Heights and slopes (u into bxa, slopes into txa, tya: each read before written).
    for i in range(n):
        kz = kza[i]
        tx = txa[i]
        ty = tya[i]
        z00 = zf[kz]
        z01 = zf[kz + 1]
        z10 = zf[kz + ny]
        z11 = zf[kz + ny + 1]
        ex0 = z10 - z00  # rise along x on the iy edge of the cell
        ex1 = z11 - z01  # ... and on the iy + 1 edge
        a = z00 + ex0 * tx
        b = z01 + ex1 * tx
        u = a + (b - a) * ty - bza[i]
        bxa[i] = u
        txa[i] = (ex0 + (ex1 - ex0) * ty) * inv_dx
        tya[i] = (b - a) * inv_dy
        if full:
            bya[i] = min(min(-u * qf[kz], bya[i]), cap)
    s0 = sums[0]
    s1 = sums[1]
    s2 = sums[2]
    for g in range(n_g):
        s0[g] = 0.0
        s1[g] = 0.0
        s2[g] = 0.0
    hx_o = hxy_out[0]
    hy_o = hxy_out[1]
    uu = 0.0
    cs_f = 0.0
    kcs = 0.0
    i = 0
    for ci in range(n_cells):
        cell = ci if full else cells[ci]
        e0 = cell * per
        g0 = group[e0]
        if full:
            sl = np.inf
            no = 0
            for p in range(per):
                sl = min(sl, bya[i + p])
                no += ofa[i + p] != 0
            cell_slack[cell] = sl
            cell_out[cell] = no
        for p in range(per):
            u = bxa[i]
            e = e0 + p
            u_out[e] = u
            if u > 0.0:  # (elements out of contact add nothing)
                g = g0 + p
                of = ofa[i]
                # Slopes of the bilinear road, zero across an edge the point was clamped to.
                hx = 0.0 if of & 1 else txa[i]
                hy = 0.0 if of & 2 else tya[i]
                c = hx * erx[g] + hy * ery[g] - erz[g]  # -du/dw: the tip moves along -e_r
                cs = zw2 - hx * zw0 - hy * zw1  # -du/ds: the tip moves along z_w
                hx_o[e] = hx
                hy_o[e] = hy
                fe = k * u
                kc = k * c
                uu += u * u
                s0[g] += c * fe
                s1[g] += kc * c
                if has_ring:
                    s2[g] += kc * cs
                    cs_f += cs * fe
                    kcs += k * cs * cs
            i += 1
    return OK, n_out, uu, cs_f, kcs


@_jit
def _energy(x, s, uu, ab, rhs, k, has_ring, rs, rf, re, rk, s_old, c_ring_dt, work):
    """``1/2 x'A x - rhs'x + G(s) + c_ring_dt/2 (s - s_old)^2 + k/2 sum max(u, 0)^2``."""
    _band_matvec(ab, x, work)
    xax = 0.0
    rx = 0.0
    for i in range(x.size):
        xax += (0.5 * x[i]) * work[i]
        rx += rhs[i] * x[i]
    en = xax - rx + 0.5 * k * uu
    if has_ring:
        f0, e0, kr, ds = _ring_piece(rs, rf, re, rk, s)
        en += e0 + f0 * ds + 0.5 * kr * ds * ds + 0.5 * c_ring_dt * (s - s_old) ** 2
    return en


SKIP_SAFETY_M = 1e-9
"""Extra distance (m) an element must keep from the road and the grid edges to be
skipped in a road sample (covers rounding, orders of magnitude above it)."""


@_jit
def _newton(calib, group, basis, k, ab, rhs, x, has_ring, rs, rf, re, rk, s_old, c_ring_dt,
            strip, per, lat, er, zw, r0, zf, rg, rd, qf, u_free, cos_t, max_iter, step_tol, rounding_step, ls_min,
            counts):
    """Minimise the convex contact energy over the belt DOFs ``x`` (updated in place)
    and the ring offset ``s`` (from ``s_old``).

    Energy ``1/2 x'A x - rhs'x + G(s) + c_ring_dt/2 (s - s_old)^2 + sum k/2 max(u, 0)^2``.
    Newton's method on the tangent planes of the road, with an Armijo line
    search on the energy evaluated on the road, so the solution is the
    equilibrium on the road as it is (no lag of one step behind the
    deformation, which near a kink of the road surface would oscillate).
    Returns ``(status, detail, s, u, road slopes (2, n) at the elements in contact)``
    of the solution; ``counts`` (lookups, points outside the grid) is advanced
    per road sample. ``calib``: the calibration's flat road (:func:`_pass_calib`).

    Cells that cannot touch the road are skipped: the first road sample reads
    every element; later ones (the trial points of the line search) only the
    culling cells (of ``per`` elements) that might be in contact there. An
    element's base moves from the first sample by at most
    ``|s - s_0| + |w_g - w_g0|`` (``z_w`` and ``e_r`` are unit vectors; ``w_g``
    its group's deflection), and its compression ``u = h(B_x, B_y) - B_z``
    changes by at most ``sqrt(1 + L^2)`` times that, ``L`` the road's largest
    slope within ``SKIP_CELLS`` grid cells (:func:`skip_field`; no farther
    movement is allowed). A cell whose elements all have a first-sample ``u``
    more negative than that bound (plus ``SKIP_SAFETY_M``), and which are all
    farther than the movement from every grid line of the edge (so their
    out-of-grid status is the first sample's), has ``u < 0`` exactly: it adds
    nothing to any sum, and its lookups would change nothing. Sums, iterates
    and the result are therefore bit for bit those of reading every element;
    its lookups and out-of-grid points are counted as if it had been read.
    """
    n = x.size
    n_quads = n // 2 - 1
    m = basis.shape[0]
    n_groups = n_quads * m
    n_el = group.size
    s = s_old if has_ring else 0.0
    u_cur = np.empty(n_el)
    u_trial = np.empty(n_el)
    hxy = np.empty((2, n_el))
    hxy_t = np.empty((2, n_el))
    ws_g = np.empty((3, n_groups))
    # The basis products b_i b_j (i <= j) of each sub-position, and their group sums.
    outer = np.empty((m, 10))
    for kk in range(m):
        p = 0
        for i in range(4):
            for j in range(i, 4):
                outer[kk, p] = basis[kk, i] * basis[kk, j]
                p += 1
    hq = np.empty((n_quads, 10))
    vals = np.empty((n_quads, 4))
    sums = np.empty((3, n_groups))
    sums_t = np.empty((3, n_groups))
    defl = np.empty(n_groups)
    defl0 = np.empty(n_groups)
    gw = np.empty(n)
    scat = np.empty(n)
    border = np.empty(n)
    hb = np.empty((n, 4))
    lb = np.empty((n, 4))
    neg = np.empty(n)
    z = np.empty(n)
    y = np.empty(n)
    dx = np.empty(n)
    x_t = np.empty(n)
    work = np.empty(n)
    n_cells = 0 if calib else n_el // per
    ws_f = np.empty((5, n_el))
    ws_i = np.empty((2, n_el), dtype=np.int64)
    cell_slack = np.empty(n_cells)
    cell_out = np.empty(n_cells, dtype=np.int64)
    cells = np.empty(n_cells, dtype=np.int64)
    n_blk = n_groups // per if not calib else 0
    blk_move = np.empty(n_blk)
    u0 = np.empty(n_el) if not calib else u_cur
    cap = 0.0 if calib else SKIP_CELLS * min(1.0 / rg[2], 1.0 / rg[3]) * (1.0 - 1e-9)

    _group_values(x, basis, n_quads, defl0)
    if calib:
        st, n_out, uu, cs_f, kcs = _pass_calib(defl0, group, k, u_free, cos_t, u_cur, sums)
    else:
        st, n_out, uu, cs_f, kcs = _pass(True, cells, n_cells, per, defl0, s, group, strip, k, has_ring, r0, lat, er,
                                         zw, zf, rg, rd, qf, cap, u_cur, hxy, sums, ws_f, ws_i, ws_g, cell_slack,
                                         cell_out)
    if st != OK:
        return st, n_out, s, u_cur, hxy
    counts[0] += n_el
    counts[1] += n_out
    s0 = s
    if not calib:
        u0[:] = u_cur
    en = _energy(x, s, uu, ab, rhs, k, has_ring, rs, rf, re, rk, s_old, c_ring_dt, work)
    for _ in range(max_iter):
        # Gradient in the belt DOFs.
        _band_matvec(ab, x, work)
        _scatter_groups(sums[0], basis, n_quads, scat, vals)
        for i in range(n):
            gw[i] = work[i] - rhs[i] - scat[i]
        # Hessian: A plus the groups' k c c' on the four DOFs of their segment (upper band).
        _hessian_sums(sums[1], outer, n_quads, hq)
        hb[:, :] = ab
        p = 0
        for i in range(4):
            for j in range(i, 4):
                for a in range(n_quads):
                    hb[2 * a + i, j - i] += hq[a, p]
                p += 1
        if not _cholesky_band(hb, lb):
            return E_SINGULAR, 0, s, u_cur, hxy
        for i in range(n):
            neg[i] = -gw[i]
        _cholesky_solve(lb, neg, z)
        if has_ring:
            f0, _, kr, ds = _ring_piece(rs, rf, re, rk, s)
            gs = f0 + kr * ds + c_ring_dt * (s - s_old) - cs_f
            _scatter_groups(sums[2], basis, n_quads, border, vals)
            hss = kr + c_ring_dt + kcs
            # The ring's border row eliminated: [H b; b' hss] [dx; ds] = [-gw; -gs].
            _cholesky_solve(lb, border, y)
            bz = 0.0
            by = 0.0
            for i in range(n):
                bz += border[i] * z[i]
                by += border[i] * y[i]
            dsr = (-gs - bz) / (hss - by)
            for i in range(n):
                dx[i] = z[i] - y[i] * dsr
            slope = 0.0
            for i in range(n):
                slope += gw[i] * dx[i]
            slope = slope + gs * dsr
        else:
            dsr = 0.0
            dx[:] = z
            slope = 0.0
            for i in range(n):
                slope += gw[i] * dx[i]
        size = abs(dsr)
        for i in range(0, n, 2):
            size = max(size, abs(dx[i]))
        if slope >= 0.0 or size < step_tol:
            return OK, 0, s, u_cur, hxy  # at the minimum to rounding
        alpha = 1.0
        while True:
            for i in range(n):
                x_t[i] = x[i] + alpha * dx[i]
            s_t = s + alpha * dsr
            _group_values(x_t, basis, n_quads, defl)
            if calib:
                st, n_out, uu_t, cs_f_t, kcs_t = _pass_calib(defl, group, k, u_free, cos_t, u_trial, sums_t)
                skip_out = 0
            else:
                # The cells that may touch the road at the trial point (see above); a NaN
                # movement compares false, and the cell is read.
                ds_abs = abs(s_t - s0) + SKIP_SAFETY_M
                for b in range(n_blk):
                    mv = 0.0
                    for p in range(b * per, b * per + per):
                        mv = max(mv, abs(defl[p] - defl0[p]))
                    blk_move[b] = mv + ds_abs
                n_act = 0
                skip_out = 0
                for cell in range(n_cells):
                    e0 = cell * per
                    if cell_slack[cell] > blk_move[group[e0] // per]:
                        for e in range(e0, e0 + per):
                            u_trial[e] = u0[e]
                        skip_out += cell_out[cell]
                    else:
                        cells[n_act] = cell
                        n_act += 1
                st, n_out, uu_t, cs_f_t, kcs_t = _pass(False, cells, n_act, per, defl, s_t, group, strip, k,
                                                       has_ring, r0, lat, er, zw, zf, rg, rd, qf, cap, u_trial,
                                                       hxy_t, sums_t, ws_f, ws_i, ws_g, cell_slack, cell_out)
            if st != OK:
                return st, n_out, s, u_cur, hxy
            counts[0] += n_el
            counts[1] += n_out + skip_out
            e_t = _energy(x_t, s_t, uu_t, ab, rhs, k, has_ring, rs, rf, re, rk, s_old, c_ring_dt, work)
            if e_t <= en + 1e-4 * alpha * slope:
                break
            alpha *= 0.5
            if alpha < ls_min:
                if size < rounding_step:
                    return OK, 0, s, u_cur, hxy  # the energy no longer resolves the step: converged
                return E_LINE_SEARCH, 0, s, u_cur, hxy
        x[:] = x_t
        s = s_t
        en = e_t
        u_cur, u_trial = u_trial, u_cur
        hxy, hxy_t = hxy_t, hxy
        sums, sums_t = sums_t, sums
        cs_f, kcs = cs_f_t, kcs_t
    n_act = 0
    for e in range(n_el):
        if u_cur[e] > 0.0:
            n_act += 1
    return E_NEWTON, n_act, s, u_cur, hxy


@_jit
def newton_flat(group, basis, k, ke, ce, n_nodes, u_free, cos_t, max_iter, step_tol, rounding_step, ls_min):
    """Static contact of a rigid-ring belt of ``n_nodes`` on a flat road (the ring
    law's calibration): ``u = u_free - cos_t w``; returns ``(status, detail, f)``."""
    n = 2 * n_nodes
    ab = np.empty((n, 4))
    rhs = np.empty(n)
    x = np.zeros(n)
    _belt_band(ke, ce, n_nodes, False, 1.0, x, ab, rhs)
    empty = np.zeros(1)
    counts = np.zeros(2, dtype=np.int64)
    st, detail, _, u, _ = _newton(True, group, basis, k, ab, rhs, x, False, empty, empty, empty, empty, 0.0, 0.0,
                                  group, 1, np.zeros((3, 1)), np.zeros((3, 1)), np.zeros(3), 0.0, empty, np.zeros(4),
                                  np.zeros(3, dtype=np.int64), np.zeros(1, dtype=np.float32), u_free, cos_t, max_iter, step_tol, rounding_step,
                                  ls_min, counts)
    f = np.empty(u.size)
    for e in range(u.size):
        f[e] = k * u[e] if u[e] > 0.0 else 0.0
    return st, detail, f


# ----------------------------------------------------------------------------- culling


@_jit
def _tip(t, ti, conservative, w_belt, theta_belt, h, q, s, c, zw, rot, r0, trig, out, o):
    """Tread point on the wheel plane at fractional node position ``t`` (unwrapped) into
    ``out[o:o + 3]``; returns a bound on how far the tread dips below the chord of a
    ``1 / q`` segment (see ``Tyre._cull``). ``ti``: the index of ``t`` in ``trig``
    (:func:`tip_trig`)."""
    n_seg = w_belt.size
    if conservative:
        w = 0.0
        dip = 0.0
    else:
        i = math.floor(t)
        xi = t - i
        ia, ib = i % n_seg, (i + 1) % n_seg
        w_a, w_b, th_a, th_b = w_belt[ia], w_belt[ib], theta_belt[ia], theta_belt[ib]
        t2 = xi * xi
        t3 = xi * xi * xi
        w = ((1 - 3 * t2 + 2 * t3) * w_a + (h * (xi - 2 * t2 + t3)) * th_a + (3 * t2 - 2 * t3) * w_b
             + (h * (t3 - t2)) * th_b)
        # The cubic's curvature is largest at a segment end; a chord of length l is within
        # curvature * l^2 / 8 of the curve.
        curv = max(abs(6 * (w_b - w_a) / h ** 2 - (4 * th_a + 2 * th_b) / h),
                   abs(6 * (w_a - w_b) / h ** 2 + (2 * th_a + 4 * th_b) / h))
        dip = curv * (h / q) ** 2 / 8.0
    sp, cp = trig[0, ti], trig[1, ti]  # sin, cos of t dphi (tip_trig)
    for kk in range(3):
        out[o + kk] = c[kk] + s * zw[kk] + (r0 - w) * (sp * rot[kk, 0] - cp * rot[kk, 2])
    return dip


@_jit
def _cull(conservative, c, rot, zw, ey, s_state, i_c, w_belt, theta_belt, cp, y_edges, zf, rg, rd,
          blocks1, tab1, size1, blocks2, tab2, size2, trig, iout, fout):
    """Elements that may touch the road: ``(group, strip, first, last)``, the group of an
    element numbered from the first node ``first`` of the belt window (the first live
    segment, unwrapped, less ``n_bend``), ``last`` the last live segment; the elements come
    in culling cells of ``per_strip // q`` (consecutive groups of one strip).

    Two levels of boxes bounded with the road's block maxima (as
    :meth:`RoadSurface.height_upper_bound`): whole-width segments over the
    lower half of the tyre, then the sub-segment x strip cells of the live
    segments. A cell is kept if the road may rise above its lowest tread
    point. Normally the tread is placed with the predicted belt deflection
    ``w_belt, theta_belt`` and the ring offset, lowered by ``CULL_MARGIN_M``
    (boxes widened alike); the caller redoes the step with
    ``conservative=True`` (undeformed tread, lowered by the margin for the
    small outward bulges of a bent belt) if the solved belt moved by more
    than the margin anywhere.

    The block maxima of each level are those of a block size, the level's
    base box doubled until it holds every box; if the size given
    (``size1``, ``size2``) is not that one, empty arrays are returned with
    status NEED_BLOCKS, the level (1, 2) in ``iout[I_DETAIL]`` and the size
    in ``fout[F_NEED]``.
    """
    n_seg = w_belt.size
    r0, h, tread_width, sagitta, sub_sagitta, margin, seg_box, cell_box = (
        cp[0], cp[1], cp[3], cp[4], cp[5], cp[6], cp[7], cp[8])
    q = int(cp[9])
    per_strip = int(cp[10])
    nx, ny = rd[0], rd[1]
    x0, y0, inv_dx, inv_dy = rg[0], rg[1], rg[2], rg[3]
    s = min(s_state, 0.0) if conservative else s_state
    empty = np.zeros(0, dtype=np.int64)
    n_bend = int(cp[11])
    # Level 1: whole segments of the lower half, full tread width.
    n_ints = 2 * (n_seg // 4)
    first = i_c - n_seg // 4
    tips = np.empty((n_ints + 1, 3))
    dips = np.empty(n_ints + 1)
    for p in range(n_ints + 1):
        dips[p] = _tip(float(first + p), (first + p + n_seg) * q, conservative, w_belt, theta_belt, h, q, s, c, zw,
                       rot, r0, trig, tips[p], 0)
    half = np.empty(3)
    for kk in range(3):
        half[kk] = 0.5 * tread_width * ey[kk]
    lo = np.empty((n_ints, 3))
    hi = np.empty((n_ints, 3))
    largest = 0.0
    for b in range(n_ints):
        pad = sagitta + margin + q * q * max(dips[b], dips[b + 1])
        for kk in range(3):
            p00 = tips[b, kk] + half[kk]
            p10 = tips[b + 1, kk] + half[kk]
            p01 = tips[b, kk] - half[kk]
            p11 = tips[b + 1, kk] - half[kk]
            lo[b, kk] = min(min(p00, p10), min(p01, p11)) - pad
            hi[b, kk] = max(max(p00, p10), max(p01, p11)) + pad
        largest = max(largest, hi[b, 0] - lo[b, 0], hi[b, 1] - lo[b, 1])
    size = _block_size(seg_box, largest)
    if size != size1:
        iout[I_STATUS] = NEED_BLOCKS
        iout[I_DETAIL] = 1
        fout[F_NEED] = size
        return empty, empty, 0, 0
    live = np.empty(n_ints, dtype=np.int64)
    n_live = 0
    for b in range(n_ints):
        bound = _upper_bound(blocks1, tab1, nx, ny, x0, y0, inv_dx, inv_dy, lo[b, 0], hi[b, 0], lo[b, 1],
                             hi[b, 1])
        if bound > lo[b, 2]:
            live[n_live] = first + b
            n_live += 1
    if n_live == 0:
        return empty, empty, 0, 0
    # Level 2: q sub-segments x strips of the live segments. A cell's corners are its two
    # tread points plus the offsets y e_y of its two strip edges, so the smallest (largest)
    # corner coordinate is the smaller (larger) tread point's plus the smaller (larger)
    # offset's: exactly, as rounding is monotonic. Rows of cells first (tread points and
    # pad), then the cells' boxes strip by strip, once for the block size and once for
    # their bounds.
    n_strips = y_edges.size - 1
    off_lo = np.empty((n_strips, 3))
    off_hi = np.empty((n_strips, 3))
    for ed in range(n_strips):
        for kk in range(3):
            o0 = y_edges[ed] * ey[kk]
            o1 = y_edges[ed + 1] * ey[kk]
            off_lo[ed, kk] = min(o0, o1)
            off_hi[ed, kk] = max(o0, o1)
    n_rows = n_live * q
    t_lo = np.empty((n_rows, 3))
    t_hi = np.empty((n_rows, 3))
    pads = np.empty(n_rows)
    tips2 = np.empty((q + 1, 3))
    dips2 = np.empty(q + 1)
    for a in range(n_live):
        for j in range(q + 1):
            dips2[j] = _tip(live[a] + j / q, (live[a] + n_seg) * q + j, conservative, w_belt, theta_belt, h, q, s,
                            c, zw, rot, r0, trig, tips2[j], 0)
        for j in range(q):
            rw = a * q + j
            pads[rw] = sub_sagitta + margin + max(dips2[j], dips2[j + 1])
            for kk in range(3):
                t_lo[rw, kk] = min(tips2[j, kk], tips2[j + 1, kk])
                t_hi[rw, kk] = max(tips2[j, kk], tips2[j + 1, kk])
    largest = 0.0
    for rw in range(n_rows):
        pad = pads[rw]
        tlx, tly, thx, thy = t_lo[rw, 0], t_lo[rw, 1], t_hi[rw, 0], t_hi[rw, 1]
        for ed in range(n_strips):
            wx = (thx + off_hi[ed, 0]) + pad - ((tlx + off_lo[ed, 0]) - pad)
            wy = (thy + off_hi[ed, 1]) + pad - ((tly + off_lo[ed, 1]) - pad)
            largest = max(largest, wx, wy)
    size = _block_size(cell_box, largest)
    if size != size2:
        iout[I_STATUS] = NEED_BLOCKS
        iout[I_DETAIL] = 2
        fout[F_NEED] = size
        return empty, empty, 0, 0
    per = per_strip // q
    n_max = n_rows * n_strips * per
    group = np.empty(n_max, dtype=np.int64)
    strip = np.empty(n_max, dtype=np.int64)
    o = 0
    first = 0
    seg_last = 0
    for rw in range(n_rows):
        pad = pads[rw]
        tlx, tly, tlz, thx, thy = t_lo[rw, 0], t_lo[rw, 1], t_lo[rw, 2], t_hi[rw, 0], t_hi[rw, 1]
        seg = live[rw // q]
        sub0 = (rw % q) * per
        for ed in range(n_strips):
            bound = _upper_bound(blocks2, tab2, nx, ny, x0, y0, inv_dx, inv_dy, (tlx + off_lo[ed, 0]) - pad,
                                 (thx + off_hi[ed, 0]) + pad, (tly + off_lo[ed, 1]) - pad,
                                 (thy + off_hi[ed, 1]) + pad)
            if bound > (tlz + off_lo[ed, 2]) - pad:
                if o == 0:  # (the segments come in increasing order)
                    first = seg - n_bend
                g0 = (seg - first) * per_strip + sub0
                for p in range(per):
                    group[o] = g0 + p
                    strip[o] = ed
                    o += 1
                seg_last = seg
    return group[:o], strip[:o], first, seg_last


# ----------------------------------------------------------------------------- step


@_jit
def _cross3(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@_jit
def _mu_at(mu_kind, mu_a, mu_b, mu_given, ic, rd, rg, x, y):
    """Friction at ``(x, y)`` as :meth:`RoadSurface.mu` (not uniform: the caller has that)."""
    if mu_kind == MU_GRID:
        nx, ny = rd[0], rd[1]
        fx = min(max((x - rg[0]) * rg[2], 0.0), nx - 1)
        fy = min(max((y - rg[1]) * rg[3], 0.0), ny - 1)
        ix = min(int(fx), nx - 2)
        iy = min(int(fy), ny - 2)
        tx = fx - ix
        ty = fy - iy
        k = ix * ny + iy
        a = mu_a[k] + (mu_a[k + ny] - mu_a[k]) * tx
        b = mu_a[k + 1] + (mu_a[k + ny + 1] - mu_a[k + 1]) * tx
        return a + (b - a) * ty
    if mu_kind == MU_SECTIONS:
        j = np.searchsorted(mu_a, x, side="right") - 1
        return mu_b[min(max(j, 0), mu_b.size - 1)]
    return mu_given[ic]


CHUNK = 128
"""Elements per block of the split loops of :func:`_pass` and :func:`_brush` (their work
arrays of one block stay in the first-level cache)."""


@_jit
def _brush(has_dt, dt, n_c, ic, u, hxy, group, strip, row_g, defl, dbel, er, lat, s_new, zw, d, live_rows,
           live_strips, c, v, omega, spin, ey, xw, r0, r_e, k_normal, k_shear, mu_kind, mu_value, mu_a, mu_b,
           mu_given, rd, rg, new_rows, new_strips, acc):
    """Contact forces and brush of the ``n_c`` elements in contact ``ic`` (in element
    order); updates the bristles ``d`` (strip, row) and returns the number sliding;
    ``acc``: force, torque about ``c``, normal-force-weighted point sums, the normal force
    sum and the extent along ``x_w`` (min, max).

    Element by element the arithmetic of one fused loop, and the sums in the order of
    the elements, but split into simple loops over blocks of ``CHUNK`` contacts (gather,
    the element formulas, the sums and the scatter of the bristles), which the compiler
    vectorises.
    """
    # The new deflections go to d_new first: the old live ones are forgotten (only they hold
    # any) once all old ones of the elements in contact are read.
    d_new = np.empty((3, n_c))
    w = np.empty((40, CHUNK))
    ua, hxa, hya, rad, erx, ery, erz = w[0], w[1], w[2], w[3], w[4], w[5], w[6]
    bxa, bya, bza, d0a, d1a, d2a, dba = w[7], w[8], w[9], w[10], w[11], w[12], w[13]
    sna, fna, una, n0a, n1a, n2a = w[14], w[15], w[16], w[17], w[18], w[19]
    qxa, qya, qza, t0a, t1a, t2a = w[20], w[21], w[22], w[23], w[24], w[25]
    vb0, vb1, vb2, lim, f0a, f1a, f2a = w[26], w[27], w[28], w[29], w[30], w[31], w[32]
    m0a, m1a, m2a, ala, cxa, cya, cza = w[33], w[34], w[35], w[36], w[37], w[38], w[39]
    sz0, sz1, sz2 = s_new * zw[0], s_new * zw[1], s_new * zw[2]
    c0, c1, c2 = c[0], c[1], c[2]
    ey0, ey1, ey2 = ey[0], ey[1], ey[2]
    oo0 = omega[0] - spin * ey0
    oo1 = omega[1] - spin * ey1
    oo2 = omega[2] - spin * ey2
    belt_speed = spin * r_e
    v0_, v1_, v2_ = v[0], v[1], v[2]
    xw0, xw1, xw2 = xw[0], xw[1], xw[2]
    fs0 = fs1 = fs2 = 0.0
    ts0 = ts1 = ts2 = 0.0
    cs0 = cs1 = cs2 = 0.0
    fn_sum = 0.0
    a_min = np.inf
    a_max = -np.inf
    n_sliding = 0
    inv_ks = 1.0 / k_shear
    for j0 in range(0, n_c, CHUNK):
        nb = min(CHUNK, n_c - j0)
        for i in range(nb):
            j = j0 + i
            e = ic[j]
            g = group[e]
            sp = strip[e]
            ua[i] = u[e]
            hxa[i] = hxy[0, e]
            hya[i] = hxy[1, e]
            r = row_g[g]  # (the element's row of the whole belt)
            new_rows[j] = r
            new_strips[j] = sp
            rd_ = r0 - defl[g]
            rad[i] = rd_
            ex, ey_, ez = er[0, g], er[1, g], er[2, g]
            erx[i] = ex
            ery[i] = ey_
            erz[i] = ez
            bxa[i] = lat[0, sp] + sz0 + rd_ * ex
            bya[i] = lat[1, sp] + sz1 + rd_ * ey_
            bza[i] = lat[2, sp] + sz2 + rd_ * ez
            d0a[i] = d[sp, r, 0]
            d1a[i] = d[sp, r, 1]
            d2a[i] = d[sp, r, 2]
            if has_dt:
                dba[i] = dbel[g]
        # The road pushes along its normal; a tread spring compressed by u over a face
        # inclined by alpha gets k u / cos(alpha) from it (the energy k u^2 / 2 gives
        # exactly that force).
        for i in range(nb):
            sna[i] = math.sqrt(1.0 + hxa[i] ** 2 + hya[i] ** 2)
        for i in range(nb):
            fna[i] = (k_normal * ua[i]) * sna[i]
            inv = 1.0 / sna[i]
            n2a[i] = inv  # the road's normal (-h_x, -h_y, 1) / sna
            n0a[i] = -hxa[i] * inv
            n1a[i] = -hya[i] * inv
            una[i] = ua[i] * inv  # distance of the base below the road's tangent plane
        for i in range(nb):
            qxa[i] = bxa[i] + una[i] * n0a[i]
            qya[i] = bya[i] + una[i] * n1a[i]
            qza[i] = bza[i] + una[i] * n2a[i]
        # Bristle deflection from the slip velocity of the element base.
        for i in range(nb):
            dn = d0a[i] * n0a[i] + d1a[i] * n1a[i] + d2a[i] * n2a[i]
            d0a[i] = d0a[i] - dn * n0a[i]
            d1a[i] = d1a[i] - dn * n1a[i]
            d2a[i] = d2a[i] - dn * n2a[i]
        if has_dt:
            # Inextensible belt: its material moves along the deformed belt's tangent at
            # omega_spin * r_e (backwards at the bottom for forward rolling).
            for i in range(nb):
                cxa[i] = ey1 * erz[i] - ey2 * ery[i]
                cya[i] = ey2 * erx[i] - ey0 * erz[i]
                cza[i] = ey0 * ery[i] - ey1 * erx[i]
            for i in range(nb):
                dw_dphi = dba[i] * r0
                t0a[i] = dw_dphi * erx[i] + rad[i] * cxa[i]
                t1a[i] = dw_dphi * ery[i] + rad[i] * cya[i]
                t2a[i] = dw_dphi * erz[i] + rad[i] * cza[i]
            for i in range(nb):
                t0, t1, t2 = t0a[i], t1a[i], t2a[i]
                itn = 1.0 / math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
                t0a[i] = t0 * itn
                t1a[i] = t1 * itn
                t2a[i] = t2 * itn
            for i in range(nb):
                rx, ry, rz = bxa[i] - c0, bya[i] - c1, bza[i] - c2
                vb0[i] = v0_ + (oo1 * rz - oo2 * ry) + belt_speed * t0a[i]
                vb1[i] = v1_ + (oo2 * rx - oo0 * rz) + belt_speed * t1a[i]
                vb2[i] = v2_ + (oo0 * ry - oo1 * rx) + belt_speed * t2a[i]
            for i in range(nb):
                n0, n1, n2 = n0a[i], n1a[i], n2a[i]
                vn = vb0[i] * n0 + vb1[i] * n1 + vb2[i] * n2
                d0a[i] = d0a[i] - (vb0[i] - vn * n0) * dt
                d1a[i] = d1a[i] - (vb1[i] - vn * n1) * dt
                d2a[i] = d2a[i] - (vb2[i] - vn * n2) * dt
        if mu_kind == MU_UNIFORM:  # (a call per element with array arguments is slow)
            for i in range(nb):
                lim[i] = mu_value * fna[i] * inv_ks  # (as the other friction kinds, below)
        else:
            for i in range(nb):
                lim[i] = _mu_at(mu_kind, mu_a, mu_b, mu_given, j0 + i, rd, rg, qxa[i], qya[i]) * fna[i] * inv_ks
        for i in range(nb):
            d0, d1, d2 = d0a[i], d1a[i], d2a[i]
            mag = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            limit = lim[i]
            slide = mag > limit
            n_sliding += slide
            if slide:  # Coulomb: the tip slides, the deflection is scaled back
                scale = limit / mag
                d0a[i] = d0 * scale
                d1a[i] = d1 * scale
                d2a[i] = d2 * scale
        for i in range(nb):
            f0a[i] = fna[i] * n0a[i] + k_shear * d0a[i]
            f1a[i] = fna[i] * n1a[i] + k_shear * d1a[i]
            f2a[i] = fna[i] * n2a[i] + k_shear * d2a[i]
        for i in range(nb):
            rx, ry, rz = qxa[i] - c0, qya[i] - c1, qza[i] - c2
            m0a[i] = ry * f2a[i] - rz * f1a[i]
            m1a[i] = rz * f0a[i] - rx * f2a[i]
            m2a[i] = rx * f1a[i] - ry * f0a[i]
            ala[i] = rx * xw0 + ry * xw1 + rz * xw2
        for i in range(nb):
            d_new[0, j0 + i] = d0a[i]
            d_new[1, j0 + i] = d1a[i]
            d_new[2, j0 + i] = d2a[i]
        for i in range(nb):
            fs0 += f0a[i]
            fs1 += f1a[i]
            fs2 += f2a[i]
            ts0 += m0a[i]
            ts1 += m1a[i]
            ts2 += m2a[i]
            fnj = fna[i]
            cs0 += fnj * qxa[i]
            cs1 += fnj * qya[i]
            cs2 += fnj * qza[i]
            fn_sum += fnj
            a_min = min(a_min, ala[i])
            a_max = max(a_max, ala[i])
    for j in range(live_rows.size):
        r, sp = live_rows[j], live_strips[j]
        d[sp, r, 0] = 0.0
        d[sp, r, 1] = 0.0
        d[sp, r, 2] = 0.0
    for j in range(n_c):
        sp, r = new_strips[j], new_rows[j]
        d[sp, r, 0] = d_new[0, j]
        d[sp, r, 1] = d_new[1, j]
        d[sp, r, 2] = d_new[2, j]
    acc[0], acc[1], acc[2] = fs0, fs1, fs2
    acc[3], acc[4], acc[5] = ts0, ts1, ts2
    acc[6], acc[7], acc[8] = cs0, cs1, cs2
    acc[9], acc[10], acc[11] = fn_sum, a_min, a_max
    return n_sliding


@_jit
def step(has_dt, dt, conservative, c, rot, v, omega, n_road, state_w, state_theta, s_state, phi_old, has_old,
         d, live_rows, live_strips, cp, y_strip, y_edges, sin_row, cos_row, basis, dbasis, ke, ce, zf, rg, rd, qf,
         rs, rf, re, rk, blocks1, tab1, size1, blocks2, tab2, size2, tip_trig, mu_kind, mu_value, mu_a, mu_b,
         mu_given, iout, fout, axes):
    """One ``Tyre._evaluate``: wheel frame, culling, normal contact, brush forces.

    ``cp`` holds the scalar parameters (``Tyre._cp``, built in ``Tyre.__init__``). Writes
    the status and counts to ``iout``, scalars to ``fout``, the WFT and road
    axes to ``axes[0]``, ``axes[1]``; updates the bristles ``d`` in place when
    the step completes (status OK or NO_TOUCH). Returns
    ``(w, theta, live_rows, live_strips, contact points (2, n))``: the belt
    after the step (predicted, for NO_CULL), the new live bristles and, for
    NEED_MU, the contact points at which friction is wanted. ``d`` is stored
    strip by strip, ``(strip, row, 3)`` (``Tyre._d``); ``qf`` is the road's
    :func:`skip_field`, ``tab1``, ``tab2`` the block tables of the culling's
    block maxima (:func:`block_table`), ``tip_trig`` :func:`tip_trig`. Status
    ``E_INPUT`` if a wheel input is not finite (the caller reports which).
    """
    n_seg = state_w.size
    r0, ds_seg, dphi = cp[0], cp[1], cp[2]
    n_bend = int(cp[11])
    m = int(cp[10])
    k_normal, k_shear, c_ring = cp[12], cp[13], cp[14]
    f_rr, r_e, rr_fade, pitch = cp[15], cp[16], cp[17], cp[18]
    rot_tol, max_defl = cp[19], cp[20]
    max_iter = int(cp[21])
    step_tol, rounding_step, ls_min = cp[22], cp[23], cp[24]
    nx, ny = rd[0], rd[1]
    x0, y0, inv_dx, inv_dy = rg[0], rg[1], rg[2], rg[3]
    e0i = np.zeros(0, dtype=np.int64)
    e0f = np.zeros(0)
    nothing = np.zeros((2, 0))
    for i in range(N_IOUT):
        iout[i] = 0
    fout[:] = 0.0
    finite = True
    for i in range(3):
        finite &= math.isfinite(c[i]) and math.isfinite(v[i]) and math.isfinite(omega[i])
        for j in range(3):
            finite &= math.isfinite(rot[i, j])
    if not finite:
        iout[I_STATUS] = E_INPUT
        return e0f, e0f, e0i, e0i, nothing

    # Wheel frame: spin axis, road plane, wheel-force-transducer axes.
    err = 0.0
    for i in range(3):
        for j in range(3):
            acc = rot[0, i] * rot[0, j] + rot[1, i] * rot[1, j] + rot[2, i] * rot[2, j]
            err = max(err, abs(acc - (1.0 if i == j else 0.0)))
    det = (rot[0, 0] * (rot[1, 1] * rot[2, 2] - rot[1, 2] * rot[2, 1])
           - rot[0, 1] * (rot[1, 0] * rot[2, 2] - rot[1, 2] * rot[2, 0])
           + rot[0, 2] * (rot[1, 0] * rot[2, 1] - rot[1, 1] * rot[2, 0]))
    if err > rot_tol or det <= 0:
        iout[I_STATUS] = E_ROTATION
        return e0f, e0f, e0i, e0i, nothing
    ey = np.empty(3)
    for kk in range(3):
        ey[kk] = rot[kk, 1]
    xw = np.empty(3)
    xw[0], xw[1], xw[2] = _cross3(ey[0], ey[1], ey[2], n_road[0], n_road[1], n_road[2])
    nrm = math.sqrt(xw[0] * xw[0] + xw[1] * xw[1] + xw[2] * xw[2])
    if nrm < 1e-6:
        iout[I_STATUS] = E_FLAT
        return e0f, e0f, e0i, e0i, nothing
    for kk in range(3):
        xw[kk] = xw[kk] / nrm
    zw = np.empty(3)
    zw[0], zw[1], zw[2] = _cross3(xw[0], xw[1], xw[2], ey[0], ey[1], ey[2])
    yr0, yr1, yr2 = _cross3(n_road[0], n_road[1], n_road[2], xw[0], xw[1], xw[2])
    for kk in range(3):
        axes[0, kk, 0] = xw[kk]
        axes[0, kk, 1] = ey[kk]
        axes[0, kk, 2] = zw[kk]
        axes[1, kk, 0] = xw[kk]
        axes[1, kk, 2] = n_road[kk]
    axes[1, 0, 1], axes[1, 1, 1], axes[1, 2, 1] = yr0, yr1, yr2
    spin = omega[0] * ey[0] + omega[1] * ey[1] + omega[2] * ey[2]
    fout[F_SPIN] = spin

    # Sanity of the pose: the undeformed overlap at the wheel plane's lowest point.
    p0 = c[0] - r0 * zw[0]
    p1 = c[1] - r0 * zw[1]
    if not (math.isfinite(p0) and math.isfinite(p1)):
        iout[I_STATUS] = E_NONFINITE
        return e0f, e0f, e0i, e0i, nothing
    h_probe, _, _, o = _lookup(zf, nx, ny, x0, y0, inv_dx, inv_dy, p0, p1)
    if o and rd[2]:
        iout[I_STATUS] = E_OUT_OF_GRID
        iout[I_DETAIL] = 1
        return e0f, e0f, e0i, e0i, nothing
    counts = np.zeros(2, dtype=np.int64)
    counts[0] = 1
    counts[1] = o
    iout[I_QUERIES] = 1
    iout[I_OUT] = o
    num = (c[0] - p0) * n_road[0] + (c[1] - p1) * n_road[1] + (c[2] - h_probe) * n_road[2]
    overlap = r0 - num / (zw[0] * n_road[0] + zw[1] * n_road[1] + zw[2] * n_road[2])
    fout[F_OVERLAP] = overlap
    if overlap > max_defl * r0:
        iout[I_STATUS] = E_OVERLAP
        return e0f, e0f, e0i, e0i, nothing

    db0 = -(rot[0, 0] * zw[0] + rot[1, 0] * zw[1] + rot[2, 0] * zw[2])
    db2 = -(rot[0, 2] * zw[0] + rot[1, 2] * zw[1] + rot[2, 2] * zw[2])
    phi_foot = math.atan2(db0, -db2)
    fout[F_PHI] = phi_foot
    i_c = int(np.rint(phi_foot / dphi))

    # The deflection pattern stays under the wheel while the belt material turns through
    # it: the previous field carried along by the rotation since then predicts this one.
    w_pred = np.empty(n_seg)
    theta_pred = np.empty(n_seg)
    if has_old:
        turn = (phi_foot - phi_old + math.pi) % (2.0 * math.pi) - math.pi
        for j in range(n_seg):
            t = j - turn / dphi
            i = math.floor(t)
            xi = t - i
            a, b = i % n_seg, (i + 1) % n_seg
            t2, t3 = xi * xi, xi * xi * xi
            h = ds_seg
            w_pred[j] = ((1 - 3 * t2 + 2 * t3) * state_w[a] + (h * (xi - 2 * t2 + t3)) * state_theta[a]
                         + (3 * t2 - 2 * t3) * state_w[b] + (h * (t3 - t2)) * state_theta[b])
            theta_pred[j] = ((6 * t2 - 6 * xi) / h * state_w[a] + (1 - 4 * xi + 3 * t2) * state_theta[a]
                             + (6 * xi - 6 * t2) / h * state_w[b] + (3 * t2 - 2 * xi) * state_theta[b])
    else:
        w_pred[:] = state_w
        theta_pred[:] = state_theta

    group, strip, first, g_max = _cull(conservative, c, rot, zw, ey, s_state, i_c, w_pred, theta_pred, cp, y_edges,
                                       zf, rg, rd, blocks1, tab1, size1, blocks2, tab2, size2, tip_trig, iout, fout)
    if iout[I_STATUS] == NEED_BLOCKS:
        return w_pred, theta_pred, e0i, e0i, nothing
    n_eval = group.size
    iout[I_EVAL] = n_eval
    if n_eval == 0:
        iout[I_STATUS] = NO_CULL
        return w_pred, theta_pred, e0i, e0i, nothing

    # The belt window around the elements of the live cells.
    n_nodes = g_max + 2 + n_bend - first
    iout[I_NODES] = n_nodes
    if n_nodes > n_seg:
        iout[I_STATUS] = E_WINDOW
        iout[I_DETAIL] = n_nodes
        return w_pred, theta_pred, e0i, e0i, nothing
    n = 2 * n_nodes
    x_old = np.empty(n)
    x_win = np.empty(n)
    for j in range(n_nodes):
        gnode = (first + j) % n_seg
        x_old[2 * j] = state_w[gnode]
        x_old[2 * j + 1] = state_theta[gnode]
        x_win[2 * j] = w_pred[gnode]
        x_win[2 * j + 1] = theta_pred[gnode]
    # Element geometry: the radial direction e_r of each (segment, sub-position) group
    # (its row of elements around the belt) and the lateral offset of each strip.
    n_strips = y_strip.size
    lat = np.empty((3, n_strips))
    for j in range(n_strips):
        for kk in range(3):
            lat[kk, j] = c[kk] + y_strip[j] * ey[kk]
    n_groups = (n_nodes - 1) * m
    row_g = np.empty(n_groups, dtype=np.int64)
    er = np.empty((3, n_groups))
    for a in range(n_nodes - 1):
        seg = (first + a) % n_seg
        for kk in range(m):
            g = a * m + kk
            r = seg * m + kk
            row_g[g] = r
            sin_p, cos_p = sin_row[r], cos_row[r]
            er[0, g] = sin_p * rot[0, 0] - cos_p * rot[0, 2]
            er[1, g] = sin_p * rot[1, 0] - cos_p * rot[1, 2]
            er[2, g] = sin_p * rot[2, 0] - cos_p * rot[2, 2]
    ab = np.empty((n, 4))
    rhs = np.empty(n)
    _belt_band(ke, ce, n_nodes, has_dt, dt, x_old, ab, rhs)
    c_r_dt = c_ring / dt if has_dt else 0.0
    st, detail, s_new, u, hxy = _newton(False, group, basis, k_normal, ab, rhs, x_win, True, rs, rf, re, rk,
                                        s_state, c_r_dt, strip, m // int(cp[9]), lat, er, zw, r0, zf, rg, rd, qf, e0f, e0f,
                                        max_iter,
                                        step_tol, rounding_step, ls_min, counts)
    iout[I_QUERIES] = counts[0]
    iout[I_OUT] = counts[1]
    if st != OK:
        iout[I_STATUS] = st
        iout[I_DETAIL] = detail
        return w_pred, theta_pred, e0i, e0i, nothing
    fout[F_S] = s_new
    w_new = np.zeros(n_seg)  # the solved window; relaxed elsewhere
    theta_new = np.zeros(n_seg)
    for j in range(n_nodes):
        gnode = (first + j) % n_seg
        w_new[gnode] = x_win[2 * j]
        theta_new[gnode] = x_win[2 * j + 1]
    # Could the tread have moved by the culling margin or more from where the culling
    # placed it? Inside a segment the Hermite deflection moves by at most the nodal
    # deflection change plus a quarter segment times the slope change.
    dw_max = 0.0
    dth_max = 0.0
    for j in range(n_seg):
        dw_max = max(dw_max, abs(w_new[j] - w_pred[j]))
        dth_max = max(dth_max, abs(theta_new[j] - theta_pred[j]))
    moved = dw_max + 0.25 * ds_seg * dth_max
    fout[F_DW] = moved
    if not conservative and moved + abs(s_new - s_state) >= cp[6]:
        iout[I_STATUS] = MOVED
        return w_pred, theta_pred, e0i, e0i, nothing

    # Elements in contact (f = k u > 0 at the solution), in element order; their bases are
    # recomputed as the solution's road sample had them (the same arithmetic on the same
    # belt state), with the road's slopes there (_brush).
    ic = np.empty(n_eval, dtype=np.int64)
    n_c = 0
    for e in range(n_eval):  # (branch-free: the contact edge is irregular)
        ic[n_c] = e
        n_c += (u[e] > 0.0) & (k_normal * u[e] > 0.0)
    iout[I_CONTACT] = n_c
    n_grp = (n_nodes - 1) * m
    defl = np.empty(n_grp)
    _group_values(x_win, basis, n_nodes - 1, defl)
    sz0, sz1 = s_new * zw[0], s_new * zw[1]
    if mu_kind == MU_CALLABLE and n_c > 0:  # friction wanted at the contact points first
        q_c = np.empty((2, n_c))
        for j in range(n_c):
            e = ic[j]
            g = group[e]
            sp = strip[e]
            rad = r0 - defl[g]
            bx = lat[0, sp] + sz0 + rad * er[0, g]
            by = lat[1, sp] + sz1 + rad * er[1, g]
            hx, hy = hxy[0, e], hxy[1, e]
            slope_norm = math.sqrt(1.0 + hx ** 2 + hy ** 2)
            un = u[e] / slope_norm
            q_c[0, j] = bx + un * (-hx / slope_norm)
            q_c[1, j] = by + un * (-hy / slope_norm)
        iout[I_STATUS] = NEED_MU
        return w_new, theta_new, e0i, e0i, q_c

    # Brush: bristle deflection from the slip velocity of the element base.
    dbel = np.empty(n_nodes * m) if has_dt else np.empty(0)
    if has_dt:
        _group_values(x_win, dbasis, n_nodes - 1, dbel)
    new_rows = np.empty(n_c, dtype=np.int64)
    new_strips = np.empty(n_c, dtype=np.int64)
    acc = np.empty(12)
    n_sliding = _brush(has_dt, dt, n_c, ic, u, hxy, group, strip, row_g, defl, dbel, er, lat, s_new, zw, d,
                       live_rows, live_strips, c, v, omega, spin, ey, xw, r0, r_e, k_normal, k_shear, mu_kind,
                       mu_value, mu_a, mu_b, mu_given, rd, rg, new_rows, new_strips, acc)
    fs0, fs1, fs2, ts0, ts1, ts2 = acc[0], acc[1], acc[2], acc[3], acc[4], acc[5]
    cs0, cs1, cs2, fn_sum, a_min, a_max = acc[6], acc[7], acc[8], acc[9], acc[10], acc[11]
    force = np.array([fs0, fs1, fs2])
    torque = np.array([ts0, ts1, ts2])
    cent = np.array([cs0, cs1, cs2])
    if n_c == 0:
        iout[I_STATUS] = NO_TOUCH
        return w_new, theta_new, new_rows, new_strips, nothing
    for kk in range(3):
        cent[kk] = cent[kk] / fn_sum
    loaded = (c[0] - cent[0]) * zw[0] + (c[1] - cent[1]) * zw[1] + (c[2] - cent[2]) * zw[2]
    fz = force[0] * zw[0] + force[1] * zw[1] + force[2] * zw[2]
    m_rr = -f_rr * max(fz, 0.0) * loaded * math.tanh(spin * r_e / rr_fade)
    for kk in range(3):
        torque[kk] = torque[kk] + m_rr * ey[kk]
    fout[F_FX] = force[0] * xw[0] + force[1] * xw[1] + force[2] * xw[2]
    fout[F_FY] = force[0] * ey[0] + force[1] * ey[1] + force[2] * ey[2]
    fout[F_FZ] = fz
    fout[F_MX] = torque[0] * xw[0] + torque[1] * xw[1] + torque[2] * xw[2]
    fout[F_MY] = torque[0] * ey[0] + torque[1] * ey[1] + torque[2] * ey[2]
    fout[F_MZ] = torque[0] * zw[0] + torque[1] * zw[1] + torque[2] * zw[2]
    fout[F_LOADED] = loaded
    fout[F_LENGTH] = a_max - a_min + pitch
    w_abs = 0.0
    for i in range(0, n, 2):
        w_abs = max(w_abs, abs(x_win[i]))
    fout[F_MAXW] = w_abs
    for kk in range(3):
        fout[F_FORCE + kk] = force[kk]
        fout[F_TORQUE + kk] = torque[kk]
        fout[F_FROAD + kk] = axes[1, 0, kk] * force[0] + axes[1, 1, kk] * force[1] + axes[1, 2, kk] * force[2]
        fout[F_POINT + kk] = cent[kk]
    iout[I_SLIDING] = n_sliding
    iout[I_STATUS] = OK
    return w_new, theta_new, new_rows, new_strips, nothing
