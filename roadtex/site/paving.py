"""Belgian paving: granite setts in staggered rows, with joints and rounded arrises.

Each sett is a rounded rectangle (size, rotation and position randomised) whose
top is crowned and tilted and sits at a random height offset. Between setts the
joints are filled with grit well below the tops, so a tyre bridges them. The
layout is a list of setts; heights at any point come from the setts whose
centres are nearest, which makes the surface a closed-form function of (x, y)
usable at 1 mm for macro maps and at 0.12 mm for laser patches alike.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

# Candidate setts tested per point: with staggered rows and random sizes the sett holding
# a point is not always the one with the nearest centre, but always among the few nearest.
_CANDIDATES = 6
# Points per evaluation chunk: bounds the temporaries (about 30 arrays of this length).
_CHUNK_POINTS = 250_000


@dataclasses.dataclass(frozen=True)
class PavingSpec:
    """Geometry of the paving; lengths in metres, angles in degrees.

    Defaults describe a worn granite Belgian block road: setts of about
    130 x 130 mm in rows across the track, joints of 10-25 mm.
    """

    sett_length_m: float = 0.130
    sett_width_m: float = 0.130
    sett_size_sd_m: float = 0.008
    joint_min_m: float = 0.010
    joint_max_m: float = 0.025
    position_jitter_m: float = 0.003
    rotation_sd_deg: float = 2.0
    crown_mean_m: float = 0.006
    crown_sd_m: float = 0.002
    tilt_sd_deg: float = 1.5
    height_offset_sd_m: float = 0.004
    arris_radius_m: float = 0.008
    joint_depth_m: float = 0.030
    joint_fill_rms_m: float = 0.002


class PavingLayout:
    """Setts laid over a rectangle ``[x_min, x_max] x [y_min, y_max]``.

    Rows run across the track (the usual Belgian block pattern) and alternate
    rows are shifted by half a sett so that joints do not line up.

    Parameters
    ----------
    spec : PavingSpec
    bounds : (x_min, x_max, y_min, y_max)
        Area to cover in metres; setts are laid with a margin beyond it.
    rng : numpy.random.Generator
    """

    def __init__(self, spec: PavingSpec, bounds: tuple[float, float, float, float], rng: np.random.Generator):
        self.spec = spec
        x_min, x_max, y_min, y_max = bounds
        margin = spec.sett_length_m + spec.joint_max_m
        rows = []
        x = x_min - margin
        row = 0
        while x < x_max + margin:
            length = max(0.5 * spec.sett_length_m, spec.sett_length_m + spec.sett_size_sd_m * rng.standard_normal())
            joint_x = rng.uniform(spec.joint_min_m, spec.joint_max_m)
            y = y_min - margin - (0.5 * (spec.sett_width_m + spec.joint_max_m) if row % 2 else 0.0)
            while y < y_max + margin:
                width = max(0.5 * spec.sett_width_m, spec.sett_width_m + spec.sett_size_sd_m * rng.standard_normal())
                joint_y = rng.uniform(spec.joint_min_m, spec.joint_max_m)
                rows.append((x + 0.5 * length, y + 0.5 * width, 0.5 * length, 0.5 * width))
                y += width + joint_y
            x += length + joint_x
            row += 1
        cx, cy, a, b = (np.array(c) for c in zip(*rows))
        n = cx.size
        jit = spec.position_jitter_m
        self.cx = cx + rng.uniform(-jit, jit, n)
        self.cy = cy + rng.uniform(-jit, jit, n)
        self.a, self.b = a, b
        self.rot = np.deg2rad(spec.rotation_sd_deg) * rng.standard_normal(n)
        self.crown = np.clip(spec.crown_mean_m + spec.crown_sd_m * rng.standard_normal(n), 0.0, None)
        self.gx = np.tan(np.deg2rad(spec.tilt_sd_deg) * rng.standard_normal(n))
        self.gy = np.tan(np.deg2rad(spec.tilt_sd_deg) * rng.standard_normal(n))
        self.h0 = spec.height_offset_sd_m * rng.standard_normal(n)
        self._tree = cKDTree(np.column_stack([self.cx, self.cy]))

    @property
    def n_setts(self) -> int:
        return self.cx.size

    def table(self) -> pd.DataFrame:
        """The setts as a table (for the campaign's truth)."""
        return pd.DataFrame({
            "cx_m": self.cx, "cy_m": self.cy, "half_length_m": self.a, "half_width_m": self.b,
            "rotation_rad": self.rot, "crown_m": self.crown, "tilt_x": self.gx, "tilt_y": self.gy,
            "offset_m": self.h0,
        })

    def evaluate(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Sett-top heights and sett index at points.

        Returns
        -------
        top : ndarray
            Height of the sett top (crown, tilt, offset, arris) relative to the
            nominal top plane, NaN where the point lies in a joint.
        index : ndarray of int
            Index of the sett holding the point, -1 in joints.
        """
        x, y = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64))
        px, py = x.ravel(), y.ravel()
        top = np.full(px.size, np.nan)
        index = np.full(px.size, -1, dtype=np.int64)
        for i in range(0, px.size, _CHUNK_POINTS):
            sl = slice(i, i + _CHUNK_POINTS)
            top[sl], index[sl] = self._evaluate_flat(px[sl], py[sl])
        return top.reshape(x.shape), index.reshape(x.shape)

    def _sett_top(self, i, px, py):
        """Top height of sett(s) ``i`` at points, NaN outside the sett."""
        r_arris = self.spec.arris_radius_m
        dx, dy = px - self.cx[i], py - self.cy[i]
        c, s = np.cos(self.rot[i]), np.sin(self.rot[i])
        u, v = c * dx + s * dy, -s * dx + c * dy
        a, b = self.a[i], self.b[i]
        # Signed distance to a rounded rectangle (negative inside) with corner radius r_arris.
        qx, qy = np.abs(u) - (a - r_arris), np.abs(v) - (b - r_arris)
        sd = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0) - r_arris
        # Quarter-circle arris: the top falls by r_arris at the edge.
        d = np.clip(r_arris + sd, 0.0, r_arris)
        drop = r_arris - np.sqrt(np.maximum(r_arris**2 - d**2, 0.0))
        crown = self.crown[i] * (1 - (u / a) ** 2) * (1 - (v / b) ** 2)
        h = self.h0[i] + self.gx[i] * u + self.gy[i] * v + crown - drop
        return np.where(sd < 0, h, np.nan)

    def _evaluate_flat(self, px, py):
        _, cand = self._tree.query(np.column_stack([px, py]), k=_CANDIDATES)
        top = np.full(px.size, np.nan)
        index = np.full(px.size, -1, dtype=np.int64)
        for k in range(_CANDIDATES):
            i = cand[:, k]
            h = self._sett_top(i, px, py)
            better = np.isfinite(h) & (np.isnan(top) | (h > top))
            top[better] = h[better]
            index[better] = i[better]
        return top, index

    def evaluate_grid(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`evaluate` on the grid ``x[:, None], y[None, :]`` (same values).

        Each sett is evaluated only on the grid block under its bounding circle, so
        every node is visited about once instead of once per candidate sett.
        """
        x = np.asarray(x, dtype=np.float64).ravel()
        y = np.asarray(y, dtype=np.float64).ravel()
        top = np.full((x.size, y.size), np.nan)
        index = np.full((x.size, y.size), -1, dtype=np.int64)
        radius = np.hypot(self.a, self.b)
        near = ((self.cx + radius >= x[0]) & (self.cx - radius <= x[-1])
                & (self.cy + radius >= y[0]) & (self.cy - radius <= y[-1]))
        for i in np.flatnonzero(near):
            i0, i1 = np.searchsorted(x, [self.cx[i] - radius[i], self.cx[i] + radius[i]])
            j0, j1 = np.searchsorted(y, [self.cy[i] - radius[i], self.cy[i] + radius[i]])
            if i1 <= i0 or j1 <= j0:
                continue
            h = self._sett_top(i, x[i0:i1, None], y[None, j0:j1])
            block = top[i0:i1, j0:j1]
            better = np.isfinite(h) & (np.isnan(block) | (h > block))
            block[better] = h[better]
            index[i0:i1, j0:j1][better] = i
        return top, index
