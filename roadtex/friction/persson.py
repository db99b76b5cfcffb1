"""Persson's viscoelastic (hysteresis) friction and a flash-temperature estimate.

Theory (Persson, J. Chem. Phys. 115, 3840, 2001; J. Phys. Condens. Matter
18, 7789, 2006), with ``C(q)`` the isotropic PSD in m^4
(``h_rms^2 = 2 pi int q C dq``), ``q`` in rad/m::

    mu   = 1/2 int_{q0}^{q1} dq q^3 C(q) P(q) S(q)
               int_0^{2 pi} dphi cos(phi) Im E(q v cos phi) / ((1 - nu^2) sigma0)
    P(q) = erf(1 / (2 sqrt(G(q))))
    G(q) = 1/8 int_{q0}^{q} dq' q'^3 C(q') int_0^{2 pi} dphi |E(q' v cos phi) / ((1 - nu^2) sigma0)|^2
    S(q) = gamma + (1 - gamma) P(q)^2

``gamma = 1`` (``S = 1``) is the 2001 form; ``gamma = 0.5`` Persson's later
correction for the reduced deformation of the contact regions. Every factor is
dimensionless (``q^3 C dq`` is, ``E / sigma0`` is). For a
frequency-independent ``E``, ``G(q) = (pi / 4) (E / ((1 - nu^2) sigma0))^2
int q^3 C dq`` (the static limit, unit-tested); the thesis's Eq. 13 lacks the
square on ``E / ((1 - nu^2) sigma0)`` (and integrates over ``q`` from ``q_L`` to
``zeta q_L`` without the angular average); its Eq. 3 is the 2001 form (``S = 1``).

Numerics
--------
``E(-omega) = conj(E(omega))`` for a real material, so both angular integrands
are even in ``cos phi`` and ``int_0^{2 pi} = 4 int_0^{pi/2}`` (Gauss-Legendre).
The ``q`` integrals run on a log-spaced grid with Simpson's rule (``G`` with
the cumulative rule); ``C`` is interpolated log-log between its nodes.

Flash temperature
-----------------
:func:`flash_temperature_rise_K` is the mean surface temperature rise of two
semi-infinite bodies sharing a constant frictional heat flux ``mu sigma0 v``
for the time ``t`` (partitioned by their effusivities): a sanity check for the
measured rubber temperature, and the ``T`` to pass with ``aT``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
from scipy import integrate, special

from roadtex.friction.greenwood import validate_psd
from roadtex.friction.hysteresis import gauss_legendre, interpolate_psd, shifted_modulus
from roadtex.params import from_mapping

__all__ = [
    "EFFUSIVITY_CONCRETE_W_S05_PER_M2_K",
    "EFFUSIVITY_TREAD_RUBBER_W_S05_PER_M2_K",
    "PERSSON_2006_GAMMA",
    "PerssonParams",
    "PerssonResult",
    "flash_temperature_rise_K",
    "persson_friction",
    "persson_friction_batch",
]

# Effusivities sqrt(k rho c) of tread rubber and concrete (shared/notes/friction.md).
EFFUSIVITY_TREAD_RUBBER_W_S05_PER_M2_K = 700.0
EFFUSIVITY_CONCRETE_W_S05_PER_M2_K = 1700.0
# Persson (2006): S = gamma + (1 - gamma) P^2 with gamma about 0.5.
PERSSON_2006_GAMMA = 0.5
# Full turn = four quarter turns (the integrands are even in cos phi).
_QUARTERS = 4.0
# A band edge given as e.g. pi / dx may differ from the PSD's last node by rounding.
_BAND_EDGE_RTOL = 1e-9


@dataclasses.dataclass(frozen=True)
class PerssonParams:
    """Options and numerics of Persson's friction.

    Attributes
    ----------
    q0_radpm, q1_radpm : float or None
        Integration band in rad/m (roll-off / large-scale cut-off and the
        short-wavelength cut-off, e.g. ``pi / dx``); ``None`` takes the ends
        of the supplied PSD. The band must lie inside the PSD.
    poisson_ratio : float
        Rubber Poisson ratio, 0.5 (incompressible).
    gamma : float
        ``S = gamma + (1 - gamma) P^2``; 1 gives Persson's 2001 form (S = 1),
        :data:`PERSSON_2006_GAMMA` the 2006 correction.
    n_q : int
        Log-spaced ``q`` nodes (odd: Simpson's rule).
    n_phi : int
        Gauss-Legendre nodes on the quarter turn.
    """

    q0_radpm: float | None = None
    q1_radpm: float | None = None
    poisson_ratio: float = 0.5
    gamma: float = 1.0
    n_q: int = 201
    n_phi: int = 32

    def __post_init__(self):
        if self.q0_radpm is not None and self.q1_radpm is not None and not self.q1_radpm > self.q0_radpm > 0:
            raise ValueError(f"need q1_radpm > q0_radpm > 0, got {self.q0_radpm}, {self.q1_radpm}")
        for name in ("q0_radpm", "q1_radpm"):
            v = getattr(self, name)
            if v is not None and not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive and finite, got {v}")
        if not 0.0 <= self.poisson_ratio < 1.0:
            raise ValueError(f"poisson_ratio must be in [0, 1), got {self.poisson_ratio}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {self.gamma}")
        if self.n_q < 3 or self.n_phi < 1:
            raise ValueError("n_q must be >= 3 and n_phi >= 1")

    @classmethod
    def from_config(cls, config: dict) -> PerssonParams:
        """Parameters from a mapping; missing keys keep the defaults, unknown keys raise."""
        return from_mapping(cls, config, "Persson")


@dataclasses.dataclass(frozen=True)
class PerssonResult:
    """Persson friction at one speed, with its contact quantities on the ``q`` grid.

    Attributes
    ----------
    mu : float
        Viscoelastic friction coefficient (dimensionless).
    q_radpm : ndarray
        The log-spaced integration grid, rad/m.
    G : ndarray
        ``G(q)`` (dimensionless), ``G(q0) = 0``.
    P : ndarray
        Relative contact area ``P(q) = A(q) / A0``.
    """

    mu: float
    q_radpm: np.ndarray
    G: np.ndarray
    P: np.ndarray


def persson_friction(q_radpm, C_m4, rubber, v_m_s: float, sigma0_Pa: float, *,
                     params: PerssonParams = PerssonParams(),
                     temperature_C: float | None = None,
                     aT: Callable[[float], float] | None = None) -> PerssonResult:
    """Persson's viscoelastic friction coefficient at sliding speed ``v``.

    Parameters
    ----------
    q_radpm, C_m4 : array_like
        Isotropic PSD (rad/m, m^4, Persson normalisation).
    rubber : object
        With ``modulus(omega_rad_s) -> complex ndarray`` in Pa (called with
        ``omega >= 0`` only).
    v_m_s : float
        Sliding speed, m/s.
    sigma0_Pa : float
        Nominal pressure, Pa.
    params : PerssonParams, optional
    temperature_C : float, optional
        Rubber temperature, with ``aT``.
    aT : callable, optional
        ``E_T(omega) = E_ref(omega * aT(T))``.

    Returns
    -------
    PerssonResult
    """
    _check_speed(v_m_s)
    _check_pressure(sigma0_Pa)
    q_nodes, C_nodes = validate_psd(q_radpm, C_m4)
    q = _grid(q_nodes, params)
    loss, stiffness = _rubber_terms(rubber, q, v_m_s, params, temperature_C, aT)
    return _contact(q, interpolate_psd(q, q_nodes, C_nodes), loss, stiffness, sigma0_Pa, params)


def persson_friction_batch(q_radpm, C_m4, rubber, v_m_s: float, sigma0_Pa, *,
                           params: PerssonParams = PerssonParams()) -> np.ndarray:
    """:func:`persson_friction`'s ``mu`` for several spectra on one wavevector axis, each at its own
    pressure, at one speed and the rubber's reference temperature (no ``temperature_C`` / ``aT``):
    the rubber's modulus (half the cost of a call) is evaluated once.

    Parameters
    ----------
    q_radpm : array_like, shape (n_q,)
    C_m4 : array_like, shape (n, n_q)
        One PSD per row.
    sigma0_Pa : array_like, shape (n,)

    Returns
    -------
    ndarray, shape (n,)
        The same numbers as ``n`` calls of :func:`persson_friction` (the same
        operations in the same order).
    """
    _check_speed(v_m_s)
    rows = np.atleast_2d(np.asarray(C_m4, dtype=float))
    sigma = np.asarray(sigma0_Pa, dtype=float)
    if rows.ndim != 2 or rows.shape[0] == 0:
        raise ValueError(f"C_m4 must hold one PSD per row (at least one), got shape {rows.shape}")
    if sigma.shape not in ((), (rows.shape[0],)):
        raise ValueError(f"sigma0_Pa must be one pressure or one per PSD ({rows.shape[0]}), got shape {sigma.shape}")
    sigma = np.broadcast_to(sigma, (rows.shape[0],))
    for s0 in sigma:
        _check_pressure(s0)
    q_nodes = validate_psd(q_radpm, rows[0])[0]
    q = _grid(q_nodes, params)
    loss, stiffness = _rubber_terms(rubber, q, v_m_s, params, None, None)
    out = np.empty(rows.shape[0])
    for i, (C_row, s0) in enumerate(zip(rows, sigma)):
        C_nodes = validate_psd(q_nodes, C_row)[1]
        out[i] = _contact(q, interpolate_psd(q, q_nodes, C_nodes), loss, stiffness, float(s0), params).mu
    return out


def _check_speed(v_m_s):
    if not (np.isfinite(v_m_s) and v_m_s > 0):
        raise ValueError(f"sliding speed must be positive and finite, got {v_m_s}")


def _check_pressure(sigma0_Pa):
    if not (np.isfinite(sigma0_Pa) and sigma0_Pa > 0):
        raise ValueError(f"sigma0_Pa must be positive and finite, got {sigma0_Pa}")


def _grid(q_nodes: np.ndarray, params: PerssonParams) -> np.ndarray:
    """The log-spaced integration grid over the band (inside the PSD's)."""
    q0 = q_nodes[0] if params.q0_radpm is None else params.q0_radpm
    q1 = q_nodes[-1] if params.q1_radpm is None else params.q1_radpm
    if q0 < q_nodes[0] * (1 - _BAND_EDGE_RTOL) or q1 > q_nodes[-1] * (1 + _BAND_EDGE_RTOL) or not q1 > q0:
        raise ValueError(f"band [{q0:.6g}, {q1:.6g}] rad/m must lie inside the PSD's "
                         f"[{q_nodes[0]:.6g}, {q_nodes[-1]:.6g}] rad/m")
    q0, q1 = max(q0, q_nodes[0]), min(q1, q_nodes[-1])
    return np.geomspace(q0, q1, params.n_q | 1)


def _rubber_terms(rubber, q, v_m_s, params, temperature_C, aT):
    """The angular integrals of the loss and of ``|E|^2`` on the grid, before the pressure scale."""
    x, w = gauss_legendre(params.n_phi)
    phi = 0.25 * math.pi * (x + 1.0)
    w_phi = 0.25 * math.pi * w
    cos_phi = np.cos(phi)
    E = shifted_modulus(rubber, (q[:, None] * v_m_s) * cos_phi[None, :], temperature_C, aT)
    return _QUARTERS * ((cos_phi * E.imag) @ w_phi), _QUARTERS * ((np.abs(E) ** 2) @ w_phi)


def _contact(q, C, loss, stiffness, sigma0_Pa, params) -> PerssonResult:
    ln_q = np.log(q)
    scale = (1.0 - params.poisson_ratio**2) * sigma0_Pa
    loss_term = loss / scale
    stiffness_term = stiffness / scale**2

    # dq = q d(ln q).
    G = integrate.cumulative_simpson(q**4 * C * stiffness_term, x=ln_q, initial=0.0) / 8.0
    # G integrates a non-negative function, so it never decreases; cumulative Simpson's
    # piecewise parabolas can still dip between nodes where a measured PSD jumps (a
    # negative G gives P = NaN). Holding the running maximum keeps the exact G wherever
    # it rises and changes it only where the quadrature is locally wrong.
    G = np.maximum.accumulate(np.maximum(G, 0.0))
    with np.errstate(divide="ignore"):
        P = special.erf(0.5 / np.sqrt(G))  # G = 0 at q0: full contact, erf(inf) = 1
    S = params.gamma + (1.0 - params.gamma) * P**2
    mu = 0.5 * integrate.simpson(q**4 * C * P * S * loss_term, x=ln_q)
    return PerssonResult(mu=float(mu), q_radpm=q, G=G, P=P)


def flash_temperature_rise_K(mu, sigma0_Pa, v_m_s, t_s,
                             effusivity_rubber=EFFUSIVITY_TREAD_RUBBER_W_S05_PER_M2_K,
                             effusivity_counterface=EFFUSIVITY_CONCRETE_W_S05_PER_M2_K):
    """Surface temperature rise of a sliding contact under constant frictional heating.

    ``dT = 2 q sqrt(t) / (sqrt(pi) (e1 + e2))`` with the frictional heat flux
    ``q = mu sigma0 v`` (W/m^2): two semi-infinite bodies in perfect thermal
    contact, the flux switched on at ``t = 0`` and shared so that both
    surfaces stay at one temperature.

    Parameters
    ----------
    mu : float or array_like
        Friction coefficient.
    sigma0_Pa : float or array_like
        Nominal pressure, Pa.
    v_m_s : float or array_like
        Sliding speed, m/s.
    t_s : float or array_like
        Sliding time, s (>= 0).
    effusivity_rubber, effusivity_counterface : float, optional
        ``sqrt(k rho c)`` in W s^0.5 m^-2 K^-1; defaults tread rubber (700)
        and concrete (1700).

    Returns
    -------
    float or ndarray
        Temperature rise in K.
    """
    t = np.asarray(t_s, dtype=float)
    if np.any(t < 0):
        raise ValueError("t_s must be non-negative")
    e_sum = effusivity_rubber + effusivity_counterface
    if not np.all(np.asarray(e_sum) > 0):
        raise ValueError("effusivities must be positive")
    heat_flux_W_m2 = np.asarray(mu, dtype=float) * sigma0_Pa * v_m_s
    out = 2.0 * heat_flux_W_m2 * np.sqrt(t) / (math.sqrt(math.pi) * e_sum)
    return float(out) if np.ndim(out) == 0 else out
