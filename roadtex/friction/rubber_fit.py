"""The tread rubber from the bench: loop damping per speed, the thesis's Zener and a broad Prony fit.

The hysteresis test (thesis section 3.1.2) gives one damping coefficient per
CNC speed, ``c = dF(x = 0) / (2 v)``
(:func:`roadtex.friction.rubber.damping_from_loop`). Two rubber models are
built from it:

``zener`` (the thesis's method)
    ``eta = c (h - d) / A(d)`` is the shear viscosity of the compressed block
    (``A`` from the imprint at the test's compression); the thesis's
    ``tau = eta / E_m`` (section 1.1.3) needs the viscosity that goes with a
    Young's modulus, the tensile (Trouton) viscosity ``2 (1 + nu) eta``
    (three times the shear one for rubber), and the arm's modulus
    ``E_m - E_e``: ``tau = 2 (1 + nu) eta / (E_m - E_e)``. With it the
    element's own loop damping is that speed's ``c`` (tested); with the
    shear viscosity it would be a third of it. One element per speed, with
    the configured ``E_m`` and ``E_e`` (thesis: 10 GPa, 10 MPa).
``prony`` (the multi-element alternative)
    A broad Prony series (:meth:`~roadtex.friction.rubber.Prony.broad`)
    between the same moduli, power-law spectrum, plus a rate-independent loop
    opening ``2 F_f`` (micro-slip at the bonded edges, a Jenkins element,
    which reads as a damping ``F_f / v``). Fitted by least squares on
    ``ln c`` over all speeds with the closed-form loop damping of the model
    (:func:`roadtex.friction.rubber.loop_damping_N_s_m`): the spectrum's
    position (``log10 tau_min``), its breadth (``decades``: with the moduli
    fixed it sets the slope ``m = ln(E_g / E_r) / (decades ln 10)``, hence
    ``tan delta ~ tan(m pi / 2)`` and ``c ~ v^(m - 1)``) and ``F_f``. The
    breadth and ``F_f`` trade against each other (both bend ``c(v)``); the
    record keeps the standard errors and the viscoelastic share of the
    damping per speed. Only the viscoelastic part enters the estimate.

A single Zener element is far too sharp for a tread compound (its loss
tangent peaks at about 16 with the thesis's moduli): the rubber figure
compares the two models' loop damping with the measured one and their loss
tangents over the friction band.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd
from scipy import optimize

from roadtex.friction.rubber import (
    THESIS_E_E_PA,
    THESIS_E_M_PA,
    Prony,
    Zener,
    damping_from_loop,
    loop_damping_N_s_m,
    relaxation_time_s,
    shear_factor_m,
    viscosity_Pa_s,
)
from roadtex.params import from_mapping

__all__ = ["DAMPING_COLUMNS", "RUBBER_MODELS", "RubberFitParams", "contact_area_at", "damping_table", "fit_rubber",
           "rubber_for_speed"]

#: Columns of :func:`damping_table`.
DAMPING_COLUMNS = ("speed_m_min", "speed_m_s", "damping_N_s_per_m", "viscosity_Pa_s", "tau_zener_s",
                   "fz_mean_N", "n_cycles")
RUBBER_MODELS = ("zener", "prony")
# Range of the Prony spectrum's shortest relaxation time, log10 s: from far below any
# molecular time (1e-15 s) to far above the test's periods (1e5 s); a fit that ends on
# either bound is flagged in the record (at_bounds).
_LOG10_TAU_MIN_BOUNDS = (-15.0, 5.0)
# Speeds of a rubber record match a requested speed to this relative tolerance
# (7 m/min may arrive as 7, 7.0 or 0.11666... * 60).
_SPEED_RTOL = 1e-6


@dataclasses.dataclass(frozen=True)
class RubberFitParams:
    """Moduli and shape of the two rubber models (config ``friction.rubber``).

    Attributes
    ----------
    E_glassy_Pa, E_rubbery_Pa : float
        ``E_m`` and ``E_e`` of the thesis (10 GPa, 10 MPa, after Persson).
    prony_decades : float
        Starting breadth ``log10(tau_max / tau_min)`` of the broad Prony
        series (6 gives ``tan delta`` near 1 between the thesis's moduli); it
        is fitted within ``prony_decades_bounds``.
    prony_decades_bounds : tuple of float
        Range of the fitted breadth (2 to 14 decades: ``tan delta`` from
        about 20 down to 0.35 with the thesis's moduli).
    prony_branches_per_decade : float
        Maxwell branches per decade of the widest allowed spectrum (two keep
        the ripple small); every breadth uses that many branches.
    poisson_ratio : float
        Of the rubber (0.5, incompressible).
    """

    E_glassy_Pa: float = THESIS_E_M_PA
    E_rubbery_Pa: float = THESIS_E_E_PA
    prony_decades: float = 6.0
    prony_decades_bounds: tuple = (2.0, 14.0)
    prony_branches_per_decade: float = 2.0
    poisson_ratio: float = 0.5

    def __post_init__(self):
        if not (self.E_glassy_Pa > self.E_rubbery_Pa > 0):
            raise ValueError(f"rubber fit needs E_glassy_Pa > E_rubbery_Pa > 0, got {self.E_glassy_Pa!r}, "
                             f"{self.E_rubbery_Pa!r}")
        if not (math.isfinite(self.prony_decades) and self.prony_decades > 0):
            raise ValueError(f"rubber fit prony_decades must be positive, got {self.prony_decades!r}")
        lo, hi = (float(b) for b in self.prony_decades_bounds)
        if not (0 < lo <= self.prony_decades <= hi):
            raise ValueError(f"rubber fit needs 0 < prony_decades_bounds[0] <= prony_decades <= "
                             f"prony_decades_bounds[1], got {self.prony_decades!r} in {self.prony_decades_bounds!r}")
        object.__setattr__(self, "prony_decades_bounds", (lo, hi))
        if not (math.isfinite(self.prony_branches_per_decade) and self.prony_branches_per_decade >= 1):
            raise ValueError(f"rubber fit prony_branches_per_decade must be >= 1, got "
                             f"{self.prony_branches_per_decade!r}")
        if not 0 <= self.poisson_ratio <= 0.5:
            raise ValueError(f"rubber fit poisson_ratio must lie in [0, 0.5], got {self.poisson_ratio!r}")

    @classmethod
    def from_config(cls, config: Mapping) -> RubberFitParams:
        config = dict(config)
        if isinstance(config.get("prony_decades_bounds"), list):
            config["prony_decades_bounds"] = tuple(config["prony_decades_bounds"])
        return from_mapping(cls, config, "friction.rubber")

    def prony(self, log10_tau_min_s: float, decades: float | None = None) -> Prony:
        """The broad series from ``10^log10_tau_min_s`` over ``decades`` (default :attr:`prony_decades`)."""
        decades = self.prony_decades if decades is None else float(decades)
        # One branch count for every breadth (enough for the widest): a count that jumped
        # with the breadth would make the fitted damping discontinuous in it.
        n = max(2, int(math.ceil(self.prony_branches_per_decade * self.prony_decades_bounds[1])) + 1)
        return Prony.broad(self.E_glassy_Pa, self.E_rubbery_Pa, 10.0 ** log10_tau_min_s,
                           10.0 ** (log10_tau_min_s + decades), n)


def contact_area_at(areas: pd.DataFrame, displacement_mm: float) -> float:
    """Imprint contact area at a displacement, m^2, linear between measured displacements.

    ``areas`` has ``displacement_mm`` and ``contact_area_m2``. Outside the
    measured range there is no honest value: ValueError.
    """
    d = areas["displacement_mm"].to_numpy(dtype=float)
    a = areas["contact_area_m2"].to_numpy(dtype=float)
    order = np.argsort(d)
    d, a = d[order], a[order]
    tol = 1e-9 * max(1.0, abs(displacement_mm))
    if not (d[0] - tol <= displacement_mm <= d[-1] + tol):
        raise ValueError(f"no imprint covers a displacement of {displacement_mm:g} mm (imprints at "
                         f"{', '.join(f'{v:g}' for v in d)} mm)")
    return float(np.interp(displacement_mm, d, a))


def damping_table(logs: Sequence, thickness_m: float, compression_m: float, contact_area_m2: float,
                  params: RubberFitParams = RubberFitParams()) -> pd.DataFrame:
    """Damping, viscosity and the thesis's Zener relaxation time per speed.

    Parameters
    ----------
    logs : sequence of (DataFrame, float)
        Hysteresis logs (:func:`~roadtex.friction.rubber.read_hysteresis_log`)
        with their CNC speed in m/min.
    thickness_m, compression_m : float
        Uncompressed block thickness and the test's compression.
    contact_area_m2 : float
        Contact area at the compression (imprint).
    params : RubberFitParams
        The moduli and Poisson ratio of the Zener's relaxation time.

    Returns
    -------
    DataFrame
        :data:`DAMPING_COLUMNS`, speeds ascending; ``viscosity_Pa_s`` is the
        shear viscosity, ``tau_zener_s = 2 (1 + nu) eta / (E_m - E_e)``.
    """
    rows = []
    for df, speed_m_min in logs:
        v = float(speed_m_min) / 60.0
        c = damping_from_loop(df["x_m"].to_numpy(), df["fx_N"].to_numpy(), v)
        eta = viscosity_Pa_s(c, thickness_m - compression_m, contact_area_m2)
        tensile = 2.0 * (1.0 + params.poisson_ratio) * eta
        tau = relaxation_time_s(tensile, params.E_glassy_Pa - params.E_rubbery_Pa)
        rows.append({"speed_m_min": float(speed_m_min), "speed_m_s": v, "damping_N_s_per_m": float(c),
                     "viscosity_Pa_s": float(eta), "tau_zener_s": float(tau),
                     "fz_mean_N": float(df["fz_N"].mean()), "n_cycles": int(_cycles(df["x_m"].to_numpy()))})
    if not rows:
        raise ValueError("no hysteresis logs: the rubber needs at least one loop")
    out = pd.DataFrame(rows, columns=list(DAMPING_COLUMNS)).sort_values("speed_m_min", ignore_index=True)
    if out["speed_m_min"].duplicated().any():
        raise ValueError(f"two hysteresis logs at one speed: {out['speed_m_min'].tolist()}")
    return out


def _cycles(x: np.ndarray) -> int:
    up = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    return max(len(up) - 1, 0)


def fit_rubber(damping: pd.DataFrame, amplitude_m: float, thickness_m: float, compression_m: float,
               contact_area_m2: float, motion: str, params: RubberFitParams = RubberFitParams()) -> dict:
    """Both rubber models from the damping per speed (JSON-serialisable record).

    Parameters
    ----------
    damping : DataFrame
        :func:`damping_table`.
    amplitude_m, thickness_m, compression_m, contact_area_m2 : float
        The test's stroke half-range, block thickness, compression and the
        contact area at that compression.
    motion : {"triangular", "sinusoidal"}
    params : RubberFitParams

    Returns
    -------
    dict
        ``zener``: moduli, ``tau_s`` per speed and each element's own loop
        damping; ``prony``: the fitted ``log10_tau_min_s``, ``decades`` and
        ``friction_force_N`` with standard errors (NaN with three speeds or
        fewer), the parameters at a bound, the Prony parameters, the rms of
        ``ln c`` residuals, the model's loop damping and its viscoelastic
        share per speed; ``test``: the geometry used.
    """
    v = damping["speed_m_s"].to_numpy(dtype=float)
    c = damping["damping_N_s_per_m"].to_numpy(dtype=float)
    if np.any(~np.isfinite(c)) or np.any(c <= 0):
        raise ValueError(f"loop damping must be positive at every speed, got {c.tolist()} N s/m")
    k_per_E = shear_factor_m(contact_area_m2, thickness_m, compression_m, params.poisson_ratio)

    def model(theta):
        visc = np.atleast_1d(loop_damping_N_s_m(params.prony(theta[0], theta[1]), k_per_E, amplitude_m, v, motion))
        return visc + max(theta[2], 0.0) / v, visc

    def residual(theta):
        return np.log(model(theta)[0]) - np.log(c)

    # Starts: the spectrum placed so the loop's frequencies (v / A) sit inside it, at
    # three positions and two breadths (ln c is not convex in them), F_f at half the
    # smallest rate-independent opening the data allow.
    lo_d, hi_d = params.prony_decades_bounds
    omega_mid = math.sqrt(v.min() * v.max()) / amplitude_m
    f0 = 0.5 * float(np.min(c * v))
    best = None
    for decades in sorted({params.prony_decades, min(hi_d, 2.0 * params.prony_decades)}):
        for shift in (-0.25, 0.0, 0.25):
            x0 = [-math.log10(omega_mid) - (0.5 + shift) * decades, decades, f0]
            res = optimize.least_squares(residual, x0, bounds=([_LOG10_TAU_MIN_BOUNDS[0], lo_d, 0.0],
                                                                    [_LOG10_TAU_MIN_BOUNDS[1], hi_d, np.inf]),
                                         x_scale=[1.0, 1.0, max(f0, 1e-6)])
            if best is None or res.cost < best.cost:
                best = res
    theta = best.x
    n_free = 3
    se = [float("nan")] * n_free
    if v.size > n_free:
        s2 = 2.0 * best.cost / (v.size - n_free)
        try:
            cov = np.linalg.inv(best.jac.T @ best.jac) * s2
            se = [float(math.sqrt(max(cov[i, i], 0.0))) for i in range(n_free)]
        except np.linalg.LinAlgError:
            pass
    total, visc = model(theta)
    prony = params.prony(float(theta[0]), float(theta[1]))
    taus = damping["tau_zener_s"].to_numpy(dtype=float)
    zener = {"E_m_Pa": params.E_glassy_Pa, "E_e_Pa": params.E_rubbery_Pa,
             "tau_s_by_speed": {f"{s:g}": float(t) for s, t in zip(damping["speed_m_min"], taus)},
             "loop_damping_N_s_per_m": [float(loop_damping_N_s_m(
                 Zener(params.E_rubbery_Pa, params.E_glassy_Pa, float(t)), k_per_E, amplitude_m, float(vi), motion))
                 for t, vi in zip(taus, v)]}
    return {
        "zener": zener,
        "prony": {
            "log10_tau_min_s": float(theta[0]), "log10_tau_min_s_se": se[0],
            "decades": float(theta[1]), "decades_se": se[1],
            "friction_force_N": float(theta[2]), "friction_force_N_se": se[2],
            "at_bounds": [name for name, val, (lo, hi) in
                          (("log10_tau_min_s", theta[0], _LOG10_TAU_MIN_BOUNDS),
                           ("decades", theta[1], params.prony_decades_bounds), ("friction_force_N", theta[2], (0, None)))
                          if math.isclose(val, lo, abs_tol=1e-6) or (hi is not None and math.isclose(val, hi))],
            "rms_log_residual": float(np.sqrt(np.mean(residual(theta) ** 2))),
            "viscoelastic_share": [float(x) for x in visc / total],
            "config": {"E_glassy_Pa": params.E_glassy_Pa, "E_rubbery_Pa": params.E_rubbery_Pa,
                       "tau_min_s": 10.0 ** float(theta[0]),
                       "tau_max_s": 10.0 ** (float(theta[0]) + float(theta[1])), "n": len(prony.E_k_Pa)},
            "E_inf_Pa": prony.E_inf_Pa, "E_k_Pa": list(prony.E_k_Pa), "tau_k_s": list(prony.tau_k_s),
            "loop_damping_N_s_per_m": [float(x) for x in total],
            "viscoelastic_damping_N_s_per_m": [float(x) for x in visc],
        },
        "test": {"amplitude_m": float(amplitude_m), "thickness_m": float(thickness_m),
                 "compression_m": float(compression_m), "contact_area_m2": float(contact_area_m2),
                 "shear_factor_m": k_per_E, "motion": motion, "speeds_m_min": damping["speed_m_min"].tolist()},
        "params": dataclasses.asdict(params),
    }


def rubber_for_speed(record: Mapping, model: str, speed_m_min: float):
    """The rubber the estimate uses at a speed: ``(model name, rubber_params mapping)``.

    ``zener`` takes the element of that speed's loop, log-log interpolated
    between tested speeds (ValueError outside them); ``prony`` the fitted
    series.
    """
    if model not in RUBBER_MODELS:
        raise ValueError(f"rubber model must be one of {RUBBER_MODELS}, got {model!r}")
    if model == "prony":
        p = record["prony"]
        return "prony", {"E_inf_Pa": p["E_inf_Pa"], "E_k_Pa": list(p["E_k_Pa"]), "tau_k_s": list(p["tau_k_s"])}
    z = record["zener"]
    speeds = np.array([float(k) for k in z["tau_s_by_speed"]])
    taus = np.array([float(t) for t in z["tau_s_by_speed"].values()])
    order = np.argsort(speeds)
    speeds, taus = speeds[order], taus[order]
    v = float(speed_m_min)
    if not (speeds[0] * (1 - _SPEED_RTOL) <= v <= speeds[-1] * (1 + _SPEED_RTOL)):
        raise ValueError(f"the hysteresis test ran at {speeds[0]:g}-{speeds[-1]:g} m/min, so the thesis's Zener "
                         f"element is undefined at {v:g} m/min (no extrapolation)")
    # Between tested speeds, log-log interpolation of tau (the damping follows a power of v).
    tau = float(np.exp(np.interp(math.log(v), np.log(speeds), np.log(taus))))
    return "zener", {"E_m_Pa": z["E_m_Pa"], "E_e_Pa": z["E_e_Pa"], "tau_s": tau}
