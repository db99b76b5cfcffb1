"""The contact share of a tread-block face tilted on the force table, from the block's imprints.

The imprints (paint prints of the block pressed ``d`` onto paper on the
rubber rig's fixture) give the aligned face's contact fraction ``F(d) =
A(d) / (L W)`` at a few displacements. A crowned face touches first at its
centre and the print grows towards the edges, so this module describes the
face by the gap ``G(rho)`` behind its first touch of the point whose *area
rank* is ``rho`` (the share of the face inside the centred rectangle, of the
face's aspect, through the point): contact at ``d`` covers the ranks with
``G(rho) < d``, so ``G`` is the inverse of ``F``. Between and beyond the
imprints the uncovered share ``1 - F`` is taken to fall geometrically with
the displacement (``log(1 - F)`` piecewise linear through ``(0, 0)`` and the
imprints, the last segment extrapolated): the law of a face whose crown
grows logarithmically towards the edges, and an interpolation that never
leaves ``[0, 1)``.

A block tilted about its width axis by an edge drop ``e`` (its trailing edge
``e`` further from the surface than its leading edge) has the gap
``G(rho) - e s / 2`` with ``s = 2 u / L`` the normalised position along the
drag. The CNC holds the face ``d`` below its first touch ``m = min_s (G(s^2)
- e s / 2)`` (on the centre line, where a row's rank is least), so the
contact is where that gap lies less than ``d`` above ``m``. A point ``(s,
t)`` of rank ``max(s^2, t^2)`` touches when ``s^2 < F(g)`` and ``t^2 <
F(g)`` with ``g = d + m + e s / 2``, so the share of the face in contact is
the 1-D integral (:meth:`TiltedFace.fraction`)::

    fraction = 1/2 int_{-1}^{1} [s^2 < F(g(s))] sqrt(F(g(s))) ds

exactly ``F(d)`` without a tilt. In the normalised coordinates the block's
length and width drop out: the aspect enters only through the rectangles,
which the ranks already carry. The fraction depends on ``|e|`` only (the
face is symmetric).

The load follows from the same law: with the face's columns pressed in
proportion to their interference (Winkler), ``F_N(d) = k int_0^d A(s) ds``,
so the measured loads at several displacements tell the tilt on their own
(:meth:`TiltedFace.load_ratio`): the stiffness ``k`` drops out of their ratios.

What this leaves out: the surface's own form under the block (the prints
are on paper; the estimate's pressure makes the same assumption) and the
shape of the real crown beyond "rectangles growing from the centre".
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["TiltedFace"]

#: A fraction this close to 1 is treated as full contact (log(1 - F) stays finite).
_FULL = 1.0 - 1e-9
#: Imprint areas up to this much above the face (paint spreading past the edge, pixel error) count as
#: full contact; more is no print of this face.
_AREA_SLACK = 0.02


class TiltedFace:
    """Contact fraction of a crowned face at a displacement and an edge drop.

    Parameters
    ----------
    displacements_m : array_like
        Displacements of the imprints, m (positive, distinct).
    fractions : array_like
        Their contact area over the face area ``L W`` (in ``(0, 1]``,
        growing with the displacement).
    n_grid : int
        Points of the integral along the drag (the midpoint rule over an
        integrand with one or two steps: the fraction to about ``2 / n_grid``;
        20001 by default).

    Raises
    ------
    ValueError
        Naming the field: no imprint, a non-positive displacement, a
        fraction outside ``(0, 1]`` or one that does not grow with the
        displacement.
    """

    def __init__(self, displacements_m, fractions, n_grid: int = 20001):
        d = np.asarray(displacements_m, dtype=np.float64).ravel()
        f = np.asarray(fractions, dtype=np.float64).ravel()
        if d.size == 0 or d.size != f.size:
            raise ValueError("a tilted face needs one contact fraction per imprint displacement (at least one)")
        if not np.all(np.isfinite(d)) or np.any(d <= 0):
            raise ValueError(f"imprint displacements must be positive, got {d.tolist()}")
        if not np.all(np.isfinite(f)) or np.any(f <= 0) or np.any(f > 1 + _AREA_SLACK):
            raise ValueError(f"imprint contact fractions (area over the face's L W) must lie in (0, 1], got "
                             f"{f.tolist()}")
        order = np.argsort(d)
        d, f = d[order], np.minimum(f[order], _FULL)
        if np.any(np.diff(d) <= 0):
            raise ValueError(f"imprint displacements must be distinct, got {d.tolist()}")
        # Past the first print of the whole face the law has nothing more to say.
        full = np.flatnonzero(f >= _FULL)
        if full.size:
            d, f = d[:full[0] + 1], f[:full[0] + 1]
        if np.any(np.diff(f) <= 0):
            raise ValueError(f"imprint contact fractions must grow with the displacement, got {f.tolist()} at "
                             f"{(d * 1e3).tolist()} mm")
        if not (isinstance(n_grid, int) and n_grid >= 100):
            raise ValueError(f"n_grid must be an integer >= 100, got {n_grid!r}")
        self._d = np.concatenate([[0.0], d])
        self._log_open = np.log1p(-np.concatenate([[0.0], f]))  # log(1 - F), decreasing from 0
        self._s = (np.arange(n_grid) + 0.5) / n_grid * 2.0 - 1.0
        self._gap_centre = self.gap_of_rank(self._s ** 2)  # G(s^2) on the centre line
        self._cache: dict = {}

    def aligned_fraction(self, displacement_m) -> np.ndarray:
        """``F(d)`` of the aligned face (the interpolation of the module docstring)."""
        d = np.asarray(displacement_m, dtype=np.float64)
        x, y = self._d, self._log_open
        slope = (y[-1] - y[-2]) / (x[-1] - x[-2])
        log_open = np.where(d <= x[-1], np.interp(d, x, y), y[-1] + slope * (d - x[-1]))
        return -np.expm1(np.where(d > 0, log_open, 0.0))

    def gap_of_rank(self, rho) -> np.ndarray:
        """``G(rho)``: the displacement at which the aligned contact reaches area rank ``rho``, m."""
        rho = np.clip(np.asarray(rho, dtype=np.float64), 0.0, _FULL)
        y = np.log1p(-rho)
        x, yk = self._d, self._log_open
        slope = (yk[-1] - yk[-2]) / (x[-1] - x[-2])
        inside = np.interp(-y, -yk, x)  # -log(1 - F) increases with d
        return np.where(y >= yk[-1], inside, x[-1] + (y - yk[-1]) / slope)

    def fraction(self, displacement_m: float, edge_drop_m: float) -> float:
        """Share of the face in contact at ``d`` below the first touch with the edge drop ``e``."""
        d, e = float(displacement_m), abs(float(edge_drop_m))
        if not (math.isfinite(d) and d > 0 and math.isfinite(e)):
            raise ValueError(f"a contact fraction needs a positive displacement and a finite edge drop, got {d!r}, "
                             f"{edge_drop_m!r}")
        key = (round(d, 12), round(e, 12))
        if key not in self._cache:
            m = float(np.min(self._gap_centre - 0.5 * e * self._s))
            F = self.aligned_fraction(np.maximum(d + m + 0.5 * e * self._s, 0.0))
            inside = self._s ** 2 < F
            self._cache[key] = float(np.mean(np.where(inside, np.sqrt(F), 0.0)))
        return self._cache[key]

    def load_integral(self, displacement_m: float, edge_drop_m: float, n: int = 64) -> float:
        """``int_0^d fraction(s, e) ds`` (m): the load over the face's stiffness per unit area."""
        d = float(displacement_m)
        s = (np.arange(n) + 0.5) / n * d
        return float(np.mean([self.fraction(v, edge_drop_m) for v in s]) * d)

    def load_ratio(self, displacements_m, edge_drop_m: float) -> np.ndarray:
        """The loads at ``displacements_m`` over the load at the first of them, for the edge drop ``e``."""
        loads = np.array([self.load_integral(d, edge_drop_m) for d in displacements_m])
        return loads / loads[0]

    def pressure_ratio(self, displacement_m: float, edge_drop_m: float) -> float:
        """How much smaller the tilted contact is than the aligned one: the factor on a pressure
        taken as the load over the aligned imprint's area, and on the contact's temperature rise under
        the same face-average temperature."""
        return self.fraction(displacement_m, 0.0) / self.fraction(displacement_m, edge_drop_m)

    def pressure_centre(self, displacement_m: float, edge_drop_m: float, n_grid: int = 801) -> float:
        """Centre of the Winkler pressure along the drag, as a share of the half-length ``L / 2``.

        The pressure at ``(s, t)`` is proportional to the interference ``g(s) - G(max(s^2, t^2))``
        where positive (``g`` as in the module docstring). Positive for a positive edge drop (the
        leading edge touching, the centre of pressure ahead of the block centre), 0 for the aligned
        face, odd in the edge drop; it tends to 1 as the contact shrinks onto the leading edge.
        This is what the force table's moments measure (:func:`roadtex.friction.force_table.centre_of_pressure`).
        """
        d, e = float(displacement_m), float(edge_drop_m)
        if not (math.isfinite(d) and d > 0 and math.isfinite(e)):
            raise ValueError(f"a centre of pressure needs a positive displacement and a finite edge drop, got "
                             f"{displacement_m!r}, {edge_drop_m!r}")
        if not (isinstance(n_grid, int) and n_grid >= 50):
            raise ValueError(f"n_grid must be an integer >= 50, got {n_grid!r}")
        if e == 0:
            return 0.0
        # The centre is odd in the edge drop: one value per size, and the face's gaps per grid.
        key = ("centre", round(d, 12), round(abs(e), 12), n_grid)
        if key not in self._cache:
            grid_key = ("centre grid", n_grid)
            if grid_key not in self._cache:
                s = (np.arange(n_grid) + 0.5) / n_grid * 2.0 - 1.0
                t = (np.arange(n_grid // 2) + 0.5) / (n_grid // 2)  # the face is symmetric across the drag
                self._cache[grid_key] = (s, self.gap_of_rank(np.maximum(s[:, None] ** 2, t[None, :] ** 2)))
            s, gap = self._cache[grid_key]
            m = float(np.min(self._gap_centre - 0.5 * abs(e) * self._s))
            g = d + m + 0.5 * abs(e) * s
            p = np.clip(g[:, None] - gap, 0.0, None).sum(axis=1)
            self._cache[key] = float(np.sum(s * p) / np.sum(p))
        return math.copysign(self._cache[key], e)
