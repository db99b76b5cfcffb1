"""Heinrich/Klueppel hysteresis friction of rubber sliding on road texture.

Published form (Klueppel and Heinrich 2000, Rubber Chem. Technol. 73, 578;
Le Gal and Klueppel 2008, J. Phys. Condens. Matter 20, 015007)::

    mu_H = <z_p> / (2 sigma0 v) * int_{omega_min}^{omega_max} omega E''(omega) S(omega) d omega

with ``omega_min = 2 pi v / xi`` (``xi``: the largest wavelength the block
feels, its length; thesis: 32 mm lateral contact) and
``omega_max = 2 pi v / lambda_min`` (``lambda_min``: laser spot or scan step).
``<z_p>`` comes from Greenwood-Williamson contact
(:func:`roadtex.friction.greenwood.penetration_depth`) with the modulus at
``omega_min``, the frequency of the largest asperities that carry the load.

Definition of S(omega)
----------------------
Units first. ``<z_p> / (sigma0 v)`` is in s/Pa and ``omega E'' d omega`` in
Pa/s^2, so ``mu`` is dimensionless only if ``S`` is in s (per rad/s): the
temporal spectrum of a *dimensionless* excitation, i.e. of the rubber strain.
The temporal *height* spectrum (m^2 s) leaves ``mu`` in m^2 -- the unit error
of the thesis's Eq. 15 (which also has ``8 pi^2`` for the ``2``). The strain a
surface corrugation ``h cos(q x)`` imposes on a half-space is of order
``q h`` (the Boussinesq field decays as ``exp(-q z)``), so here ``S`` is the
temporal PSD of the profile *slope* seen by a rubber element:

1. One-sided 1-D profile PSD along the sliding direction ``x`` from the
   isotropic ``C(q)`` (Persson normalisation, m^4)::

       C1(q_x) = 2 int_{-inf}^{inf} C(sqrt(q_x^2 + q_y^2)) dq_y
               = 4 int_{q_x}^{inf} C(q) q / sqrt(q^2 - q_x^2) dq      [m^3]

   so that ``int_0^inf C1 dq_x = 2 pi int q C dq = h_rms^2``.
2. Sliding at ``v`` maps ``x = v t``, ``omega = q_x v``: the one-sided
   temporal height PSD is ``S_h(omega) = C1(omega / v) / v`` [m^2 s], with
   ``int_0^inf S_h d omega = h_rms^2``.
3. The slope PSD ``S(omega) = (omega / v)^2 S_h(omega)`` [s], with
   ``int_0^inf S d omega = <(dh/dx)^2> = pi int q^3 C dq``.

With this ``S`` the formula is dimensionless (unit-tested by evaluating it in
metres and in millimetres). The factor ``1/2`` is the published one: a plain
power balance (dissipated power ``<z_p> int omega E'' S d omega`` per unit
area, one-sided ``S``) would give 1; ``<z_p>`` stands for the thickness of the
excited layer, itself an order-of-magnitude estimate, so the factor is kept
as published (:data:`KLUEPPEL_PREFACTOR`) rather than re-derived.

Numerics
--------
``C`` is interpolated log-log between the supplied nodes and taken as zero
outside them (no roughness outside the measured band). The projection (1) is
integrated with Gauss-Legendre in ``u = arccosh(q / q_x)``, which removes the
inverse-square-root singularity; the frequency integral with Simpson's rule
on a log-spaced grid. When ``omega_max / v`` reaches the PSD's last node the
projected spectrum falls to zero like a square root there, and the default
201 frequency nodes are within about 0.15 % of the converged ``mu``.

Temperature
-----------
With ``aT`` (a callable, ``E_T(omega) = E_ref(omega * aT(T))``) and the
rubber temperature -- ambient plus flash heating, e.g. the measured one, or
:func:`roadtex.friction.persson.flash_temperature_rise_K` -- the modulus is
evaluated at ``omega * aT(T)``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable

import numpy as np
from scipy import integrate

from roadtex.friction.greenwood import (
    PenetrationDepth,
    SummitStatistics,
    penetration_depth,
    validate_psd,
)
from roadtex.params import from_mapping

__all__ = [
    "KLUEPPEL_PREFACTOR",
    "THESIS_SCAN_STEP_M",
    "TREAD_BLOCK_LENGTH_M",
    "HysteresisParams",
    "HysteresisResult",
    "gauss_legendre",
    "hysteresis_friction",
    "interpolate_psd",
    "klueppel_wavenumbers",
    "profile_psd_from_isotropic",
    "shifted_modulus",
    "temporal_height_psd",
    "temporal_slope_psd",
]

# Klueppel and Heinrich (2000); Le Gal and Klueppel (2008): mu = <z_p>/(2 sigma0 v) int ...
KLUEPPEL_PREFACTOR = 0.5
# Thesis: the tread block's lateral contact length, the largest excited wavelength.
TREAD_BLOCK_LENGTH_M = 32e-3
# Thesis: the finest scan step of the texture measurements (q1 = pi / 0.12 mm).
THESIS_SCAN_STEP_M = 0.12e-3
# The shortest wavelength a sampled profile resolves is two steps (Nyquist).
_NYQUIST_STEPS = 2.0


@functools.lru_cache(maxsize=8)
def gauss_legendre(n_nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre nodes and weights on [-1, 1], cached (read-only arrays).

    numpy recomputes them by an eigenvalue solve on every call, which cost two
    thirds of a Klueppel estimate on a scan window.
    """
    x, w = np.polynomial.legendre.leggauss(int(n_nodes))
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


def interpolate_psd(q_eval_radpm, q_radpm, C_m4):
    """Log-log interpolation of ``C`` at ``q_eval``; zero outside ``[q[0], q[-1]]``.

    Parameters
    ----------
    q_eval_radpm : array_like
        Where to evaluate, rad/m (any shape, non-positive values give 0).
    q_radpm, C_m4 : array_like
        The PSD nodes (see :func:`roadtex.friction.greenwood.validate_psd`).

    Returns
    -------
    ndarray
        ``C`` in m^4, shape of ``q_eval_radpm``.
    """
    q, C = validate_psd(q_radpm, C_m4)
    qe = np.asarray(q_eval_radpm, dtype=float)
    inside = (qe >= q[0]) & (qe <= q[-1])
    out = np.zeros_like(qe)
    out[inside] = np.exp(np.interp(np.log(qe[inside]), np.log(q), np.log(C)))
    return out


def profile_psd_from_isotropic(qx_radpm, q_radpm, C_m4, n_nodes: int = 96):
    """One-sided 1-D profile PSD ``C1(q_x)`` of an isotropic surface, in m^3.

    ``C1(q_x) = 4 int_{q_x}^{inf} C(q) q / sqrt(q^2 - q_x^2) dq`` with ``C`` as
    in :func:`interpolate_psd`; ``int_0^inf C1 dq_x = 2 pi int q C dq``.

    Parameters
    ----------
    qx_radpm : array_like
        Wavenumbers along the profile, rad/m, positive.
    q_radpm, C_m4 : array_like
        Isotropic PSD (rad/m, m^4, Persson normalisation).
    n_nodes : int, optional
        Gauss-Legendre nodes in ``u = arccosh(q / q_x)``.
    """
    q, C = validate_psd(q_radpm, C_m4)
    qx = np.atleast_1d(np.asarray(qx_radpm, dtype=float))
    if np.any(qx <= 0):
        raise ValueError("qx_radpm must be positive")
    u_lo = np.arccosh(np.maximum(1.0, q[0] / qx))
    u_hi = np.arccosh(np.maximum(1.0, q[-1] / qx))
    x, w = gauss_legendre(int(n_nodes))
    half = 0.5 * (u_hi - u_lo)
    u = (u_lo + half)[:, None] + half[:, None] * x[None, :]
    q_on_path = qx[:, None] * np.cosh(u)
    # dq / sqrt(q^2 - qx^2) = du, so the integrand is C(q) q.
    integrand = interpolate_psd(q_on_path, q, C) * q_on_path
    out = 4.0 * half * (integrand @ w)
    return out if np.ndim(qx_radpm) else float(out[0])


def temporal_height_psd(omega_rad_s, q_radpm, C_m4, v_m_s: float, n_nodes: int = 96):
    """One-sided temporal PSD of the heights seen by rubber sliding at ``v``, m^2 s.

    ``S_h(omega) = C1(omega / v) / v``, ``int_0^inf S_h d omega = h_rms^2``.
    Not dimensionally usable in the Klueppel formula (see the module notes).
    """
    _check_speed(v_m_s)
    omega = np.asarray(omega_rad_s, dtype=float)
    return profile_psd_from_isotropic(omega / v_m_s, q_radpm, C_m4, n_nodes) / v_m_s


def temporal_slope_psd(omega_rad_s, q_radpm, C_m4, v_m_s: float, n_nodes: int = 96):
    """One-sided temporal PSD of the profile slope seen at speed ``v``, in s (per rad/s).

    ``S(omega) = (omega / v)^2 C1(omega / v) / v``;
    ``int_0^inf S d omega = pi int q^3 C dq``, the mean square slope along ``x``.
    """
    _check_speed(v_m_s)
    omega = np.asarray(omega_rad_s, dtype=float)
    qx = omega / v_m_s
    return qx**2 * profile_psd_from_isotropic(qx, q_radpm, C_m4, n_nodes) / v_m_s


def klueppel_wavenumbers(params: HysteresisParams) -> np.ndarray:
    """Wavenumbers ``q_x = omega / v`` of the Klueppel frequency grid, rad/m.

    The band ``2 pi v / xi .. 2 pi v / lambda_min`` divided by ``v`` does not
    depend on the speed, so the projected slope spectrum on these nodes is a
    property of the surface alone: compute it once per surface
    (:func:`profile_psd_from_isotropic`) and pass it to
    :func:`hysteresis_friction` as ``profile_psd_m3`` for every speed.
    """
    return np.geomspace(2.0 * math.pi / params.xi_m, 2.0 * math.pi / params.lambda_min_m, params.n_omega | 1)


def _check_speed(v_m_s):
    if not (np.isfinite(v_m_s) and v_m_s > 0):
        raise ValueError(f"sliding speed must be positive and finite, got {v_m_s}")


def shifted_modulus(rubber, omega_rad_s, temperature_C: float | None = None,
                    aT: Callable[[float], float] | None = None):
    """``E`` at ``omega`` and temperature ``T``: ``rubber.modulus(omega * aT(T))``, Pa.

    Without a temperature (and ``aT``) the rubber's reference curve is used.
    """
    if (temperature_C is None) != (aT is None):
        raise ValueError("give both temperature_C and aT (the time-temperature shift) or neither")
    omega = np.asarray(omega_rad_s, dtype=float)
    if aT is not None:
        shift = float(aT(temperature_C))
        if not (np.isfinite(shift) and shift > 0):
            raise ValueError(f"aT({temperature_C}) must be positive and finite, got {shift}")
        omega = omega * shift
    return np.asarray(rubber.modulus(omega), dtype=complex)


@dataclasses.dataclass(frozen=True)
class HysteresisParams:
    """Band limits and numerics of the Klueppel hysteresis friction.

    Attributes
    ----------
    xi_m : float
        Largest excited wavelength, ``omega_min = 2 pi v / xi``; default the
        thesis's 32 mm tread-block contact length.
    lambda_min_m : float
        Shortest excited wavelength, ``omega_max = 2 pi v / lambda_min``;
        default two thesis scan steps (0.24 mm, the Nyquist wavelength of a
        0.12 mm grid). Use the laser spot when it is larger.
    poisson_ratio : float
        Rubber Poisson ratio for the GW contact; 0.5 (incompressible).
    n_omega : int
        Log-spaced frequency nodes (odd: Simpson's rule).
    n_projection : int
        Gauss-Legendre nodes of the 2-D to 1-D PSD projection.
    """

    xi_m: float = TREAD_BLOCK_LENGTH_M
    lambda_min_m: float = _NYQUIST_STEPS * THESIS_SCAN_STEP_M
    poisson_ratio: float = 0.5
    n_omega: int = 201
    n_projection: int = 96

    def __post_init__(self):
        if not (self.xi_m > self.lambda_min_m > 0):
            raise ValueError(f"need xi_m > lambda_min_m > 0, got xi_m={self.xi_m}, lambda_min_m={self.lambda_min_m}")
        if not 0.0 <= self.poisson_ratio < 1.0:
            raise ValueError(f"poisson_ratio must be in [0, 1), got {self.poisson_ratio}")
        if self.n_omega < 3 or self.n_projection < 4:
            raise ValueError("n_omega must be >= 3 and n_projection >= 4")

    @classmethod
    def from_config(cls, config: dict) -> HysteresisParams:
        """Parameters from a mapping; missing keys keep the defaults, unknown keys raise."""
        return from_mapping(cls, config, "hysteresis")


@dataclasses.dataclass(frozen=True)
class HysteresisResult:
    """Klueppel hysteresis friction at one speed.

    Attributes
    ----------
    mu : float
        Hysteresis friction coefficient (dimensionless).
    z_p_m : float
        Mean penetration depth used, m.
    omega_min_rad_s, omega_max_rad_s : float
        Integration band.
    penetration : PenetrationDepth or None
        The GW solution when ``z_p`` was computed, else None.
    """

    mu: float
    z_p_m: float
    omega_min_rad_s: float
    omega_max_rad_s: float
    penetration: PenetrationDepth | None


def hysteresis_friction(q_radpm, C_m4, rubber, v_m_s: float, sigma0_Pa: float, *,
                        z_p_m: float | None = None, summits: SummitStatistics | None = None,
                        params: HysteresisParams = HysteresisParams(),
                        temperature_C: float | None = None,
                        aT: Callable[[float], float] | None = None,
                        profile_psd_m3=None) -> HysteresisResult:
    """Klueppel hysteresis friction ``mu_H`` at sliding speed ``v``.

    Parameters
    ----------
    q_radpm, C_m4 : array_like
        Isotropic PSD of the texture (rad/m, m^4, Persson normalisation).
    rubber : object
        With ``modulus(omega_rad_s) -> complex ndarray`` in Pa.
    v_m_s : float
        Sliding speed, m/s.
    sigma0_Pa : float
        Nominal pressure ``F_N / A_nominal``, Pa.
    z_p_m : float, optional
        Mean penetration depth in m; computed by GW contact when omitted.
    summits : SummitStatistics, optional
        GW summit parameters; default :meth:`SummitStatistics.from_psd`.
    params : HysteresisParams, optional
    temperature_C : float, optional
        Rubber temperature (with ``aT``), e.g. measured or ambient + flash.
    aT : callable, optional
        Time-temperature shift, ``E_T(omega) = E_ref(omega * aT(T))``.
    profile_psd_m3 : array_like, optional
        ``C1`` of ``q_radpm, C_m4`` at :func:`klueppel_wavenumbers` of
        ``params`` (:func:`profile_psd_from_isotropic`), precomputed because it
        does not depend on the speed; computed here when omitted.

    Returns
    -------
    HysteresisResult
    """
    _check_speed(v_m_s)
    if not (np.isfinite(sigma0_Pa) and sigma0_Pa > 0):
        raise ValueError(f"sigma0_Pa must be positive and finite, got {sigma0_Pa}")
    q, C = validate_psd(q_radpm, C_m4)
    omega_min = 2.0 * math.pi * v_m_s / params.xi_m
    omega_max = 2.0 * math.pi * v_m_s / params.lambda_min_m

    penetration = None
    if z_p_m is None:
        if summits is None:
            summits = SummitStatistics.from_psd(q, C)
        e_low = shifted_modulus(rubber, np.array([omega_min]), temperature_C, aT)[0]
        penetration = penetration_depth(sigma0_Pa, e_low, summits, params.poisson_ratio)
        z_p_m = penetration.z_p_m
    elif not (np.isfinite(z_p_m) and z_p_m >= 0):
        raise ValueError(f"z_p_m must be non-negative and finite, got {z_p_m}")

    qx = klueppel_wavenumbers(params)
    if profile_psd_m3 is None:
        C1 = profile_psd_from_isotropic(qx, q, C, params.n_projection)
    else:
        C1 = np.asarray(profile_psd_m3, dtype=float)
        if C1.shape != qx.shape or not np.all(np.isfinite(C1) & (C1 >= 0)):
            raise ValueError(f"profile_psd_m3 must hold {qx.size} finite, non-negative values (the nodes of "
                             f"klueppel_wavenumbers), got shape {C1.shape}")
    omega = qx * v_m_s
    loss = shifted_modulus(rubber, omega, temperature_C, aT).imag
    # temporal_slope_psd on the same nodes: S(omega) = q_x^2 C1(q_x) / v.
    S = qx**2 * C1 / v_m_s
    # omega E'' S d omega = omega^2 E'' S d ln omega on the log grid.
    integral = integrate.simpson(omega**2 * loss * S, x=np.log(omega))
    mu = KLUEPPEL_PREFACTOR * z_p_m / (sigma0_Pa * v_m_s) * integral
    return HysteresisResult(mu=float(mu), z_p_m=float(z_p_m), omega_min_rad_s=omega_min,
                            omega_max_rad_s=omega_max, penetration=penetration)
