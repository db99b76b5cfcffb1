"""Linear viscoelastic rubber: Zener and Prony moduli, WLF shift, damping from a hysteresis loop.

Conventions
-----------
All moduli are complex Young's moduli ``E*(omega) = E'(omega) + i E''(omega)``
in Pa at angular frequency ``omega`` in rad/s, with the ``exp(+i omega t)``
convention (so ``E'' >= 0`` for a passive material).

Models
------
:class:`Zener`
    The standard linear solid the thesis uses,
    ``E(omega) = E_e + (E_m - E_e) i omega tau / (1 + i omega tau)``. With the
    thesis's ``E_m = 10 GPa`` and ``E_e = 10 MPa`` its loss modulus peaks at
    ``(E_m - E_e) / 2`` (about 5 GPa) at ``omega tau = 1`` and its loss tangent
    peaks at ``(E_m - E_e) / (2 sqrt(E_e E_m))``, about 15.8, at
    ``omega tau = sqrt(E_e / E_m)``. Real tread compounds have ``tan delta``
    near 1 over many decades: a single element gives a friction peak that is
    far too sharp and too high.
:class:`Prony`
    A generalised Maxwell model, ``E_inf`` in parallel with ``N`` Maxwell
    branches ``(E_k, tau_k)``. :meth:`Prony.broad` builds a compound with a
    power-law relaxation spectrum, whose ``tan delta`` is nearly constant
    (``tan(m pi / 2)``, ``m`` the spectrum's slope) over the decades its
    relaxation times span; this is the model to use for friction estimates.

Temperature
-----------
:func:`wlf_log10_aT` and :func:`shifted` apply the WLF shift with the
universal constants about ``Ts = Tg + 50 K``. The thesis's printed form,
``-8.86 (T - Tg - 50) / (51.5 + T - Tg)``, is the same equation with
``C2 = 101.5 K``. WLF holds above ``Tg`` only; :func:`shifted` warns and flags
the result below it. The thesis's ``Tg = 30 C`` puts its test temperatures
(about 20-45 C) at or below ``Tg``; tread compounds usually have ``Tg`` below
-20 C, so ``Tg`` is a required argument.

Damping
-------
:func:`damping_from_loop` reads the hysteresis test: a tread block compressed
2 mm and sheared +-3 mm without sliding. For a dashpot ``F = c v`` the loop
opens by ``dF = 2 c v`` at ``x = 0``, hence ``c = dF / (2 v)`` (the thesis
multiplies ``dF`` by ``v``, which is a power, not a damping).
``eta = c * thickness / area`` (:func:`viscosity_Pa_s`) and
``tau = eta / E`` (:func:`relaxation_time_s`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError

# Thesis, section 1.1.3, after Persson's values as presented by Peterson (EWP14):
# glassy (E_m) and rubbery (E_e) moduli of the Zener element.
THESIS_E_M_PA = 10.0e9
THESIS_E_E_PA = 10.0e6
# Thesis, section 1.1.2, citing Persson (2001): "estimated to be 30 C for most rubbers".
THESIS_TG_C = 30.0
# Williams, Landel & Ferry, J. Am. Chem. Soc. 77, 3701 (1955): the "universal"
# constants, valid with the reference temperature Ts = Tg + 50 K.
WLF_C1 = 8.86
WLF_C2_K = 101.6
WLF_TS_OFFSET_K = 50.0

# Damping from the loop: samples of each branch within this fraction of the loop's
# half-range of x around x = 0 enter the straight-line fit evaluated at x = 0. Small
# enough that a sinusoidal loop's curvature biases the intercept by under 0.2 %
# (fraction^2 / 6), large enough to average load-cell noise over several samples.
ZERO_WINDOW_FRACTION = 0.1
# ... and at least this many samples nearest x = 0 per branch (fast runs give few
# samples per stroke), so the fit is never a two-point secant through noise.
MIN_BRANCH_FIT_POINTS = 4

# Hysteresis-log columns (written by the virtual force table, docs in read_hysteresis_log).
LOG_COLUMNS = ("time_s", "x_m", "fx_N", "fz_N")


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _float_if_scalar(a):
    a = np.asarray(a)
    return float(a) if a.ndim == 0 else a


def _reject_unknown(config, allowed, what):
    if not isinstance(config, dict):
        raise ValueError(f"{what} configuration must be a mapping, got {type(config).__name__}")
    for key in config:
        if key not in allowed:
            raise ValueError(f"unknown {what} parameter {key!r}; expected one of {sorted(allowed)}")


class _Viscoelastic:
    """Storage, loss and loss tangent from a subclass's :meth:`modulus`."""

    def modulus(self, omega_rad_s):  # pragma: no cover - abstract
        raise NotImplementedError

    def storage(self, omega_rad_s):
        """Storage modulus ``E'(omega)`` in Pa."""
        return np.real(self.modulus(omega_rad_s))

    def loss(self, omega_rad_s):
        """Loss modulus ``E''(omega)`` in Pa."""
        return np.imag(self.modulus(omega_rad_s))

    def tan_delta(self, omega_rad_s):
        """Loss tangent ``E'' / E'`` (dimensionless)."""
        E = self.modulus(omega_rad_s)
        return np.imag(E) / np.real(E)


def _omega(omega_rad_s):
    w = np.asarray(omega_rad_s, dtype=np.float64)
    if np.any(w < 0) or not np.all(np.isfinite(w)):
        raise ValueError("omega_rad_s must be finite and >= 0")
    return w


@dataclasses.dataclass(frozen=True)
class Zener(_Viscoelastic):
    """Standard linear solid: ``E(omega) = E_e + (E_m - E_e) i omega tau / (1 + i omega tau)``.

    Attributes
    ----------
    E_e_Pa : float
        Equilibrium (rubbery, ``omega -> 0``) modulus; thesis 10 MPa
        (:data:`THESIS_E_E_PA`).
    E_m_Pa : float
        Glassy (``omega -> inf``) modulus; thesis 10 GPa (:data:`THESIS_E_M_PA`).
    tau_s : float
        Relaxation time of the Maxwell arm, ``eta / (E_m - E_e)``.
    """

    E_e_Pa: float
    E_m_Pa: float
    tau_s: float

    def __post_init__(self):
        for name in ("E_e_Pa", "E_m_Pa", "tau_s"):
            v = getattr(self, name)
            if not (_is_number(v) and v > 0):
                raise ValueError(f"Zener parameter {name} must be a positive number, got {v!r}")
        if self.E_m_Pa <= self.E_e_Pa:
            raise ValueError(f"Zener parameter E_m_Pa={self.E_m_Pa} must exceed E_e_Pa={self.E_e_Pa}")

    @classmethod
    def thesis(cls, tau_s: float) -> Zener:
        """The thesis's element (10 MPa, 10 GPa) with relaxation time ``tau_s``."""
        return cls(THESIS_E_E_PA, THESIS_E_M_PA, tau_s)

    @classmethod
    def from_config(cls, config: dict) -> Zener:
        """From a mapping; ``E_e_Pa`` and ``E_m_Pa`` default to the thesis, ``tau_s`` is required.

        Raises
        ------
        ValueError
            Naming an unknown or missing key.
        """
        fields = {f.name for f in dataclasses.fields(cls)}
        _reject_unknown(config, fields, "Zener")
        if "tau_s" not in config:
            raise ValueError("Zener parameter tau_s is required (the thesis gives no relaxation time)")
        values = {"E_e_Pa": THESIS_E_E_PA, "E_m_Pa": THESIS_E_M_PA, **config}
        return cls(**values)

    def modulus(self, omega_rad_s):
        """Complex modulus ``E*(omega)`` in Pa."""
        return self.storage(omega_rad_s) + 1j * self.loss(omega_rad_s)

    def storage(self, omega_rad_s):
        """Storage modulus ``E_e + (E_m - E_e) x^2 / (1 + x^2)``, ``x = omega tau``, in Pa."""
        x = _omega(omega_rad_s) * self.tau_s
        dE = self.E_m_Pa - self.E_e_Pa
        # Written as dE - dE / (1 + x^2): every rounded step is monotonic in x, so E'
        # never decreases by rounding where it saturates near E_m.
        return self.E_e_Pa + (dE - dE / (1.0 + x * x))

    def loss(self, omega_rad_s):
        """Loss modulus ``(E_m - E_e) x / (1 + x^2)``, ``x = omega tau``, in Pa."""
        x = _omega(omega_rad_s) * self.tau_s
        return (self.E_m_Pa - self.E_e_Pa) * x / (1.0 + x * x)

    def loss_peak(self) -> tuple[float, float]:
        """Closed-form peak of ``E''``: ``(omega = 1 / tau, E'' = (E_m - E_e) / 2)``."""
        return 1.0 / self.tau_s, 0.5 * (self.E_m_Pa - self.E_e_Pa)

    def tan_delta_peak(self) -> tuple[float, float]:
        """Closed-form peak of ``tan delta``.

        ``tan delta = (E_m - E_e) x / (E_e + E_m x^2)`` with ``x = omega tau``
        is largest at ``x = sqrt(E_e / E_m)``, where it equals
        ``(E_m - E_e) / (2 sqrt(E_e E_m))`` (15.8 with the thesis's moduli).

        Returns
        -------
        (omega_rad_s, tan_delta)
        """
        x = math.sqrt(self.E_e_Pa / self.E_m_Pa)
        return x / self.tau_s, (self.E_m_Pa - self.E_e_Pa) / (2.0 * math.sqrt(self.E_e_Pa * self.E_m_Pa))


@dataclasses.dataclass(frozen=True)
class Prony(_Viscoelastic):
    """Generalised Maxwell model: ``E(omega) = E_inf + sum_k E_k i omega tau_k / (1 + i omega tau_k)``.

    Attributes
    ----------
    E_inf_Pa : float
        Equilibrium (rubbery) modulus.
    E_k_Pa : tuple of float
        Branch moduli (>= 0); the glassy modulus is ``E_inf + sum(E_k)``.
    tau_k_s : tuple of float
        Branch relaxation times (> 0), same length as ``E_k_Pa``.
    """

    E_inf_Pa: float
    E_k_Pa: tuple
    tau_k_s: tuple

    def __post_init__(self):
        if not (_is_number(self.E_inf_Pa) and self.E_inf_Pa > 0):
            raise ValueError(f"Prony parameter E_inf_Pa must be a positive number, got {self.E_inf_Pa!r}")
        E_k = tuple(float(v) for v in self.E_k_Pa)
        tau_k = tuple(float(v) for v in self.tau_k_s)
        if len(E_k) != len(tau_k) or not E_k:
            raise ValueError(f"Prony needs as many E_k_Pa as tau_k_s (>= 1), got {len(E_k)} and {len(tau_k)}")
        if not all(math.isfinite(v) and v >= 0 for v in E_k):
            raise ValueError("Prony parameter E_k_Pa must be finite and >= 0")
        if not all(math.isfinite(v) and v > 0 for v in tau_k):
            raise ValueError("Prony parameter tau_k_s must be finite and > 0")
        # Tuples keep the frozen dataclass hashable and immutable whatever was passed.
        object.__setattr__(self, "E_k_Pa", E_k)
        object.__setattr__(self, "tau_k_s", tau_k)

    @property
    def E_glassy_Pa(self) -> float:
        """``omega -> inf`` limit, ``E_inf + sum(E_k)``."""
        return self.E_inf_Pa + sum(self.E_k_Pa)

    @classmethod
    def broad(cls, E_glassy_Pa: float, E_rubbery_Pa: float, tau_min_s: float, tau_max_s: float,
              n: int) -> Prony:
        """A compound with a power-law relaxation spectrum between ``tau_min_s`` and ``tau_max_s``.

        The ``n`` relaxation times are log-spaced; the weights are
        ``E_k ~ tau_k**(-m)`` with ``m = ln(E_glassy / E_rubbery) / ln(tau_max / tau_min)``,
        normalised so that ``sum(E_k) = E_glassy - E_rubbery``. Such a spectrum
        gives ``E*(omega) ~ (i omega)^m`` inside the span, hence a loss tangent
        near ``tan(m pi / 2)`` over those decades. Equal weights (``m = 0``)
        would give a constant ``E''`` and a ``tan delta`` falling as
        ``1 / ln(omega)``, within a factor 10 of 1 over about two decades only.
        For ``tan delta`` near 1 choose ``tau_max / tau_min = (E_glassy / E_rubbery)^2``
        (6 decades for 10 MPa to 10 GPa); use at least 2 branches per decade
        so the ripple stays small.
        """
        for name, v in (("E_glassy_Pa", E_glassy_Pa), ("E_rubbery_Pa", E_rubbery_Pa),
                        ("tau_min_s", tau_min_s), ("tau_max_s", tau_max_s)):
            if not (_is_number(v) and v > 0):
                raise ValueError(f"Prony.broad parameter {name} must be a positive number, got {v!r}")
        if E_glassy_Pa <= E_rubbery_Pa or tau_max_s <= tau_min_s:
            raise ValueError("Prony.broad needs E_glassy_Pa > E_rubbery_Pa and tau_max_s > tau_min_s")
        if not (isinstance(n, numbers.Integral) and n >= 2):
            raise ValueError(f"Prony.broad parameter n must be an integer >= 2, got {n!r}")
        tau = np.logspace(math.log10(tau_min_s), math.log10(tau_max_s), int(n))
        m = math.log(E_glassy_Pa / E_rubbery_Pa) / math.log(tau_max_s / tau_min_s)
        w = (tau / tau_min_s) ** (-m)
        E_k = (E_glassy_Pa - E_rubbery_Pa) * w / w.sum()
        return cls(E_rubbery_Pa, tuple(E_k), tuple(tau))

    @classmethod
    def from_config(cls, config: dict) -> Prony:
        """From ``{E_inf_Pa, E_k_Pa, tau_k_s}`` or from the :meth:`broad` keys.

        Raises
        ------
        ValueError
            Naming an unknown or missing key, or a mix of the two forms.
        """
        explicit = {"E_inf_Pa", "E_k_Pa", "tau_k_s"}
        broad = {"E_glassy_Pa", "E_rubbery_Pa", "tau_min_s", "tau_max_s", "n"}
        _reject_unknown(config, explicit | broad, "Prony")
        keys = set(config)
        for form in (explicit, broad):
            if keys and keys <= form:
                missing = sorted(form - keys)
                if missing:
                    raise ValueError(f"Prony parameter {missing[0]!r} is missing")
                return cls(**config) if form is explicit else cls.broad(**config)
        raise ValueError(f"Prony configuration mixes or lacks the forms {sorted(explicit)} and {sorted(broad)}")

    def modulus(self, omega_rad_s):
        """Complex modulus ``E*(omega)`` in Pa."""
        return self.storage(omega_rad_s) + 1j * self.loss(omega_rad_s)

    def storage(self, omega_rad_s):
        """Storage modulus ``E_inf + sum E_k x_k^2 / (1 + x_k^2)``, ``x_k = omega tau_k``, in Pa."""
        x = _omega(omega_rad_s)[..., None] * np.asarray(self.tau_k_s)
        E_k = np.asarray(self.E_k_Pa)
        # E_k - E_k / (1 + x^2) is monotonic under rounding (see Zener.storage).
        return self.E_inf_Pa + np.sum(E_k - E_k / (1.0 + x * x), axis=-1)

    def loss(self, omega_rad_s):
        """Loss modulus ``sum E_k x_k / (1 + x_k^2)`` in Pa."""
        x = _omega(omega_rad_s)[..., None] * np.asarray(self.tau_k_s)
        return np.sum(np.asarray(self.E_k_Pa) * x / (1.0 + x * x), axis=-1)

    def relaxation_modulus(self, t_s):
        """Relaxation modulus ``E(t) = E_inf + sum E_k exp(-t / tau_k)`` in Pa."""
        t = np.asarray(t_s, dtype=np.float64)
        return self.E_inf_Pa + np.sum(np.asarray(self.E_k_Pa) * np.exp(-t[..., None] / np.asarray(self.tau_k_s)),
                                      axis=-1)


def fit_prony_to_master_curve(omega_rad_s, E_storage_Pa, E_loss_Pa, tau_k_s) -> Prony:
    """Least-squares Prony series through a measured master curve, relaxation times given.

    The model is linear in ``(E_inf, E_k)``; both ``E'`` and ``E''`` residuals
    are taken relative to the data (master curves span decades of modulus) and
    the weights are constrained to be non-negative (NNLS), which keeps the fit
    causal and its storage modulus monotonic.

    Parameters
    ----------
    omega_rad_s, E_storage_Pa, E_loss_Pa : array_like
        The master curve at the reference temperature (all > 0).
    tau_k_s : array_like
        Relaxation times, typically 1-2 per decade over the measured range.

    Returns
    -------
    Prony
    """
    from scipy.optimize import nnls

    w = np.asarray(omega_rad_s, dtype=np.float64).ravel()
    Es = np.asarray(E_storage_Pa, dtype=np.float64).ravel()
    El = np.asarray(E_loss_Pa, dtype=np.float64).ravel()
    tau = np.asarray(tau_k_s, dtype=np.float64).ravel()
    if not (w.size == Es.size == El.size) or w.size < 2:
        raise ValueError("omega_rad_s, E_storage_Pa and E_loss_Pa must have the same length (>= 2)")
    if np.any(~np.isfinite(w) | (w <= 0) | ~np.isfinite(Es) | (Es <= 0) | ~np.isfinite(El) | (El <= 0)):
        raise ValueError("master curve values must be finite and > 0")
    if tau.size == 0 or np.any(~np.isfinite(tau) | (tau <= 0)):
        raise ValueError("tau_k_s must be finite and > 0")
    x = w[:, None] * tau
    A_s = np.hstack([np.ones((w.size, 1)), x ** 2 / (1 + x ** 2)]) / Es[:, None]
    A_l = np.hstack([np.zeros((w.size, 1)), x / (1 + x ** 2)]) / El[:, None]
    coef, _ = nnls(np.vstack([A_s, A_l]), np.ones(2 * w.size))
    if coef[0] <= 0:
        raise ValueError("the fit found no equilibrium modulus: extend the master curve to lower frequencies")
    return Prony(float(coef[0]), tuple(coef[1:]), tuple(tau))


def wlf_log10_aT(T_C, T_ref_C, C1: float = WLF_C1, C2: float = WLF_C2_K):
    """WLF shift ``log10 aT = -C1 (T - T_ref) / (C2 + T - T_ref)``.

    With the default (universal) constants ``T_ref`` must be
    ``Ts = Tg + 50 K`` (:data:`WLF_TS_OFFSET_K`); use :func:`shifted` to shift
    from any other reference. ``T > T_ref`` gives ``aT < 1``: a warmer rubber
    behaves as the reference rubber at a lower frequency.

    Parameters
    ----------
    T_C : float or array_like
    T_ref_C : float
    C1 : float
        Dimensionless, default 8.86 (WLF 1955).
    C2 : float
        In K, default 101.6 (WLF 1955).

    Raises
    ------
    ValueError
        Where ``C2 + T - T_ref <= 0`` (the WLF pole, ``T_ref - C2``).
    """
    dT = np.asarray(T_C, dtype=np.float64) - float(T_ref_C)
    denominator = C2 + dT
    if np.any(denominator <= 0):
        raise ValueError(f"WLF undefined at or below T_ref - C2 = {T_ref_C - C2} C")
    return _float_if_scalar(-C1 * dT / denominator)


@dataclasses.dataclass(frozen=True)
class ShiftedModulus(_Viscoelastic):
    """A material's modulus at another temperature: ``E(omega, T) = E(omega aT, T_ref)``."""

    material: _Viscoelastic
    log10_aT: float

    def modulus(self, omega_rad_s):
        """Complex modulus in Pa at the shifted temperature."""
        return self.material.modulus(_omega(omega_rad_s) * 10.0 ** self.log10_aT)


def shifted(material, T_C: float, T_ref_C: float, *, Tg_C: float, C1: float = WLF_C1,
            C2: float = WLF_C2_K) -> tuple[ShiftedModulus, dict]:
    """Shift a master curve measured at ``T_ref_C`` to ``T_C`` with the universal WLF.

    ``log10 aT(T; T_ref) = W(T) - W(T_ref)`` with ``W`` the WLF form about
    ``Ts = Tg + 50 K``, so the shift is exact for any reference above ``Tg``.

    Parameters
    ----------
    material : Zener, Prony or any object with ``modulus(omega_rad_s)``
        Modulus at ``T_ref_C``.
    T_C, T_ref_C : float
        Rubber temperature and the master curve's temperature.
    Tg_C : float
        Glass transition temperature (thesis 30 C, :data:`THESIS_TG_C`;
        tread compounds usually below -20 C). Required: the result depends
        strongly on it.

    Returns
    -------
    ShiftedModulus
        With ``modulus``, ``storage``, ``loss``, ``tan_delta``.
    dict
        ``log10_aT``, ``aT``, ``Ts_C``, ``Tg_C``, ``below_Tg`` (True when
        ``T_C`` or ``T_ref_C`` is below ``Tg_C``: WLF does not hold there and a
        :class:`UserWarning` was issued), and ``dlog10_aT_dT_per_K``, the
        sensitivity of the shift to the rubber temperature.
    """
    for name, v in (("T_C", T_C), ("T_ref_C", T_ref_C), ("Tg_C", Tg_C)):
        if not _is_number(v):
            raise ValueError(f"{name} must be a finite number, got {v!r}")
    Ts_C = Tg_C + WLF_TS_OFFSET_K
    log10_aT = wlf_log10_aT(T_C, Ts_C, C1, C2) - wlf_log10_aT(T_ref_C, Ts_C, C1, C2)
    below = T_C < Tg_C or T_ref_C < Tg_C
    if below:
        warnings.warn(f"WLF shift used below the glass transition (T = {T_C} C, T_ref = {T_ref_C} C, "
                      f"Tg = {Tg_C} C): WLF holds only above Tg and the shift is unreliable", UserWarning,
                      stacklevel=2)
    info = {
        "log10_aT": log10_aT,
        "aT": 10.0 ** log10_aT,
        "Ts_C": Ts_C,
        "Tg_C": Tg_C,
        "below_Tg": below,
        # d/dT of -C1 dT / (C2 + dT) is -C1 C2 / (C2 + dT)^2.
        "dlog10_aT_dT_per_K": -C1 * C2 / (C2 + T_C - Ts_C) ** 2,
    }
    return ShiftedModulus(material, log10_aT), info


@dataclasses.dataclass(frozen=True)
class LoopCrossings:
    """Forces where a hysteresis loop crosses ``x = 0``.

    Attributes
    ----------
    F_up_N, F_down_N : numpy.ndarray
        Force at ``x = 0`` on each branch with increasing and decreasing
        ``x``, in log order.
    dF_N : float
        ``mean(F_up) - mean(F_down)``: offsets of the load cell cancel.
    """

    F_up_N: np.ndarray
    F_down_N: np.ndarray
    dF_N: float

    @property
    def n_cycles(self) -> int:
        return int(min(self.F_up_N.size, self.F_down_N.size))


def loop_crossings(x_m, F_N) -> LoopCrossings:
    """Force at ``x = 0`` on every branch of a hysteresis log.

    The log is cut into monotonic branches (increasing or decreasing ``x``);
    on each branch that crosses ``x = 0``, a straight line is fitted through
    the samples within :data:`ZERO_WINDOW_FRACTION` of the half-range of
    ``x`` (at least the :data:`MIN_BRANCH_FIT_POINTS` nearest) and evaluated
    at ``x = 0``.

    Parameters
    ----------
    x_m, F_N : array_like
        Displacement and tangential force, same length, in time order.

    Raises
    ------
    ValueError
        For unequal lengths, non-finite values, or a log without both an
        increasing and a decreasing crossing of ``x = 0``.
    """
    x = np.asarray(x_m, dtype=np.float64).ravel()
    F = np.asarray(F_N, dtype=np.float64).ravel()
    if x.size != F.size or x.size < 2 * MIN_BRANCH_FIT_POINTS:
        raise ValueError(f"x_m and F_N must have the same length (>= {2 * MIN_BRANCH_FIT_POINTS})")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(F))):
        raise ValueError("x_m and F_N must be finite")
    half_range = 0.5 * (x.max() - x.min())
    window = ZERO_WINDOW_FRACTION * half_range
    step = np.sign(np.diff(x))
    # A sample interval without motion (quantised position at a reversal) belongs to
    # the branch it interrupts, so a dwell does not split a stroke.
    for i in range(1, step.size):
        if step[i] == 0:
            step[i] = step[i - 1]
    starts = np.flatnonzero(np.diff(step) != 0) + 1
    up, down = [], []
    for a, b in zip(np.r_[0, starts], np.r_[starts, step.size]):
        direction = step[a]
        xs, Fs = x[a:b + 1], F[a:b + 1]
        if direction == 0 or not (xs.min() < 0 < xs.max()):
            continue
        near = np.flatnonzero(np.abs(xs) <= window)
        if near.size < MIN_BRANCH_FIT_POINTS:
            near = np.argsort(np.abs(xs))[:MIN_BRANCH_FIT_POINTS]
        if near.size < 2 or np.ptp(xs[near]) == 0:
            continue
        slope, intercept = np.polyfit(xs[near], Fs[near], 1)
        (up if direction > 0 else down).append(intercept)
    if not up or not down:
        raise ValueError("the log has no increasing and decreasing crossing of x = 0: is it a loop about x = 0?")
    F_up, F_down = np.asarray(up), np.asarray(down)
    return LoopCrossings(F_up, F_down, float(F_up.mean() - F_down.mean()))


def damping_from_loop(x_m, F_N, v_m_s: float) -> float:
    """Damping coefficient ``c = dF / (2 v)`` of a hysteresis loop, in N s/m.

    Parameters
    ----------
    x_m, F_N : array_like
        The log's displacement and tangential force (see :func:`loop_crossings`).
    v_m_s : float
        Speed at ``x = 0``: the CNC feed for a triangular stroke, the peak
        speed for a sinusoidal one.

    Returns
    -------
    float
        For ``F = k x + c v`` exactly ``c``; for a linear viscoelastic block
        under sinusoidal motion ``k''(omega) / omega`` (``k''`` the loss
        stiffness), i.e. the equivalent viscous damping at that frequency.
    """
    if not (_is_number(v_m_s) and v_m_s > 0):
        raise ValueError(f"v_m_s must be a positive number, got {v_m_s!r}")
    return loop_crossings(x_m, F_N).dF_N / (2.0 * v_m_s)


#: Motions of the hysteresis test :func:`loop_damping_N_s_m` knows.
LOOP_MOTIONS = ("triangular", "sinusoidal")


def shear_factor_m(contact_area_m2: float, thickness_m: float, compression_m: float,
                   poisson_ratio: float = 0.5) -> float:
    """``k / E`` of a block sheared in the hysteresis test, m: ``A / ((h - d) 2 (1 + nu))``.

    The shear modulus is ``E / (2 (1 + nu))`` and the compressed block of
    thickness ``h - d`` and contact area ``A`` is sheared as a whole.
    """
    h = float(thickness_m) - float(compression_m)
    if not (_is_number(contact_area_m2) and contact_area_m2 > 0 and h > 0 and 0 <= poisson_ratio < 0.5 + 1e-12):
        raise ValueError(f"shear factor needs a positive area and thickness above the compression, got area "
                         f"{contact_area_m2!r} m^2, thickness {thickness_m!r} m, compression {compression_m!r} m, "
                         f"poisson_ratio {poisson_ratio!r}")
    return float(contact_area_m2) / (h * 2.0 * (1.0 + float(poisson_ratio)))


def loop_damping_N_s_m(material, shear_factor: float, amplitude_m: float, v_m_s, motion: str = "triangular"):
    """Damping ``dF(x = 0) / (2 v)`` a noise-free loop of a linear viscoelastic block gives.

    Parameters
    ----------
    material : Prony or Zener
        The rubber (a Zener is one Maxwell branch ``E_m - E_e`` on ``E_e``).
    shear_factor : float
        ``k / E`` of the block, m (:func:`shear_factor_m`).
    amplitude_m : float
        Stroke half-range, m.
    v_m_s : float or array_like
        Feed speed (triangular) or peak speed (sinusoidal), m/s.
    motion : {"triangular", "sinusoidal"}

    Returns
    -------
    float or ndarray
        In N s/m. Sinusoidal: ``k''(omega) / omega`` with ``omega = v / A``.
        Triangular (constant feed, instant reversals): each Maxwell branch of
        stiffness ``k_j`` and time ``tau_j`` reaches its periodic state, whose
        force at mid-stroke gives ``k_j tau_j [1 - (1 + tanh a_j) exp(-a_j)]``
        with ``a_j = A / (v tau_j)``; the elastic branch adds nothing.
    """
    if motion not in LOOP_MOTIONS:
        raise ValueError(f"motion must be one of {LOOP_MOTIONS}, got {motion!r}")
    v = np.asarray(v_m_s, dtype=np.float64)
    if not (np.all(np.isfinite(v)) and np.all(v > 0)):
        raise ValueError(f"v_m_s must be positive, got {v_m_s!r}")
    if not (_is_number(amplitude_m) and amplitude_m > 0 and _is_number(shear_factor) and shear_factor > 0):
        raise ValueError("amplitude_m and shear_factor must be positive numbers")
    if motion == "sinusoidal":
        omega = v / amplitude_m
        out = shear_factor * np.asarray(material.modulus(omega)).imag / omega
    else:
        if isinstance(material, Zener):
            E_k, tau = np.array([material.E_m_Pa - material.E_e_Pa]), np.array([material.tau_s])
        elif isinstance(material, Prony):
            E_k, tau = np.asarray(material.E_k_Pa), np.asarray(material.tau_k_s)
        else:
            raise TypeError(f"triangular loops need a Zener or Prony material, got {type(material).__name__}")
        a = amplitude_m / (v[..., None] * tau)
        out = np.sum(shear_factor * E_k * tau * (1.0 - (1.0 + np.tanh(a)) * np.exp(-a)), axis=-1)
    return _float_if_scalar(out)


def viscosity_Pa_s(c_N_s_m, thickness_m, area_m2):
    """Shear viscosity ``eta = c * thickness / area`` in Pa s of a sheared block."""
    if np.any(np.asarray(thickness_m) <= 0) or np.any(np.asarray(area_m2) <= 0):
        raise ValueError("thickness_m and area_m2 must be > 0")
    return _float_if_scalar(np.asarray(c_N_s_m, dtype=np.float64) * thickness_m / area_m2)


def relaxation_time_s(eta_Pa_s, E_Pa):
    """Relaxation time ``tau = eta / E`` in s (the Zener's ``tau = eta / E_m`` in the thesis)."""
    if np.any(np.asarray(E_Pa) <= 0):
        raise ValueError("E_Pa must be > 0")
    return _float_if_scalar(np.asarray(eta_Pa_s, dtype=np.float64) / E_Pa)


def read_hysteresis_log(path) -> pd.DataFrame:
    """Read a force-table log of the hysteresis test (format ``hysteresis_csv``).

    A CSV file with a header row and the columns ``time_s`` (s, strictly
    increasing), ``x_m`` (tangential displacement of the tool holder, m),
    ``fx_N`` (tangential force, N) and ``fz_N`` (normal force, N, compression
    positive); extra columns are kept.

    Raises
    ------
    InputError
        For a missing or unreadable file, a missing column, non-numeric or
        non-finite values, or time stamps that do not increase.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "does not exist")
    try:
        df = pd.read_csv(path)
    except Exception as exc:  # pandas raises several types for malformed CSV
        raise InputError(path, "file", f"cannot be read as CSV ({exc})") from exc
    for column in LOG_COLUMNS:
        if column not in df.columns:
            raise InputError(path, column, f"column missing; expected columns {list(LOG_COLUMNS)}")
        values = pd.to_numeric(df[column], errors="coerce").to_numpy(dtype=np.float64)
        if not np.all(np.isfinite(values)):
            raise InputError(path, column, "has non-numeric or non-finite values")
        df[column] = values
    if len(df) < 2 * MIN_BRANCH_FIT_POINTS:
        raise InputError(path, "rows", f"{len(df)} samples; a loop needs at least {2 * MIN_BRANCH_FIT_POINTS}")
    if np.any(np.diff(df["time_s"].to_numpy()) <= 0):
        raise InputError(path, "time_s", "must increase strictly")
    return df
