"""The macro diagnosis: measured trailer wheel forces against the baseline trailer simulation.

Cases are the measured repeats (one per channel, :func:`roadtex.diagnosis.vehicle_cases.vehicle_case`),
training or held out by repeat number. The candidates are model extensions
(:mod:`roadtex.vehicle.extension`), linearised or, for the enveloping factor and
the axle mode, quadratic between their probes, or, for the cross slope,
interpolated over a grid of probes: each has sensitivity runs, the
baseline re-simulated with one term perturbed by a known amount, and its
fitted coefficients say how much of each perturbation the measurement asks
for:

============================== ============================================== ===============================
candidate                      extension                                      sensitivity runs
============================== ============================================== ===============================
``baseline_refit``             tyre parameters scaled (mis-calibration)       one per parameter
``surface_friction[<s>]``      one mu on surface ``s`` (paving to ramp plate) one, mu set to the probe value
``segment_profile[<s>]``       half-sine height series on the segments of     one per term and segment
                               surface ``s`` the pipeline modelled (ramps)
``segment_cross_slope[<s>]``   one cross slope per segment of surface ``s``   one per probe slope and
                               about the wheel's track (a modelled ramp       segment (a grid: the response
                               leaning across)                                is far from linear)
``sensor_gain``                the transducer reads ``g`` times the load      none
``crosstalk[<source>]``        the transducer leaks ``k`` times another       none (the source's simulation)
                               channel's load into this one
``tyre_enveloping``            the belt's bending stiffness scaled (the tyre  two, the stiffness times and
                               envelops short-wave road differently at the    divided by the probe factor
                               same vertical stiffness)
``axle_mode``                  a structural mode of the axle: a modal mass    two per frequency of a grid
                               on a spring to each hub                        (two probe masses)
``wheel_runout``               the measured tyre out of round: its radius     two per wheel order (cos, sin),
                               varies with the wheel angle (orders 1, 2)      rotated to each repeat's angle
============================== ============================================== ===============================

A sensitivity run's name says what it perturbs (:func:`sensitivity_runs`):
``tyre-<parameter>``, ``mu-<surface>``, ``h-<segment>-<k>``, ``env-up`` and ``env-down``,
``mode-<f>Hz-<m>kg``, ``ro-<k>-cos`` and ``ro-<k>-sin``, ``xs-<segment>-p<slope>`` and ``xs-<segment>-m<slope>``
(mm per m, plus or minus). The fitted
extension of every accepted physical cause is turned back into a
:class:`~roadtex.vehicle.extension.ModelExtension` (:func:`extended_model`),
which the workflow re-simulates: that run is the "extended" column of
Table 4.

Locked-wheel (skid) runs
------------------------
A towed tyre rolling straight barely slides, so free-rolling runs cannot show
a change of friction (docs/diagnosis.md). With both wheels locked the tyre
slides and the measured wheel's ``-Fx / Fz`` *is* the road's friction
coefficient along the run (the locked-wheel skid test's principle). Given
locked repeats (``skid`` of :func:`run_macro_diagnosis`), their own baseline
and their own sensitivity runs (:func:`skid_runs`: the tyre re-fit's and the
friction surfaces'), the channel :data:`SKID_CHANNEL` is diagnosed with the
baseline re-fit as the bar and one ``surface_friction[<s>]`` per configured
surface; a friction accepted there is the extended model's when it gains most
there (:func:`extended_model`).

Nothing here knows the virtual site: it reads the runs' series and metadata
(docs/formats.md) and the campaign's segments.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy.interpolate import PchipInterpolator
from scipy.optimize import minimize_scalar

from roadtex.diagnosis.engine import (Candidate, Case, Crosstalk, Fixed, Gain, LinearisedRefit,
                                      _correlation_inflation, diagnose)
from roadtex.diagnosis.signatures import parabola_vertex
from roadtex.diagnosis.vehicle_cases import vehicle_case
from roadtex.errors import InputError
from roadtex.vehicle.extension import ENVELOPING_PARAMETER, MAX_CROSS_SLOPE
from roadtex.vehicle.road_surface import DEFAULT_MU

__all__ = ["SKID_CHANNEL", "AxleMode", "LinearisedCause", "SegmentCrossSlope", "TyreEnveloping", "cross_slope_run", "WheelRunout", "extended_model",
           "macro_candidates", "macro_cases", "read_skid", "run_macro_diagnosis", "sensitivity_runs",
           "skid_plan_problem", "skid_runs", "with_skid_mu"]

CHANNELS = ("fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m")
#: The locked-wheel runs' channel: the measured wheel's sliding friction ``-Fx / Fz``.
SKID_CHANNEL = "skid_mu"
#: The enveloping candidate's sensitivity runs: the belt's bending stiffness times and divided by the probe.
ENVELOPING_RUNS = ("env-up", "env-down")
#: Candidates fitted on the channel that sees heights and judged as they are on the others (one road, one tyre).
_SHARED_PREFIXES = ("segment_profile[", "tyre_enveloping", "axle_mode", "wheel_runout")
#: The cross slope is fitted on the channel that sees roll (``cross_slope_channel``, the overturning moment:
#: the height under the track, which Fz sees, does not change), diagnosed first, and judged as it is on the
#: channels after it.
_CROSS_PREFIX = "segment_cross_slope["


def sensitivity_runs(cfg: Mapping, segments: Sequence[Mapping], trailer: Mapping | None = None) -> dict[str, dict]:
    """Every sensitivity run of the macro diagnosis: name -> extension (as a dict).

    Parameters
    ----------
    cfg : mapping
        ``config["diagnosis"]["macro"]``.
    segments : sequence of mapping
        The trailer section's segments (campaign manifest).
    trailer : mapping, optional
        ``config["vehicle"]["trailer"]``: with it the axle mode's masses are
        checked against the hub's.

    Raises
    ------
    ValueError
        For a configuration the candidates would reject only after the runs
        (the workflow calls this when it is parsed).
    """
    _check_candidate_config(cfg, trailer)
    out = {}
    for param, factor in cfg["tyre_sensitivities"].items():
        out[f"tyre-{param}"] = {"tyre_factors": {param: float(factor)}}
    surfaces = {s["surface"] for s in segments}
    slope_surfaces = (cfg.get("cross_slope_surfaces") or []) if _cross_slope_on(cfg) else []
    for key, named in (("friction_surfaces", cfg["friction_surfaces"]), ("cross_slope_surfaces", slope_surfaces)):
        for surface in named:
            if surface not in surfaces:
                raise ValueError(f"diagnosis.macro.{key}: {surface!r} is not a surface of the trailer "
                                 f"section (surfaces: {sorted(surfaces)})")
    for surface in cfg["friction_surfaces"]:
        out[f"mu-{surface}"] = {"surface_mu": {surface: float(cfg["friction_probe_mu"])}}
    probe = float(cfg["profile_probe_mm"]) * 1e-3
    for seg in _profile_segments(cfg, segments):
        for k in range(1, int(cfg["profile_terms"]) + 1):
            a = [0.0] * int(cfg["profile_terms"])
            a[k - 1] = probe
            out[f"h-{seg['name']}-{k}"] = {"segment_harmonics": {seg["name"]: a}}
    for seg in _cross_slope_segments(cfg, segments):
        for slope in cfg["cross_slope_probes_mm_per_m"]:
            out[cross_slope_run(seg["name"], slope)] = {"segment_cross_slope": {seg["name"]: [float(slope) * 1e-3] * 2}}
    for k in cfg.get("runout_orders") or []:
        probe = float(cfg["runout_probe_mm"]) * 1e-3
        for part, pair in (("cos", [probe, 0.0]), ("sin", [0.0, probe])):
            coeffs = [[0.0, 0.0] for _ in range(int(k))]
            coeffs[int(k) - 1] = pair
            out[f"ro-{int(k)}-{part}"] = {"wheel_runout": coeffs}
    for f in cfg.get("axle_mode_frequencies_Hz") or []:
        for m in cfg["axle_mode_probe_masses_kg"]:
            out[mode_run(f, m)] = {"axle_mode": {"frequency_Hz": float(f), "mass_kg": float(m),
                                                 "damping_ratio": float(cfg["axle_mode_damping_ratio"])}}
    probe = cfg.get("enveloping_probe_factor")
    if probe is not None:
        for name, f in zip(ENVELOPING_RUNS, (float(probe), 1.0 / float(probe))):
            out[name] = {"tyre_factors": {ENVELOPING_PARAMETER: f}}
    return out


def skid_runs(cfg: Mapping, segments: Sequence[Mapping]) -> dict[str, dict]:
    """The sensitivity runs the locked-wheel runs need: the tyre re-fit's and the friction surfaces'
    (a subset of :func:`sensitivity_runs`, simulated with the wheels locked)."""
    return {n: e for n, e in sensitivity_runs(cfg, segments).items() if n.startswith(("tyre-", "mu-"))}


def skid_plan_problem(repeats: Sequence[int], speeds_kmh: Sequence[float], training_repeats: int,
                      model_speed_kmh: float) -> str | None:
    """Why the locked-wheel repeats cannot be the skid channel, or None when they can.

    The channel needs ``training_repeats + 2`` of them, uniquely numbered, one
    numbered up to ``training_repeats`` (fits) and two above it (judge,
    :func:`macro_cases` splits by number), all at the speed the model's locked
    runs are simulated at.

    Parameters
    ----------
    repeats, speeds_kmh : sequence
        Each locked-wheel run's repeat number and speed (manifest metadata).
    training_repeats : int
        ``diagnosis.macro.training_repeats``.
    model_speed_kmh : float
        ``vehicle.study.trailer_speed_kmh``.
    """
    reps = [int(r) for r in repeats]
    need = int(training_repeats) + 2
    if len(reps) < need:
        return f"{len(reps)} locked-wheel repeats; it needs training_repeats + 2 = {need}"
    if len(set(reps)) != len(reps):
        return f"the locked-wheel repeats' numbers {sorted(reps)} repeat themselves"
    if not any(r <= training_repeats for r in reps) or sum(r > training_repeats for r in reps) < 2:
        return (f"the locked-wheel repeats are numbered {sorted(reps)}: one up to training_repeats = "
                f"{training_repeats} fits, two above it judge")
    other = sorted({float(v) for v in speeds_kmh} - {float(model_speed_kmh)})
    if other:
        return (f"locked-wheel runs at {other} km/h; the model's locked runs are simulated at "
                f"vehicle.study.trailer_speed_kmh = {float(model_speed_kmh):g} km/h")
    return None


#: Below this share of the run's median load a wheel is taken as unloaded: its -Fx/Fz is no friction.
SKID_MIN_LOAD_SHARE = 0.1


def with_skid_mu(series: pd.DataFrame, wheel: str) -> pd.DataFrame:
    """The series with ``<wheel>_skid_mu = -Fx / Fz`` of that wheel, NaN where it carries less than
    :data:`SKID_MIN_LOAD_SHARE` of its median load (a wheel off the road, or about to be)."""
    fx, fz = (series[f"{wheel}_{c}"].to_numpy(dtype=np.float64) for c in ("fx_N", "fz_N"))
    out = series.copy()
    finite = np.isfinite(fz)
    floor = SKID_MIN_LOAD_SHARE * float(np.median(fz[finite])) if finite.any() else np.inf
    with np.errstate(divide="ignore", invalid="ignore"):
        out[f"{wheel}_{SKID_CHANNEL}"] = np.where(fz > max(floor, 0.0), -fx / fz, np.nan)
    return out


def read_skid(run_paths, measured_paths) -> dict | None:
    """The ``skid`` argument of :func:`run_macro_diagnosis` from artefact files: the model's locked runs
    (folders named ``baseline`` and for their sensitivity run, files ``series.parquet``, ``run.json``)
    and the measured locked repeats; None without model runs (no skid channel).

    Raises
    ------
    InputError
        No folder named ``baseline`` among the model's runs, or a run's file
        (:func:`~roadtex.tables.vehicle_tables.load_run`) that is not a run.
    """
    from roadtex.tables.vehicle_tables import load_run, run_folders

    folders = run_folders(run_paths)
    if not folders:
        return None
    names = sorted(s.parent.name for s, _ in folders)
    if "baseline" not in names:
        raise InputError(folders[0][0].parent.parent, "baseline",
                         f"a folder of the model's locked-wheel baseline run beside its sensitivity runs {names}")
    runs = {s.parent.name: load_run(s, m) for s, m in folders}
    return {"measured": [load_run(s, m) for s, m in run_folders(measured_paths)], "baseline": runs.pop("baseline"),
            "sensitivities": {n: r[0] for n, r in runs.items()}}


def _check_brakes(measured, skid: Mapping) -> None:
    """Free-rolling runs on the force channels, locked-wheel ones (measured and model) on the skid channel."""
    for _, meta in measured:
        if meta.get("brake", "free") != "free":
            raise ValueError(f"measured run {meta.get('measurement')} has brake {meta.get('brake')!r}: the force "
                             "channels take free-rolling runs (locked-wheel ones go in skid)")
    for _, meta in skid["measured"]:
        if meta.get("brake") != "locked":
            raise ValueError(f"skid run {meta.get('measurement')} has brake {meta.get('brake', 'free')!r}, "
                             "not 'locked'")
    if not skid["baseline"][1].get("locked_wheels"):
        raise ValueError("the skid channel's model run was not simulated with locked wheels (run.json "
                         "locked_wheels)")


def _skid_cases(skid: Mapping, cfg: Mapping, comparison: Mapping, gains: Mapping[str, float],
                crosstalk: Mapping[str, Mapping[str, float]]) -> list[Case]:
    """The skid channel's cases. The model's runs are read as the transducer would log them, with the
    gains and cross-talk accepted on the force channels: a calibration error of Fx or Fz is the
    transducer's, not the road's friction."""
    sim, sim_meta = skid["baseline"]
    wheel = sim_meta["measured_wheel"]

    def logged(series):
        return with_skid_mu(apply_sensor_gains(series, wheel, gains, crosstalk), wheel)

    measured = [(with_skid_mu(s, m["measured_wheel"]), m) for s, m in skid["measured"]]
    sens = {n: logged(s) for n, s in skid["sensitivities"].items()}
    return macro_cases(measured, (logged(sim), sim_meta), sens, SKID_CHANNEL, int(cfg["training_repeats"]),
                       comparison)


def _tyre_refit(cfg: Mapping, runs: Mapping[str, dict]) -> LinearisedRefit:
    """The baseline re-fit: a factor on each tyre parameter of the ``tyre-*`` sensitivity runs."""
    tyre = [n for n in runs if n.startswith("tyre-")]
    return LinearisedRefit(tyre, {n: _bounds(cfg["tyre_factor_range"], cfg["tyre_sensitivities"][n[5:]])
                                  for n in tyre})


def _skid_candidates(cfg: Mapping, runs: Mapping[str, dict]) -> tuple[list, LinearisedRefit]:
    # One tyre: its re-fit belongs to the channel that sees heights; here it is the bar a friction must beat.
    base = _tyre_refit(cfg, runs)
    base.acceptable = False
    return [_friction_candidate(cfg, surface, SKID_CHANNEL) for surface in cfg["friction_surfaces"]], base


def _friction_candidate(cfg: Mapping, surface: str, channel: str | None = None) -> LinearisedCause:
    a_bounds = _bounds(cfg["friction_mu_range"], cfg["friction_probe_mu"], DEFAULT_MU)
    signature = ("a locked wheel's -Fx/Fz stepping with the surface, repeatable" if channel == SKID_CHANNEL
                 else "steps of Fx/Fy tied to the surface, repeatable")
    return LinearisedCause(f"surface_friction[{surface}]", [f"mu-{surface}"], signature, surface,
                           bounds={f"mu-{surface}": a_bounds})


def _check_candidate_config(cfg: Mapping, trailer: Mapping | None) -> None:
    """Build the configured candidates whose settings they check themselves, and what they cannot check."""
    if cfg.get("cross_slope_surfaces"):
        if cfg.get("cross_slope_channel") not in CHANNELS:
            raise ValueError(f"diagnosis.macro.cross_slope_channel: expected one of {CHANNELS}, "
                             f"got {cfg.get('cross_slope_channel')!r}")
        SegmentCrossSlope("check", [], cfg["cross_slope_probes_mm_per_m"])
    if cfg.get("enveloping_probe_factor") is not None:
        _enveloping(cfg)
    if cfg.get("runout_orders"):
        _wheel_runout(cfg)
    freqs = cfg.get("axle_mode_frequencies_Hz") or []
    if freqs:
        mode = _axle_mode(cfg)
        names = [mode_run(f, m) for f in freqs for m in cfg["axle_mode_probe_masses_kg"]]
        if len(set(names)) != len(names):
            raise ValueError(f"axle_mode_frequencies_Hz: two frequencies give one run name ({names}); "
                             "make them differ in their first six digits")
        if trailer is not None:
            hub = float(trailer["unsprung_mass_kg"]) - float(trailer["wheel_mass_kg"])
            heavy = max(max(mode.masses), mode.max_mass)
            if not heavy < hub:
                raise ValueError(f"axle_mode_probe_masses_kg and axle_mode_max_mass_kg must stay under the hub's "
                                 f"own mass (vehicle.trailer unsprung_mass_kg - wheel_mass_kg = {hub:g} kg), "
                                 f"got {heavy:g} kg")


def mode_run(frequency_Hz: float, mass_kg: float) -> str:
    """The name of an axle-mode sensitivity run: ``mode-<f>Hz-<m>kg``."""
    return f"mode-{float(frequency_Hz):g}Hz-{float(mass_kg):g}kg"


def cross_slope_run(segment: str, slope_mm_per_m: float) -> str:
    """The name of a cross-slope sensitivity run: ``xs-<segment>-p<slope>`` or ``-m<slope>`` (mm per m)."""
    v = float(slope_mm_per_m)
    return f"xs-{segment}-{'m' if v < 0 else 'p'}{abs(v):g}"


def _profile_segments(cfg, segments):
    return [s for s in segments if s["surface"] in set(cfg["profile_surfaces"])]


def _cross_slope_on(cfg) -> bool:
    # Without its channel diagnosed the candidate has nothing to be fitted on: no runs either.
    return bool(cfg.get("cross_slope_surfaces")) and cfg.get("cross_slope_channel") in cfg.get("channels", CHANNELS)


def _cross_slope_segments(cfg, segments):
    if not _cross_slope_on(cfg):
        return []
    return [s for s in segments if s["surface"] in set(cfg.get("cross_slope_surfaces") or [])]


def _fitted_on(name: str, cfg: Mapping) -> str | None:
    """The channel whose fit of a shared candidate the others judge and the extended model takes, or None."""
    if name.startswith(_CROSS_PREFIX):
        return cfg.get("cross_slope_channel")
    if name.startswith(_SHARED_PREFIXES):
        return cfg["profile_channel"]
    return None


class LinearisedCause(LinearisedRefit):
    """A named cause whose extension is linear in sensitivity runs (see :class:`LinearisedRefit`)."""

    def __init__(self, name: str, parameters: Sequence[str], signature: str, region: str | None = None,
                 bounds: Mapping[str, tuple[float, float]] | None = None):
        super().__init__(parameters, bounds)
        self.name, self.signature, self.region = name, signature, region


def _quadratic_fit(cases, basis, lo: float, hi: float) -> tuple[float, float, float]:
    """Least-squares ``t`` in ``[lo, hi]`` of ``measured - predicted = t a + t^2 b`` over ``cases``.

    ``basis(case) -> (a, b)``. The sum of squares is a quartic in ``t``: its
    minimum on the range is a root of a cubic or an end. Returns ``t``, its
    standard error (the Gauss-Newton slope ``a + 2 t b``, inflated for the
    residual's correlation, :func:`~roadtex.diagnosis.engine._correlation_inflation`)
    and the sum of squares at ``t``.
    """
    r_all, a_all, b_all = [], [], []
    for c in cases:
        a, b = basis(c)
        r = c.measured - c.predicted
        use = np.isfinite(r) & np.isfinite(a) & np.isfinite(b)
        r_all.append(r[use]), a_all.append(a[use]), b_all.append(b[use])
    r, a, b = np.concatenate(r_all), np.concatenate(a_all), np.concatenate(b_all)
    if r.size < 3 or not float(a @ a + b @ b) > 0:
        raise ValueError("too few samples, or sensitivities that are identically zero")
    ra, rb, aa, ab, bb = float(r @ a), float(r @ b), float(a @ a), float(a @ b), float(b @ b)

    def sse_change(t):  # the sum of squares less sum r^2
        return -2 * t * ra + t * t * (aa - 2 * rb) + 2 * t ** 3 * ab + t ** 4 * bb

    # np.roots drops zero leading coefficients: a linear response gives one root.
    roots = np.roots([4 * bb, 6 * ab, 2 * aa - 4 * rb, -2 * ra])
    trial = [lo, hi] + [float(z.real) for z in np.atleast_1d(roots) if abs(z.imag) < 1e-9 and lo < z.real < hi]
    t = min(trial, key=sse_change)
    jac = a + 2 * t * b
    resid = r - t * a - t * t * b
    jj = float(jac @ jac)
    var = (float(resid @ resid) / max(r.size - 1, 1) / jj * _correlation_inflation(resid, jac)
           if jj > 0 else math.inf)
    return float(t), math.sqrt(var), float(resid @ resid)


class SegmentCrossSlope(Candidate):
    """Modelled segments that lean across: one cross slope per segment about the wheel's track, mm per m.

    The wheel's response to a cross slope is far from linear (on the test
    block the overturning moment per mm/m at 30 mm/m is 0.5-0.6 of what it is
    at 10, less one way than the other), so each segment has a grid of probe
    runs (``xs-<segment>-p<slope>``, ``-m<slope>``) and the response at a slope
    ``t`` is interpolated between them and the baseline (zero) by a
    shape-preserving cubic (PCHIP) sample by sample. The segments' responses
    add (a block lies between the ramps). The fit is a coordinate descent
    over the segments, each step a scan of the probed range and a bounded
    refinement; its standard error is the Gauss-Newton one at the fit (the
    curve's slope there), inflated for the residual's correlation. A fit at an end of the
    probed range is rejected: the response beyond it is unknown.
    """

    signature = "overturning moment and lateral force residual confined to a modelled segment, repeatable"
    #: Coordinate-descent sweeps over the segments (their responses barely overlap: two settle it).
    SWEEPS = 4
    #: Scan points per smallest probe interval before the bounded refinement.
    SCAN_PER_INTERVAL = 8

    def __init__(self, surface: str, segments: Sequence[str], probes_mm_per_m: Sequence[float]):
        probes = sorted(float(v) for v in probes_mm_per_m)
        if (len(set(probes)) != len(probes) or not probes or probes[0] >= 0 or probes[-1] <= 0
                or not all(math.isfinite(v) and 0 < abs(v) < 1e3 * MAX_CROSS_SLOPE for v in probes)):
            raise ValueError(f"cross_slope_probes_mm_per_m: expected distinct slopes of both signs, none zero, "
                             f"each under {1e3 * MAX_CROSS_SLOPE:g} in size, got {list(probes_mm_per_m)!r}")
        self.name, self.region = f"{_CROSS_PREFIX}{surface}]", surface
        self.segments = list(segments)
        self.nodes = np.array(sorted(probes + [0.0]))
        names = [cross_slope_run("s", v) for v in probes]
        if len(set(names)) != len(names):
            raise ValueError(f"cross_slope_probes_mm_per_m: two slopes give one run name ({names}); make them "
                             "differ in their first six digits")
        self.scan_step = float(np.diff(self.nodes).min()) / self.SCAN_PER_INTERVAL

    def _responses(self, case, seg: str) -> np.ndarray:
        sens = case.meta["sensitivities"]
        rows = []
        for v in self.nodes:
            if v == 0:
                rows.append(np.zeros_like(case.predicted))
                continue
            try:
                rows.append(np.asarray(sens[cross_slope_run(seg, v)], dtype=np.float64))
            except KeyError as err:
                raise ValueError(f"case {case.case_id} has no cross-slope sensitivity {err}") from err
        return np.vstack(rows)

    def _curve(self, resp: np.ndarray) -> PchipInterpolator:
        # Shape-preserving cubic through the probes: a saturating response is not cut into chords
        # (which would overshoot the slope between the nodes).
        return PchipInterpolator(self.nodes, resp, axis=0)

    def _best(self, target: np.ndarray, curve: PchipInterpolator) -> float:
        """The slope minimising ``|target - curve(t)|^2`` on the probed range: a scan, then a bounded refinement."""
        lo, hi = float(self.nodes[0]), float(self.nodes[-1])
        step = self.scan_step
        grid = np.linspace(lo, hi, int(round((hi - lo) / step)) + 1)

        def sse(t):
            e = target - curve(t)
            return float(e @ e)

        values = np.array([sse(t) for t in grid])
        # Ties (a segment the runs cannot tell apart) go to the slope nearest zero, not to an end of the grid.
        best = np.flatnonzero(values <= values.min() * (1 + 1e-12) + 1e-300)
        t0 = float(grid[best[np.argmin(np.abs(grid[best]))]])
        res = minimize_scalar(sse, bounds=(max(lo, t0 - step), min(hi, t0 + step)), method="bounded",
                              options={"xatol": 1e-6 * (hi - lo)})
        return float(res.x) if res.fun < sse(t0) else t0

    def fit(self, cases):
        resid, resp = [], {s: [] for s in self.segments}
        for c in cases:
            r = c.measured - c.predicted
            rs = {s: self._responses(c, s) for s in self.segments}
            use = np.isfinite(r) & np.all([np.isfinite(v).all(axis=0) for v in rs.values()], axis=0)
            resid.append(r[use])
            for s in self.segments:
                resp[s].append(rs[s][:, use])
        r = np.concatenate(resid)
        if r.size < 3:
            raise ValueError("too few samples to fit")
        curves = {s: self._curve(np.hstack(v)) for s, v in resp.items()}
        t = dict.fromkeys(self.segments, 0.0)
        for _ in range(self.SWEEPS):
            for s in self.segments:
                others = sum((curves[o](t[o]) for o in self.segments if o != s), np.zeros_like(r))
                t[s] = self._best(r - others, curves[s])
        e = r - sum((curves[s](t[s]) for s in self.segments), np.zeros_like(r))
        out = {}
        for s in self.segments:
            jac = curves[s](t[s], 1)
            jj = float(jac @ jac)
            dof = max(r.size - len(self.segments), 1)
            var = float(e @ e) / dof / jj * _correlation_inflation(e, jac) if jj > 0 else math.inf
            out[f"xs-{s}"], out[f"xs-{s}_se"] = float(t[s]), math.sqrt(var)
        return out

    def apply(self, case, params):
        out = case.predicted.copy()
        for s in self.segments:
            resp = self._responses(case, s)
            ok = np.isfinite(resp).all(axis=0)
            add = np.full_like(out, np.nan)
            add[ok] = self._curve(resp[:, ok])(params[f"xs-{s}"])
            out = out + add
        return out

    def check(self, cases, params):
        blind = [s for s in self.segments if not math.isfinite(params[f"xs-{s}_se"])]
        if blind:
            return f"the runs do not respond to the cross slope of {', '.join(blind)}: not identifiable"
        # Within one scan step of an end counts as at it: the scan could not see past it.
        lo, hi = self.nodes[0] + self.scan_step, self.nodes[-1] - self.scan_step
        edge = [f"{s} {params[f'xs-{s}']:.3g}" for s in self.segments
                if not lo < params[f"xs-{s}"] < hi]
        if edge:
            return (f"unphysical: cross slope at an end of the probed range [{self.nodes[0]:g}, {self.nodes[-1]:g}] "
                    f"mm/m ({', '.join(edge)}): the response beyond it is unknown")
        return None

    def reach(self, cases, params):
        zero = {f"xs-{s}": 0.0 for s in self.segments}
        probes = [{**zero, f"xs-{s}": float(v)} for s in self.segments for v in (self.nodes[0], self.nodes[-1])]
        if len(self.segments) > 1:
            probes += [{k: float(v) for k in zero} for v in (self.nodes[0], self.nodes[-1])]
        return probes


class TyreEnveloping(Candidate):
    """The tyre envelops short-wave road differently from the model: its belt's bending stiffness is
    ``probe ** exponent`` times the model's, at the same calibrated vertical stiffness.

    The response is not linear in the factor (a belt twice as stiff changes
    the joints' force peaks by more than one half as stiff does, the other
    way), but nearly quadratic in its logarithm: with the sensitivity runs at
    ``probe`` and ``1 / probe`` (``env-up``, ``env-down``), the prediction at
    ``t = log(factor) / log(probe)`` is ``p + t (S+ - S-) / 2 + t^2 (S+ + S-) / 2``,
    exact at ``t = -1, 0, 1``; ``t`` is fitted exactly (:func:`_quadratic_fit`).
    A fit at an end of the range is rejected: the data ask for more than a
    credible enveloping change.
    """

    name = "tyre_enveloping"
    signature = ("residual at the road's short waves (sett joints, ramp edges), repeatable, outside the span "
                 "of the stiffness and damping re-fit")

    def __init__(self, probe_factor: float, factor_range: Sequence[float]):
        probe = float(probe_factor)
        if not (math.isfinite(probe) and probe > 0 and probe != 1):
            raise ValueError(f"enveloping_probe_factor must be a finite factor > 0 other than 1, got {probe_factor!r}")
        lo, hi = (float(v) for v in factor_range)
        if not 0 < lo < 1 < hi:
            raise ValueError(f"enveloping_factor_range must bracket 1 with positive ends, got {factor_range!r}")
        self.log_probe = math.log(probe)
        self.t_range = tuple(sorted((math.log(lo) / self.log_probe, math.log(hi) / self.log_probe)))

    def _basis(self, case):
        try:
            up, down = (np.asarray(case.meta["sensitivities"][n], dtype=np.float64) for n in ENVELOPING_RUNS)
        except KeyError as err:
            raise ValueError(f"case {case.case_id} has no enveloping sensitivity {err}") from err
        return 0.5 * (up - down), 0.5 * (up + down)

    def fit(self, cases):
        t, se, _ = _quadratic_fit(cases, self._basis, *self.t_range)
        return {"exponent": t, "exponent_se": se}

    def apply(self, case, params):
        a, b = self._basis(case)
        t = float(params["exponent"])
        return case.predicted + t * a + t * t * b

    def check(self, cases, params):
        lo, hi = self.t_range
        t = float(params["exponent"])
        if not lo < t < hi or min(t - lo, hi - t) < 1e-6 * (hi - lo):
            f = math.exp(t * self.log_probe)
            return (f"unphysical: bending stiffness factor {f:.3g} at the edge of "
                    f"[{math.exp(lo * self.log_probe):.3g}, {math.exp(hi * self.log_probe):.3g}]")
        return None

    def reach(self, cases, params):
        return [{"exponent": float(t), "exponent_se": 0.0} for t in self.t_range]

    def factor(self, params) -> tuple[float, float]:
        """The bending-stiffness factor and its standard error."""
        f = math.exp(float(params["exponent"]) * self.log_probe)
        return f, abs(f * self.log_probe * float(params["exponent_se"]))


class AxleMode(Candidate):
    """A structural mode of the trailer's axle: a modal mass ``m`` on a spring to each hub, tuned to ``f``.

    Sensitivity runs simulate the mode at every frequency of a grid
    (``axle_mode_frequencies_Hz``) with two probe masses
    (``axle_mode_probe_masses_kg``). The response is not linear in the mass:
    near the wheel-hop frequency the modal mass and the hub share one
    coupled motion, and its frequencies move with the mass, so at each node
    the response at ``m`` is the parabola through zero and the two probes,
    ``m`` fitted exactly (:func:`_quadratic_fit`, within ``(0, max_mass_kg]``),
    and the node of least squares wins. Its frequency is refined by the
    parabola through the sums of squares of it and its neighbours on log f
    (reported; the prediction is the node's, and the extended model
    re-simulates at the refined frequency). Rejected when the mass ends at a
    limit of its range or the best node is an end of the grid (the mode, if
    any, lies outside it).
    """

    name = "axle_mode"
    signature = "residual ringing at one frequency after the joints and edges, repeatable, in every segment"

    def __init__(self, frequencies_Hz: Sequence[float], probe_masses_kg: Sequence[float], damping_ratio: float,
                 max_mass_kg: float):
        self.frequencies = sorted(float(f) for f in frequencies_Hz)
        if len(self.frequencies) < 3 or self.frequencies[0] <= 0:
            raise ValueError(f"axle_mode_frequencies_Hz: at least three positive frequencies, got {frequencies_Hz!r}")
        self.masses = tuple(sorted(float(m) for m in probe_masses_kg))
        if len(self.masses) != 2 or not 0 < self.masses[0] < self.masses[1]:
            raise ValueError(f"axle_mode_probe_masses_kg: two different masses > 0, got {probe_masses_kg!r}")
        self.zeta, self.max_mass = float(damping_ratio), float(max_mass_kg)

    def _basis(self, case, node: int):
        m1, m2 = self.masses
        try:
            s1, s2 = (np.asarray(case.meta["sensitivities"][mode_run(self.frequencies[node], m)], dtype=np.float64)
                      for m in self.masses)
        except KeyError as err:
            raise ValueError(f"case {case.case_id} has no axle-mode sensitivity {err}") from err
        # S(m) = alpha m + beta m^2 through (0, 0), (m1, S1), (m2, S2).
        d = m1 * m2 * (m2 - m1)
        return (s1 * m2 ** 2 - s2 * m1 ** 2) / d, (s2 * m1 - s1 * m2) / d

    def fit(self, cases):
        fits = [_quadratic_fit(cases, lambda c, j=j: self._basis(c, j), 0.0, self.max_mass)
                for j in range(len(self.frequencies))]
        sse = np.array([f[2] for f in fits])
        j = int(np.argmin(sse))
        logf = np.log(self.frequencies)
        f_ref = self.frequencies[j]
        if 0 < j < len(fits) - 1:
            # Vertex of the parabola through the three sums of squares on log f (kept within the neighbours).
            vertex, a = parabola_vertex(logf[j - 1:j + 2] - logf[j], sse[j - 1:j + 2])
            if a > 0:
                f_ref = float(np.exp(logf[j] + vertex))
        return {"node": float(j), "mass_kg": fits[j][0], "mass_kg_se": fits[j][1], "frequency_Hz": f_ref}

    def apply(self, case, params):
        a, b = self._basis(case, int(params["node"]))
        m = float(params["mass_kg"])
        return case.predicted + m * a + m * m * b

    def check(self, cases, params):
        j, m = int(params["node"]), float(params["mass_kg"])
        if j in (0, len(self.frequencies) - 1):
            return (f"unphysical: the best frequency {self.frequencies[j]:g} Hz is an end of the grid "
                    f"{self.frequencies[0]:g}-{self.frequencies[-1]:g} Hz")
        if not 1e-6 * self.max_mass < m < (1 - 1e-6) * self.max_mass:
            return f"unphysical: modal mass {m:.3g} kg at a limit of (0, {self.max_mass:g}]"
        return None

    def physical(self, params) -> dict:
        return {"frequency_Hz": float(params["frequency_Hz"]),
                "node_frequency_Hz": self.frequencies[int(params["node"])],
                "mass_kg": float(params["mass_kg"]), "mass_kg_se": float(params["mass_kg_se"]),
                "damping_ratio": self.zeta}


class WheelRunout(LinearisedCause):
    """The measured tyre out of round: ``dr(theta) = sum_k a_k cos(k theta) + b_k sin(k theta)``
    against the wheel angle the encoder reads (:mod:`roadtex.vehicle.runout`).

    The sensitivity runs ``ro-<k>-cos`` and ``ro-<k>-sin`` simulate a probe
    run-out against the *simulation's* wheel angle, which starts at 0; a
    measured repeat starts at its own angle, ``theta_m = theta_s + d`` with
    ``d`` the case's ``angle_offset_rad``
    (:func:`~roadtex.diagnosis.vehicle_cases.vehicle_case`). In the
    simulation's angle the repeat's run-out is
    ``(a cos kd + b sin kd) cos k theta_s + (b cos kd - a sin kd) sin k theta_s``,
    so each case's design rotates the two sensitivities by ``k d``; the
    ``a_k, b_k`` are fitted linearly across repeats (which, starting at
    different angles, tell a run-out from a road feature). A case without a
    wheel angle cannot be rotated: the candidate then fails to fit.
    """

    def __init__(self, orders: Sequence[int], probe_mm: float, max_mm: float, min_angle_spread_deg: float = 30.0):
        self.orders = [int(k) for k in orders]
        self.min_spread = float(min_angle_spread_deg)
        params = [f"ro-{k}-{part}" for k in self.orders for part in ("cos", "sin")]
        self.probe = float(probe_mm) * 1e-3
        bound = float(max_mm) * 1e-3 / self.probe
        super().__init__("wheel_runout", params,
                         "residual at wheel orders 1 and 2, its phase following each repeat's wheel angle",
                         bounds={p: (-bound, bound) for p in params})

    def _design(self, case):
        d = case.meta.get("angle_offset_rad")
        if d is None:
            raise ValueError(f"case {case.case_id} has no wheel angle: a run-out cannot be fitted")
        try:
            sens = case.meta["sensitivities"]
            cols = []
            for k in self.orders:
                sc, ss = (np.asarray(sens[f"ro-{k}-{part}"], dtype=np.float64) for part in ("cos", "sin"))
                c, s = math.cos(k * d), math.sin(k * d)
                cols += [c * sc - s * ss, s * sc + c * ss]
        except KeyError as err:
            raise ValueError(f"case {case.case_id} has no run-out sensitivity {err}") from err
        return np.column_stack(cols)

    def check(self, cases, params):
        # Repeats that start at one wheel angle see a run-out where they see the road: the fit is then
        # a road feature over less than a turn, not a tyre. Spread: 2 arccos of the mean resultant of
        # the start angles (for two repeats, their difference).
        d = np.array([c.meta.get("angle_offset_rad") for c in cases], dtype=np.float64)
        spread = math.degrees(2 * math.acos(min(1.0, abs(np.mean(np.exp(1j * d)))))) if d.size else 0.0
        if not spread >= self.min_spread:
            return (f"the training repeats start within {spread:.3g} deg of one wheel angle (needs "
                    f"{self.min_spread:g}): a run-out is not told from a road feature")
        return super().check(cases, params)

    def physical(self, params) -> dict:
        # The extension lists orders from 1: an order not fitted stays round.
        out = {"coefficients_m": [[0.0, 0.0] for _ in range(max(self.orders))]}
        for k in self.orders:
            a, b = params[f"ro-{k}-cos"] * self.probe, params[f"ro-{k}-sin"] * self.probe
            sa, sb = params[f"ro-{k}-cos_se"] * self.probe, params[f"ro-{k}-sin_se"] * self.probe
            amp = math.hypot(a, b)
            out[f"order{k}_mm"] = amp * 1e3
            out[f"order{k}_mm_se"] = (math.hypot(a * sa, b * sb) / amp if amp > 0 else math.hypot(sa, sb)) * 1e3
            out[f"phase{k}_deg"] = math.degrees(math.atan2(b, a)) % 360.0
            out["coefficients_m"][k - 1] = [a, b]
        return out


def _enveloping(cfg) -> TyreEnveloping:
    return TyreEnveloping(cfg["enveloping_probe_factor"], cfg["enveloping_factor_range"])


def _wheel_runout(cfg) -> WheelRunout:
    return WheelRunout(cfg["runout_orders"], cfg["runout_probe_mm"], cfg["runout_max_mm"],
                       cfg["runout_min_angle_spread_deg"])


def _axle_mode(cfg) -> AxleMode:
    return AxleMode(cfg["axle_mode_frequencies_Hz"], cfg["axle_mode_probe_masses_kg"], cfg["axle_mode_damping_ratio"],
                    cfg["axle_mode_max_mass_kg"])


def _bounds(value_range, probe: float, base: float = 1.0) -> tuple[float, float]:
    """Coefficient range of ``value = base + a (probe - base)`` for a value in ``value_range``."""
    lo, hi = value_range
    d = float(probe) - base
    return tuple(sorted(((lo - base) / d, (hi - base) / d)))


def macro_candidates(cfg: Mapping, segments: Sequence[Mapping],
                     profile_segments: Sequence[Mapping] | None = None,
                     channel: str | None = None, runs: Mapping[str, dict] | None = None
                     ) -> tuple[list, LinearisedRefit]:
    """The named candidates and the baseline re-fit of the macro diagnosis.

    ``profile_segments`` limits the profile candidates to those segments (the
    ones every run covers whole); default all. ``channel``: the channel
    diagnosed (it gets a cross-talk candidate from every other configured
    source channel). ``runs``: :func:`sensitivity_runs` of these, if already at hand.
    """
    runs = sensitivity_runs(cfg, segments) if runs is None else runs
    prof = list(segments if profile_segments is None else profile_segments)
    baseline = _tyre_refit(cfg, runs)
    cands = [Gain(ratio=float(cfg["gain_segment_ratio"]))]
    cands += [Crosstalk(src, float(cfg["crosstalk_max"]), float(cfg["gain_segment_ratio"]))
              for src in cfg["crosstalk_sources"] if src != channel]
    cands += [_friction_candidate(cfg, surface) for surface in cfg["friction_surfaces"]]
    # A term's height stays within the configured amplitude: a larger fit is not a hand-made ramp.
    a_max = float(cfg["profile_max_amplitude_mm"]) / float(cfg["profile_probe_mm"])
    for surface in cfg["profile_surfaces"]:
        names = [n for s in _profile_segments(cfg, prof) if s["surface"] == surface
                 for n in runs if n.startswith(f"h-{s['name']}-")]
        if names:
            cands.append(LinearisedCause(f"segment_profile[{surface}]", names,
                                         "residual confined to a modelled segment, broadband, repeatable", surface,
                                         bounds={n: (-a_max, a_max) for n in names}))
    for surface in cfg.get("cross_slope_surfaces") or []:
        names = [s["name"] for s in _cross_slope_segments(cfg, prof) if s["surface"] == surface]
        if names:
            cands.append(SegmentCrossSlope(surface, names, cfg["cross_slope_probes_mm_per_m"]))
    if cfg.get("axle_mode_frequencies_Hz"):
        cands.append(_axle_mode(cfg))
    if cfg.get("runout_orders"):
        cands.append(_wheel_runout(cfg))
    if all(n in runs for n in ENVELOPING_RUNS):
        cands.append(_enveloping(cfg))
    return cands, baseline


def macro_cases(measured: Sequence[tuple[pd.DataFrame, Mapping]], baseline: tuple[pd.DataFrame, Mapping],
                sensitivities: Mapping[str, pd.DataFrame], channel: str, training_repeats: int,
                comparison: Mapping, cross_channels=()) -> list[Case]:
    """One case per measured repeat for ``channel``; repeats ``<= training_repeats`` train.

    ``cross_channels``: other channels whose simulated signals each case
    carries (for the cross-talk candidates: the transducer leaking one
    channel into another).
    """
    sim, sim_meta = baseline
    cases = []
    for series, meta in measured:
        rep = int(meta["repeat"])
        cases.append(vehicle_case(f"{meta['measurement']}:{channel}", series, meta, sim, sim_meta, channel,
                                  training=rep <= training_repeats, step_m=float(comparison["step_mm"]) * 1e-3,
                                  max_shift_m=float(comparison["max_shift_mm"]) * 1e-3,
                                  exclude_start_m=float(comparison["exclude_start_m"]),
                                  sensitivities=sensitivities, cross_channels=cross_channels))
        cases[-1].meta["repeat"] = rep
    if sum(not c.training for c in cases) < 2 or not any(c.training for c in cases):
        raise ValueError(f"the macro diagnosis needs training repeats and at least two held-out repeats: "
                         f"{len(cases)} repeats with training_repeats={training_repeats}")
    return cases


def _physical(verdict: Mapping, cfg: Mapping, runs: Mapping[str, dict], segments) -> dict:
    """A verdict's coefficients in physical units (factor, mu, heights)."""
    p = verdict["params"]
    name = verdict["name"]
    out = {}
    if name == "baseline_refit":
        for run, ext in runs.items():
            if run in p:
                (param, factor), = ext["tyre_factors"].items()
                out[param] = {"factor": 1.0 + p[run] * (factor - 1.0),
                              "factor_se": abs(p[f"{run}_se"] * (factor - 1.0))}
    elif name.startswith("surface_friction["):
        surface = name[len("surface_friction["):-1]
        run = f"mu-{surface}"
        d = float(cfg["friction_probe_mu"]) - DEFAULT_MU
        out["mu"] = DEFAULT_MU + p[run] * d
        out["mu_se"] = abs(p[f"{run}_se"] * d)
    elif name.startswith("segment_profile["):
        surface = name[len("segment_profile["):-1]
        probe = float(cfg["profile_probe_mm"]) * 1e-3
        coeffs, mean_square, length = {}, 0.0, 0.0
        for seg in _profile_segments(cfg, segments):
            if seg["surface"] != surface:
                continue
            a = [p.get(f"h-{seg['name']}-{k}", 0.0) * probe for k in range(1, int(cfg["profile_terms"]) + 1)]
            coeffs[seg["name"]] = a
            # Half-sines are orthogonal on a segment: its mean square is sum a_k^2 / 2; segments weigh by length.
            seg_len = float(seg["x_end_m"]) - float(seg["x_start_m"])
            mean_square += seg_len * 0.5 * sum(v * v for v in a)
            length += seg_len
        out["coefficients_m"] = coeffs
        out["rms_mm"] = math.sqrt(mean_square / length) * 1e3 if length > 0 else float("nan")
    elif name.startswith(_CROSS_PREFIX):
        slopes = {k[3:]: v for k, v in p.items() if k.startswith("xs-") and not k.endswith("_se")}
        out["slopes_mm_per_m"] = slopes
        out["slopes_se_mm_per_m"] = {k: p[f"xs-{k}_se"] for k in slopes}
        out["slopes_m_per_m"] = {k: [v * 1e-3] * 2 for k, v in slopes.items()}
        vals = list(slopes.values())
        # Two sizes: the signed mean (one shim under every ramp) and the rms (ramps leaning opposite ways).
        out["mean_slope_mm_per_m"] = sum(vals) / len(vals) if vals else float("nan")
        out["rms_mm_per_m"] = math.sqrt(sum(v * v for v in vals) / len(vals)) if vals else float("nan")
    elif name == "tyre_enveloping":
        f, se = _enveloping(cfg).factor(p)
        out = {"parameter": ENVELOPING_PARAMETER, "factor": f, "factor_se": se,
               "bending_length_factor": f ** 0.25}
    elif name == "axle_mode":
        out = _axle_mode(cfg).physical(p)
    elif name == "wheel_runout":
        out = _wheel_runout(cfg).physical(p)
    elif name == "sensor_gain":
        out = {"gain": p["gain"], "gain_se": p["gain_se"]}
    elif name.startswith("crosstalk["):
        out = {"source": name[len("crosstalk["):-1], "coefficient": p["coefficient"],
               "coefficient_se": p["coefficient_se"]}
    return out


def _covered(cases, segments, cfg):
    """The segments whose height profile (and cross slope) every case sees whole, and the names of those
    it does not.

    A run that ends part-way down a ramp leaves the half-sine terms of that
    ramp (and its cross slope) without the data that tells them apart: their fit is noise.
    """
    lo = max(float(c.meta["distance_m"][0]) for c in cases)
    hi = min(float(c.meta["distance_m"][-1]) for c in cases)
    profiled = {s["name"] for s in _profile_segments(cfg, segments) + _cross_slope_segments(cfg, segments)}
    keep, dropped = [], []
    for s in segments:
        if s["name"] in profiled and not (float(s["x_start_m"]) >= lo and float(s["x_end_m"]) <= hi):
            dropped.append(s["name"])
        else:
            keep.append(s)
    return keep, dropped


def _reported(res: dict, cases, cfg: Mapping, runs: Mapping[str, dict], segments) -> dict:
    """A channel's diagnosis with every verdict's physical parameters and the cases it judged."""
    for v in res["rounds"]:
        v["physical"] = _physical(v, cfg, runs, segments) if v["params"] else {}
    # An accepted verdict is its round's verdict: the same physical parameters.
    by_round = {(v["round"], v["name"]): v["physical"] for v in res["rounds"]}
    for v in res["accepted"]:
        v["physical"] = by_round[(v["round"], v["name"])]
    res["cases"] = [{"case": c.case_id, "repeat": c.meta["repeat"], "training": c.training,
                     "offset_mm": c.meta["offset_m"] * 1e3} for c in cases]
    return res


def run_macro_diagnosis(measured, baseline, sensitivities: Mapping[str, pd.DataFrame], segments, cfg: Mapping,
                        comparison: Mapping, *, z: float, min_gain_pct: float, max_causes: int,
                        skid: Mapping | None = None) -> dict:
    """The diagnosis of every configured channel (see the module notes).

    ``skid``: locked-wheel repeats, ``{"measured": [(series, meta), ...],
    "baseline": (series, meta), "sensitivities": {name: series}}`` with the
    runs of :func:`skid_runs`, all with the wheels locked; their channel
    :data:`SKID_CHANNEL` is diagnosed after the others.

    Returns
    -------
    dict
        ``channels``: per channel the :func:`~roadtex.diagnosis.engine.diagnose`
        result with each accepted cause's ``physical`` parameters;
        ``extension``: the extended model (:func:`extended_model`);
        ``sensor_gains``: accepted gains per channel; ``sensor_crosstalk``:
        accepted leaks (target -> {source: coefficient}); ``training_repeats``,
        ``profile_channel`` and ``cross_slope_channel`` (None without a
        cross-slope candidate) as configured; ``uncovered_segments``:
        modelled segments the runs do not cover whole (no profile or cross-slope candidate).
    """
    runs = sensitivity_runs(cfg, segments)
    missing = set(runs) - set(sensitivities)
    if missing:
        raise ValueError(f"sensitivity runs missing: {sorted(missing)}")
    out = {"channels": {}, "training_repeats": int(cfg["training_repeats"]), "profile_channel": cfg["profile_channel"]}
    pc = cfg["profile_channel"]
    xc = cfg.get("cross_slope_channel") if _cross_slope_on(cfg) else None
    out["cross_slope_channel"] = xc
    channels = list(cfg["channels"])
    for channel in channels:
        if channel not in CHANNELS:
            raise ValueError(f"diagnosis.macro.channels: {channel!r} is not one of {CHANNELS}")
    # The channel that sees roll goes first, where the cross slope is fitted: a lean also moves the
    # tread's edges up and down, which the profile on Fz would otherwise take for waviness. Then the
    # channel that sees heights: a road profile or a tyre re-fit is fitted there. Each is judged on
    # the channels after it as it is (one road, one tyre).
    first = ([xc] if xc and xc != pc else []) + [pc]
    order = [c for c in first if c in channels] + [c for c in channels if c not in first]
    fitted = {}
    results = {}
    for channel in order:
        cases = macro_cases(measured, baseline, sensitivities, channel, int(cfg["training_repeats"]), comparison,
                            cross_channels=cfg["crosstalk_sources"])
        if "uncovered_segments" not in out:
            # Every channel's cases share one grid per repeat: coverage is the same for all.
            usable, out["uncovered_segments"] = _covered(cases, segments, cfg)
        cands, base = macro_candidates(cfg, segments, profile_segments=usable, channel=channel, runs=runs)
        kept = []
        for c in cands:
            owner = _fitted_on(c.name, cfg)
            if owner is None or owner == channel:
                kept.append(c)
            elif c.name in fitted:
                kept.append(Fixed(c, fitted[c.name], f"fitted on {owner}"))
        if channel != pc:
            base.acceptable = False
        res = diagnose(cases, kept, base, z=z, min_gain_pct=min_gain_pct, max_causes=max_causes)
        fitted.update({v["name"]: v["params"] for v in res["accepted"] if _fitted_on(v["name"], cfg) == channel})
        results[channel] = _reported(res, cases, cfg, runs, usable)
    out["channels"] = {c: results[c] for c in channels}
    if skid is not None:
        _check_brakes(measured, skid)
        runs_skid = skid_runs(cfg, segments)
        missing = set(runs_skid) - set(skid["sensitivities"])
        if missing:
            raise ValueError(f"locked-wheel sensitivity runs missing: {sorted(missing)}")
        cases = _skid_cases(skid, cfg, comparison, *_sensor_corrections(out["channels"]))
        cands, base = _skid_candidates(cfg, runs_skid)
        res = diagnose(cases, cands, base, z=z, min_gain_pct=min_gain_pct, max_causes=max_causes)
        out["channels"][SKID_CHANNEL] = _reported(res, cases, cfg, runs_skid, segments)
    out["extension"], out["sensor_gains"], out["sensor_crosstalk"] = extended_model(out["channels"], cfg)
    return out


def _sensor_corrections(channels: Mapping[str, Mapping]) -> tuple[dict, dict]:
    """The accepted sensor gains per channel and cross-talk (``target -> {source: coefficient}``)."""
    gains, crosstalk = {}, {}
    for channel, res in channels.items():
        for v in res["accepted"]:
            if v["name"] == "sensor_gain":
                gains[channel] = v["physical"]["gain"]
            elif v["name"].startswith("crosstalk["):
                phys = v["physical"]
                crosstalk.setdefault(channel, {})[phys["source"]] = phys["coefficient"]
    return gains, crosstalk


def extended_model(channels: Mapping[str, Mapping], cfg: Mapping) -> tuple[dict, dict, dict]:
    """The extended model of the accepted causes, the accepted sensor gains per channel and the
    accepted cross-talk (``target -> {source: coefficient}``).

    Geometry and the tyre re-fit come from the channel that sees heights
    (``cfg["profile_channel"]``), a cross slope from the channel that sees
    roll (``cfg["cross_slope_channel"]``); a surface's friction from the skid channel
    when accepted there (a sliding tyre measures it directly; Eq. 22 gains of
    different channels are not comparable), else from the channel where its
    cause gained most; a sensor gain belongs to its own channel. Each
    accepted verdict is marked ``used_in_extension`` (a profile or re-fit
    accepted on another channel is evidence, not part of the model).
    """
    ext = {"tyre_factors": {}, "surface_mu": {}, "segment_harmonics": {}, "segment_cross_slope": {}, "axle_mode": {},
           "wheel_runout": []}
    best_mu = {}
    for channel, res in channels.items():
        for v in res["accepted"]:
            name, phys = v["name"], v["physical"]
            v["used_in_extension"] = True
            if name == "sensor_gain" or name.startswith("crosstalk["):
                continue  # the transducer's own: _sensor_corrections
            if name.startswith("surface_friction["):
                surface = name[len("surface_friction["):-1]
                # The skid channel ranks above any free-rolling one, then the larger gain.
                rank = (channel == SKID_CHANNEL, v["mean_gain_pct"])
                if surface not in best_mu or rank > best_mu[surface][0]:
                    if surface in best_mu:
                        best_mu[surface][2]["used_in_extension"] = False
                    best_mu[surface] = (rank, phys["mu"], v)
                else:
                    v["used_in_extension"] = False
            elif channel == (_fitted_on(name, cfg) or cfg["profile_channel"]):
                if name.startswith(_CROSS_PREFIX):
                    ext["segment_cross_slope"].update(phys["slopes_m_per_m"])
                elif name == "baseline_refit":
                    ext["tyre_factors"].update({k: d["factor"] for k, d in phys.items()})
                elif name == "tyre_enveloping":
                    ext["tyre_factors"][phys["parameter"]] = phys["factor"]
                elif name == "wheel_runout":
                    ext["wheel_runout"] = phys["coefficients_m"]
                elif name == "axle_mode":
                    ext["axle_mode"] = {"frequency_Hz": phys["frequency_Hz"], "mass_kg": phys["mass_kg"],
                                        "damping_ratio": phys["damping_ratio"]}
                elif name.startswith("segment_profile["):
                    ext["segment_harmonics"].update(phys["coefficients_m"])
            else:
                # Geometry and the tyre come from the channel each is fitted on; here only evidence.
                v["used_in_extension"] = False
    ext["surface_mu"] = {s: mu for s, (_, mu, _) in best_mu.items()}
    return (ext, *_sensor_corrections(channels))


def apply_sensor_gains(series: pd.DataFrame, wheel: str, gains: Mapping[str, float],
                       crosstalk: Mapping[str, Mapping[str, float]] | None = None) -> pd.DataFrame:
    """The series as the transducer would log it: ``<wheel>_<channel>`` plus its accepted cross-talk
    from the other channels' loads, times its accepted gain."""
    if not gains and not crosstalk:
        return series
    out = series.copy()
    for target, sources in (crosstalk or {}).items():
        for source, k in sources.items():
            for ch in (target, source):
                if f"{wheel}_{ch}" not in series.columns:
                    raise ValueError(f"cross-talk {source} -> {target}: the series has no column {wheel}_{ch!r}")
            out[f"{wheel}_{target}"] = out[f"{wheel}_{target}"] + float(k) * series[f"{wheel}_{source}"]
    for channel, g in gains.items():
        col = f"{wheel}_{channel}"
        if col not in out.columns:
            raise ValueError(f"sensor gain for {channel!r}: the series has no column {col!r}")
        out[col] = out[col] * float(g)
    return out


def _plain(obj):
    """JSON-ready: numpy scalars and arrays to Python, NaN and infinities to None."""
    if isinstance(obj, Mapping):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def report_json(report: Mapping) -> str:
    """The report as strict JSON (NaN written as null)."""
    return json.dumps(_plain(report), indent=1, sort_keys=True, allow_nan=False)


REPORT_KEYS = ("channels", "extension", "sensor_gains", "sensor_crosstalk", "training_repeats")


def read_report(path) -> dict:
    """A macro diagnosis report (``results/diagnosis/macro.json``), its top-level keys checked."""
    from roadtex.tables.records import read_json_records

    report = read_json_records([path], REPORT_KEYS, "macro diagnosis report")[0]
    gains = report["sensor_gains"]
    if not isinstance(gains, dict) or not all(isinstance(g, (int, float)) and math.isfinite(g) and g > 0
                                              for g in gains.values()):
        raise InputError(path, "sensor_gains", f"a mapping of channel to a finite gain > 0, got {gains!r}")
    xt = report["sensor_crosstalk"]
    if not isinstance(xt, dict) or not all(isinstance(v, dict) and all(
            isinstance(k, (int, float)) and math.isfinite(k) for k in v.values()) for v in xt.values()):
        raise InputError(path, "sensor_crosstalk", f"a mapping target -> {{source: finite coefficient}}, got {xt!r}")
    if not isinstance(report["extension"], dict):
        raise InputError(path, "extension", "a mapping (tyre_factors, surface_mu, segment_harmonics, "
                         "segment_cross_slope, axle_mode, wheel_runout)")
    return report
