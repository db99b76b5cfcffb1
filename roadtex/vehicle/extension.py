"""Model extensions of a vehicle run: what the diagnosis adds to the baseline model.

A :class:`ModelExtension` is a small, serialisable change of one run's model
(JSON in ``results/diagnosis/``):

- ``tyre_factors``: a tyre parameter scaled (a re-fit of the baseline, or the
  perturbation of a sensitivity run);
- ``surface_mu``: one friction coefficient per surface label of the section's
  segments (a friction change from paving to ramp plate);
- ``segment_harmonics``: a height change inside a segment as a half-sine
  series ``dz(x) = sum_k a_k sin(k pi u)``, ``u = (x - x_start) / (x_end -
  x_start)``, the same across the road's width; each term vanishes at both
  ends, so the segment still meets its neighbours (a ramp that is not the
  plane the ramp model made of it);
- ``segment_cross_slope``: a cross slope added inside a segment, ``dz(x, y)
  = (y - y_track) (s_0 (1 - u) + s_1 u)``, m per m, linear from the
  segment's start to its end and turning the road about the wheel's track
  (the height under the track is kept): a modelled ramp that leans across.
  The modelled plate's cross slope is its edges' (their straight lines,
  roadtex.surface.ramp_model), so a misplaced or leaning edge tilts it all
  the way; the slopes need not vanish at the ends (a slope there leaves a
  step across against the neighbour, as a plate laid tilted against a level
  block has; the diagnosis fits one slope per segment, ``s_0 = s_1``);
- ``wheel_runout``: a radial run-out of the measured wheel's tyre,
  ``[[a_1, b_1], [a_2, b_2], ...]`` m by wheel order against the wheel
  angle the encoder reads (:mod:`roadtex.vehicle.runout`);
- ``axle_mode``: a structural mode of the trailer's axle at each hub
  (``frequency_Hz``, ``mass_kg``, ``damping_ratio``; the trailer's
  ``axle_mode_*`` parameters, :class:`roadtex.vehicle.trailer.TrailerParams`).

The same object describes a sensitivity run (one term perturbed by a known
amount) and the extended model the diagnosis fits (all terms at their
fitted values), so both are simulated by one code path.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

import numpy as np

from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.runout import MAX_RUNOUT_M, RadialRunout
from roadtex.vehicle.tyre import TyreParams

__all__ = ["ENVELOPING_PARAMETER", "MAX_CROSS_SLOPE", "MAX_HARMONIC_M", "ModelExtension", "cross_slope_field",
           "harmonic_profile", "mu_sections"]

#: A sanity limit on one half-sine term (the diagnosis's own, configured limit is tighter:
#: diagnosis.macro.profile_max_amplitude_mm, at most 50 mm in the schema).
MAX_HARMONIC_M = 0.05
#: A sanity limit on a segment's cross slope, m per m (the diagnosis's own limit is the ends of its
#: probe grid, diagnosis.macro.cross_slope_probes_mm_per_m).
MAX_CROSS_SLOPE = 0.2
#: The tyre parameter that sets how the belt envelops short-wave road at a calibrated vertical stiffness:
#: the belt's bending stiffness (with the foundation it sets the bending length (4 EI / k_f)^(1/4)).
ENVELOPING_PARAMETER = "belt_bending_stiffness_N_m2"


def harmonic_profile(x_m, x_start_m: float, x_end_m: float, coefficients_m) -> np.ndarray:
    """``sum_k a_k sin(k pi u)`` on ``[x_start_m, x_end_m)``, zero outside, m."""
    x = np.asarray(x_m, dtype=np.float64)
    a = np.asarray(coefficients_m, dtype=np.float64)
    out = np.zeros_like(x)
    inside = (x >= x_start_m) & (x < x_end_m)
    u = (x[inside] - x_start_m) / (x_end_m - x_start_m)
    k = np.arange(1, a.size + 1)
    out[inside] = np.sin(np.pi * np.outer(u, k)) @ a
    return out


def cross_slope_field(x_m, y_m, x_start_m: float, x_end_m: float, slopes, pivot_y_m: float) -> np.ndarray:
    """``(y - pivot) (s_0 (1 - u) + s_1 u)`` on ``[x_start_m, x_end_m)`` by ``y``, zero outside, m.

    ``x_m`` (n,) and ``y_m`` (m,) give an (n, m) field; ``slopes`` the
    cross slopes at the segment's start and end, m per m.
    """
    x = np.asarray(x_m, dtype=np.float64)
    y = np.asarray(y_m, dtype=np.float64)
    s0, s1 = (float(v) for v in slopes)
    inside = (x >= x_start_m) & (x < x_end_m)
    u = (x - x_start_m) / (x_end_m - x_start_m)
    slope = np.where(inside, s0 * (1.0 - u) + s1 * u, 0.0)
    return slope[:, None] * (y - float(pivot_y_m))[None, :]


def mu_sections(segments: list[dict], surface_mu: Mapping[str, float], default_mu: float) -> list[tuple[float, float]]:
    """Along-track friction sections ``[(x_start_m, mu), ...]`` from the segments' surfaces.

    Sections are contiguous segments in x order: a point before the first
    segment takes its mu (the road's lead-in is the approach floor), a gap
    between segments the mu of the segment before it, and past the last
    segment ``default_mu`` holds.
    """
    ordered = sorted(segments, key=lambda s: float(s["x_start_m"]))
    out = []
    for s in ordered:
        mu = float(surface_mu.get(s["surface"], default_mu))
        if out and math.isclose(out[-1][1], mu):
            continue
        out.append((float(s["x_start_m"]), mu))
    end = max(float(s["x_end_m"]) for s in ordered)
    if not math.isclose(out[-1][1], default_mu):
        out.append((end, float(default_mu)))
    return out


@dataclasses.dataclass
class ModelExtension:
    """A change of the baseline run's model (see the module notes).

    Attributes
    ----------
    tyre_factors : dict
        ``TyreParams`` field -> factor.
    surface_mu : dict
        Surface label -> friction coefficient (others keep the default).
    segment_harmonics : dict
        Segment name -> half-sine coefficients, m.
    segment_cross_slope : dict
        Segment name -> ``[s_start, s_end]``, the cross slope added at its
        ends, m per m (about the wheel's track).
    axle_mode : dict
        ``frequency_Hz``, ``mass_kg`` and ``damping_ratio`` of an axle mode, or empty.
    wheel_runout : list
        ``[a_k, b_k]`` per wheel order from 1, m (the measured wheel), or empty.
    """

    tyre_factors: dict = dataclasses.field(default_factory=dict)
    surface_mu: dict = dataclasses.field(default_factory=dict)
    segment_harmonics: dict = dataclasses.field(default_factory=dict)
    segment_cross_slope: dict = dataclasses.field(default_factory=dict)
    axle_mode: dict = dataclasses.field(default_factory=dict)
    wheel_runout: list = dataclasses.field(default_factory=list)

    @classmethod
    def from_dict(cls, d: Mapping | None, where: str = "extension") -> ModelExtension:
        d = dict(d or {})
        unknown = set(d) - {f.name for f in dataclasses.fields(cls)}
        if unknown:
            raise ValueError(f"{where}: unknown keys {sorted(unknown)}; expected tyre_factors, surface_mu, "
                             "segment_harmonics, segment_cross_slope, axle_mode, wheel_runout")
        harmonics = d.get("segment_harmonics") or {}
        for seg, a in harmonics.items():
            if not isinstance(a, (list, tuple)) or not all(isinstance(v, (int, float)) for v in a):
                raise ValueError(f"{where}.segment_harmonics.{seg}: expected a list of numbers (m), got {a!r}")
        slopes = d.get("segment_cross_slope") or {}
        for seg, sl in slopes.items():
            if not (isinstance(sl, (list, tuple)) and len(sl) == 2
                    and all(isinstance(v, (int, float)) and math.isfinite(v) and abs(v) < MAX_CROSS_SLOPE
                            for v in sl)):
                raise ValueError(f"{where}.segment_cross_slope.{seg}: expected [slope at start, slope at end], "
                                 f"finite and under {MAX_CROSS_SLOPE} m per m, got {sl!r}")
        mode = dict(d.get("axle_mode") or {})
        if mode:
            keys = {"frequency_Hz", "mass_kg", "damping_ratio"}
            if set(mode) != keys or not all(isinstance(v, (int, float)) and math.isfinite(v) and v > 0
                                            for v in mode.values()):
                raise ValueError(f"{where}.axle_mode: expected {sorted(keys)}, each a finite number > 0, got {mode!r}")
            mode = {k: float(v) for k, v in mode.items()}
        runout = d.get("wheel_runout") or []
        if runout:
            try:
                runout = [list(c) for c in RadialRunout(tuple(tuple(c) for c in runout)).coefficients_m]
            except (TypeError, ValueError) as err:
                raise ValueError(f"{where}.wheel_runout: expected [[a_1, b_1], ...] in m, each under "
                                 f"{MAX_RUNOUT_M} m, got {runout!r}") from err
        ext = cls(dict(d.get("tyre_factors") or {}), dict(d.get("surface_mu") or {}),
                  {k: [float(v) for v in a] for k, a in harmonics.items()},
                  {k: [float(v) for v in sl] for k, sl in slopes.items()}, mode, runout)
        tyre_fields = {f.name for f in dataclasses.fields(TyreParams)}
        for name, f in ext.tyre_factors.items():
            if name not in tyre_fields:
                raise ValueError(f"{where}.tyre_factors: {name!r} is not a tyre parameter")
            if not (isinstance(f, (int, float)) and math.isfinite(f) and f > 0):
                raise ValueError(f"{where}.tyre_factors.{name}: expected a finite factor > 0, got {f!r}")
        for surface, mu in ext.surface_mu.items():
            if not (isinstance(mu, (int, float)) and math.isfinite(mu) and mu >= 0):
                raise ValueError(f"{where}.surface_mu.{surface}: expected a finite mu >= 0, got {mu!r}")
        for seg, a in ext.segment_harmonics.items():
            if not a or not all(math.isfinite(v) and abs(v) < MAX_HARMONIC_M for v in a):
                raise ValueError(f"{where}.segment_harmonics.{seg}: expected finite coefficients under "
                                 f"{MAX_HARMONIC_M} m")
        return ext

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    @property
    def empty(self) -> bool:
        return not (self.tyre_factors or self.surface_mu or self.segment_harmonics or self.segment_cross_slope
                    or self.axle_mode or self.wheel_runout)

    def for_one_run(self) -> tuple[ModelExtension, dict]:
        """The extension one run can represent against every measured repeat, and what it leaves out.

        A run-out acts at each repeat's own start angle of the wheel; one
        run has one, so it is left out (and reported) when the extension is
        re-simulated once for all repeats.
        """
        if not self.wheel_runout:
            return self, {}
        return dataclasses.replace(self, wheel_runout=[]), {"wheel_runout": self.wheel_runout}

    def runout(self) -> RadialRunout | None:
        """The measured wheel's run-out, or None."""
        return RadialRunout(tuple(tuple(c) for c in self.wheel_runout)) if self.wheel_runout else None

    def tyre(self, params: TyreParams) -> TyreParams:
        return dataclasses.replace(params, **{k: getattr(params, k) * float(f) for k, f in self.tyre_factors.items()})

    def trailer(self, params):
        """The trailer's parameters with the axle mode, if any (a :class:`TrailerParams`)."""
        if not self.axle_mode:
            return params
        m = self.axle_mode
        return dataclasses.replace(params, axle_mode_Hz=m["frequency_Hz"], axle_mode_mass_kg=m["mass_kg"],
                                   axle_mode_damping_ratio=m["damping_ratio"])

    def grid(self, grid: RoadGrid, segments: list[dict], pivot_y_m: float | None = None) -> RoadGrid:
        """The grid with the segments' height changes added: the half-sine series all across its width,
        the cross slopes about ``pivot_y_m`` (the wheel's track; needed when there are any)."""
        if not (self.segment_harmonics or self.segment_cross_slope):
            return grid
        by_name = {s["name"]: s for s in segments}
        for name in list(self.segment_harmonics) + list(self.segment_cross_slope):
            if name not in by_name:
                raise ValueError(f"extension: no segment {name!r} in the section (segments: {sorted(by_name)})")
        dz = np.zeros(grid.z.shape[0])
        for name, a in self.segment_harmonics.items():
            s = by_name[name]
            dz += harmonic_profile(grid.x, float(s["x_start_m"]), float(s["x_end_m"]), a)
        z = grid.z + dz[:, None]
        if self.segment_cross_slope:
            if pivot_y_m is None:
                raise ValueError("extension: a cross slope turns the road about the wheel's track: give pivot_y_m")
            for name, sl in self.segment_cross_slope.items():
                s = by_name[name]
                z = z + cross_slope_field(grid.x, grid.y, float(s["x_start_m"]), float(s["x_end_m"]), sl, pivot_y_m)
        return grid.with_z(z)

    def mu(self, segments: list[dict], default_mu: float):
        """The road's friction: a number when no surface has its own."""
        if not self.surface_mu:
            return default_mu
        known = {s["surface"] for s in segments}
        missing = set(self.surface_mu) - known
        if missing:
            raise ValueError(f"extension: surfaces {sorted(missing)} are not in the section "
                             f"(surfaces: {sorted(known)})")
        return mu_sections(segments, self.surface_mu, default_mu)
