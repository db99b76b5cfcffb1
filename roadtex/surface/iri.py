"""International Roughness Index (IRI) of longitudinal profiles, ASTM E1926.

The IRI is the output of the *golden car*, a quarter-car model with fixed,
mass-normalised parameters, driven at 80 km/h over the profile.  It is the
accumulated suspension stroke divided by the distance travelled, i.e. the
average rectified slope ``|dz_s/dx - dz_u/dx|`` between sprung and unsprung
mass, reported in m/km (equivalently mm/m).

Model
-----
With all parameters divided by the sprung mass (``k1`` tyre stiffness,
``k2`` suspension stiffness, ``c`` damping, ``mu`` unsprung / sprung mass):

.. math::

    \\ddot z_s + c(\\dot z_s - \\dot z_u) + k_2 (z_s - z_u) = 0

    \\mu \\ddot z_u - c(\\dot z_s - \\dot z_u) - k_2 (z_s - z_u)
        + k_1 (z_u - y) = 0

where ``y`` is the (smoothed) profile height under the tyre.  Because the
system is linear and time invariant, the same equations map the profile
*slope* ``y' = dy/dx`` onto the mass *slopes* ``z_s', z_u'``; this is the
form E1926 integrates, and the form used here.  The state is
``[z_s', dz_s'/dt, z_u', dz_u'/dt]`` and the output ``r = z_s' - z_u'``.

Discretisation
--------------
The slope is held constant over each sample interval (zero-order hold on
slope).  This is the E1926 convention: it is exactly the assumption that the
(smoothed) profile varies *linearly between samples* (a ramp input on
height).  Over one interval ``dt = dx / V`` the model is then solved exactly
with the state-transition matrix ``expm(A dt)`` (computed with
:func:`scipy.linalg.expm` on the augmented ``[[A, B], [0, 0]]`` matrix), so
the dynamics do not depend on the sample interval.  What still depends on
``dx`` is the reconstruction of the profile between samples: a sinusoid of
wavelength ``lambda`` reaches the car attenuated by ``sinc(dx / lambda)``
(see :func:`iri_sinusoid_closed_form` with ``dx_m``), which is below 1 %
for ``lambda > 8 dx``.

Averaging
---------
E1926 averages ``|r|`` over the sample instants.  For a pure tone whose
wavelength is a small multiple of ``dx`` that Riemann sum is biased by
several per cent depending on phase, so by default (``averaging=
"continuous"``) the rectified output is integrated over the travelled
distance: the exact state is evaluated at sub-steps no longer than
:data:`INTEGRATION_STEP_M` and ``|r|`` is integrated piecewise linearly with
its zero crossings located.  ``averaging="samples"`` gives the E1926 sample
mean.  On measured (broad-band) profiles the two agree to well under 1 %.

Smoothing
---------
When ``dx`` is shorter than the 250 mm base, the profile slope fed to the car
at ``x_i`` is the average slope over ``[x_i, x_i + b]``, i.e. a moving
average of height with base ``b``.  When ``b / dx`` is a whole number this is
the E1926 formula ``(y[i + k] - y[i]) / (k dx)``; otherwise the height at
``x_i + b`` is interpolated linearly between samples, so the base is exactly
``b`` instead of E1926's rounding to whole samples.  When ``dx >= b`` the
slope is the plain first difference ``(y[i + 1] - y[i]) / dx``.

Initialisation
--------------
The car starts in steady motion along the average slope of the first
``init_length_m`` (11 m, 0.5 s at 80 km/h): ``z_s' = z_u' =`` that slope,
zero slope rates.  A profile shorter than ``init_length_m`` is initialised
with its whole average slope; its IRI is indicative only (the start-up
transient of the car is then not negligible).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.signal

from roadtex.surface.chunks import column_blocks

__all__ = [
    "GOLDEN_CAR",
    "GoldenCar",
    "INTEGRATION_STEP_M",
    "golden_car_slope_response",
    "iri",
    "iri_lanes",
    "iri_sinusoid_closed_form",
]


@dataclass(frozen=True)
class GoldenCar:
    """Golden-car parameters of ASTM E1926, normalised by the sprung mass.

    Attributes
    ----------
    k1 : float
        Tyre stiffness / sprung mass, s^-2.
    k2 : float
        Suspension stiffness / sprung mass, s^-2.
    c : float
        Suspension damping / sprung mass, s^-1.
    mu : float
        Unsprung mass / sprung mass, dimensionless.
    speed_kmh : float
        Simulated speed, km/h.
    smoothing_base_m : float
        Base length of the moving average applied to the profile (tyre
        enveloping), m.
    init_length_m : float
        Length of profile whose average slope initialises the car, m.
    """

    k1: float = 653.0
    k2: float = 63.3
    c: float = 6.0
    mu: float = 0.15
    speed_kmh: float = 80.0
    smoothing_base_m: float = 0.25
    init_length_m: float = 11.0


GOLDEN_CAR = GoldenCar()
"""The reference golden car of ASTM E1926."""

KMH_PER_MS = 3.6
"""km/h in one m/s."""

M_PER_KM = 1000.0
"""Metres in a kilometre: rectified slope (m/m) times this is IRI in m/km."""

INTEGRATION_STEP_M = 0.01
"""Longest travelled distance between evaluations of the exact car state
when the rectified output is integrated (``averaging="continuous"``), m.
About 50 points per period at the shortest wavelength the car responds to
noticeably (0.5 m); the trapezoid error on ``|r|`` is then below 0.2 %."""

_RELATIVE_TOLERANCE = 1e-9
"""Tolerance for deciding that a length ratio is a whole number."""

_AVERAGING_MODES = ("continuous", "samples")

# Output row: relative slope r = z_s' - z_u' from the state
# [z_s', dz_s'/dt, z_u', dz_u'/dt].
_OUTPUT_ROW = np.array([1.0, 0.0, -1.0, 0.0])


# ----------------------------------------------------------------------------
# Validation helpers
# ----------------------------------------------------------------------------


def _positive(value: float, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


def _non_negative(value: float, name: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value < 0.0:
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}")
    return value


def _check_averaging(averaging: str) -> str:
    if averaging not in _AVERAGING_MODES:
        raise ValueError(f"averaging must be one of {_AVERAGING_MODES}, got {averaging!r}")
    return averaging


def _check_finite(z: np.ndarray, name: str) -> None:
    bad = ~np.isfinite(z)
    if bad.any():
        n_nan = int(np.isnan(z).sum())
        n_inf = int(bad.sum()) - n_nan
        first = int(np.flatnonzero(bad.ravel())[0])
        kinds = []
        if n_nan:
            kinds.append(f"{n_nan} NaN")
        if n_inf:
            kinds.append(f"{n_inf} infinite")
        raise ValueError(
            f"{name} contains {' and '.join(kinds)} value(s) (first at index {first}); "
            "fill the gaps before computing the IRI"
        )


# ----------------------------------------------------------------------------
# Golden-car model
# ----------------------------------------------------------------------------


def _state_space(car: GoldenCar) -> tuple[np.ndarray, np.ndarray]:
    """Continuous state matrices of the golden car (slope form).

    State ``[z_s', dz_s'/dt, z_u', dz_u'/dt]``, input profile slope ``y'``.
    """
    k1, k2, c, mu = car.k1, car.k2, car.c, car.mu
    a = np.array(
        [
            [0.0, 1.0, 0.0, 0.0],
            [-k2, -c, k2, c],
            [0.0, 0.0, 0.0, 1.0],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    )
    b = np.array([0.0, 0.0, 0.0, k1 / mu])
    return a, b


def _zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact zero-order-hold discretisation: ``x+ = phi x + gamma u``."""
    n = a.shape[0]
    aug = np.zeros((n + 1, n + 1))
    aug[:n, :n] = a
    aug[:n, n] = b
    m = scipy.linalg.expm(aug * dt)
    return m[:n, :n], m[:n, n]


def _denominator(s: np.ndarray, car: GoldenCar) -> np.ndarray:
    """Characteristic polynomial of the golden car, evaluated at ``s``."""
    k1, k2, c, mu = car.k1, car.k2, car.c, car.mu
    return mu * s**4 + (1.0 + mu) * c * s**3 + ((1.0 + mu) * k2 + k1) * s**2 + k1 * c * s + k1 * k2


def golden_car_slope_response(wavelength_m, speed_kmh: float = GOLDEN_CAR.speed_kmh):
    """Steady-state frequency response of the golden car, slope to rectified slope.

    For a profile ``y(x) = Re(Y exp(2 pi i x / lambda))`` the relative
    displacement of sprung and unsprung mass follows from the two equations
    of motion in the frequency domain (``s = i omega``,
    ``omega = 2 pi V / lambda``):

    .. math::

        (s^2 + c s + k_2) Z_s = (c s + k_2) Z_u

        (\\mu s^2 + c s + k_2 + k_1) Z_u - (c s + k_2) Z_s = k_1 Y

    Eliminating ``Z_s`` gives ``Z_s - Z_u = -k_1 s^2 Y / D(s)`` with

    .. math::

        D(s) = \\mu s^4 + (1 + \\mu) c s^3 + ((1 + \\mu) k_2 + k_1) s^2
               + k_1 c s + k_1 k_2 .

    Differentiating both sides along the road (multiplying by
    ``2 pi i / lambda``) leaves the ratio unchanged, so the transfer from
    profile slope ``y'`` to relative slope ``z_s' - z_u'`` (the quantity
    the IRI rectifies) is

    .. math::

        H(\\omega) = -k_1 s^2 / D(s) = k_1 \\omega^2 / D(i \\omega).

    The same ``H`` maps height onto relative displacement.  The relative
    *velocity* per unit height is ``i omega H``.  No tyre-enveloping
    filter is included; see :func:`iri_sinusoid_closed_form`.

    Parameters
    ----------
    wavelength_m : float or array_like
        Profile wavelength(s), m, > 0.
    speed_kmh : float, optional
        Simulated speed, km/h (80 for the IRI).

    Returns
    -------
    complex or ndarray of complex
        ``H``; ``abs(H)`` is the gain.  At 80 km/h the gain peaks near
        15.8 m (body bounce, 1.4 Hz) and 2.3 m (wheel hop, 9.7 Hz).
    """
    v = _positive(speed_kmh, "speed_kmh") / KMH_PER_MS
    lam = np.asarray(wavelength_m, dtype=np.float64)
    if not np.all(np.isfinite(lam)) or np.any(lam <= 0.0):
        raise ValueError("wavelength_m must be finite and > 0")
    s = 1j * (2.0 * np.pi * v / lam)
    h = np.asarray(-GOLDEN_CAR.k1 * s**2 / _denominator(s, GOLDEN_CAR))
    return h[()] if h.ndim == 0 else h


def iri_sinusoid_closed_form(
    amplitude_m,
    wavelength_m,
    *,
    speed_kmh: float = GOLDEN_CAR.speed_kmh,
    smoothing_base_m: float = GOLDEN_CAR.smoothing_base_m,
    dx_m: float | None = None,
):
    """Steady-state IRI of an infinitely long sinusoid ``A sin(2 pi x / lambda)``.

    The profile slope is a sinusoid of amplitude ``2 pi A / lambda``.  The
    moving average of base ``b`` multiplies it by
    ``sinc(b / lambda) = sin(pi b / lambda) / (pi b / lambda)``, the car by
    ``|H|`` (:func:`golden_car_slope_response`), and the mean of a rectified
    sinusoid is ``2 / pi`` of its amplitude, so

    .. math::

        IRI = 1000 \\cdot \\frac{2}{\\pi} \\cdot \\frac{2 \\pi A}{\\lambda}
              \\cdot |\\mathrm{sinc}(b / \\lambda)| \\cdot |H(\\omega)|
        \\quad [m/km],

    which is the mean rectified relative velocity divided by the speed,
    ``(2/pi) |i omega H| A |sinc| / V``.

    Parameters
    ----------
    amplitude_m : float or array_like
        Amplitude ``A`` (half the peak-to-peak height), m.
    wavelength_m : float or array_like
        Wavelength, m, > 0.
    speed_kmh : float, optional
        Simulated speed, km/h.
    smoothing_base_m : float, optional
        Moving-average base, m; 0 for none.
    dx_m : float, optional
        If given, also include the attenuation of the fundamental caused by
        the sampled reconstruction that :func:`iri` uses: the held slope adds
        a factor ``sinc(dx / lambda)`` and the effective base becomes
        ``max(b, dx)`` (at ``dx >= b`` the slope is a first difference over
        ``dx``).  The harmonics the hold creates are neglected (they are
        small for ``lambda >= 4 dx``).  This is the value :func:`iri` should
        give for a long sinusoid sampled at ``dx``.

    Returns
    -------
    float or ndarray
        IRI, m/km.
    """
    amp = np.abs(np.asarray(amplitude_m, dtype=np.float64))
    lam = np.asarray(wavelength_m, dtype=np.float64)
    base = _non_negative(smoothing_base_m, "smoothing_base_m")
    hold = 1.0
    if dx_m is not None:
        dx = _positive(dx_m, "dx_m")
        base = max(base, dx)
        hold = np.abs(np.sinc(dx / lam))
    gain = np.abs(golden_car_slope_response(lam, speed_kmh))
    slope_amp = 2.0 * np.pi * amp / lam * np.abs(np.sinc(base / lam)) * hold
    out = np.asarray(M_PER_KM * (2.0 / np.pi) * slope_amp * gain)
    return out[()] if out.ndim == 0 else out


# ----------------------------------------------------------------------------
# Time simulation
# ----------------------------------------------------------------------------


def _smoothed_slopes(z: np.ndarray, dx: float, base: float) -> np.ndarray:
    """Moving-average slopes along axis 0 (see module docstring).

    Returns an array with ``n_slopes`` rows; row ``i`` is the slope applied
    over ``[x_i, x_{i+1}]``.  ``n_slopes`` may be < 1 for too short input.
    """
    n = z.shape[0]
    if base <= dx * (1.0 + _RELATIVE_TOLERANCE):
        return np.diff(z, axis=0) / dx
    ratio = base / dx
    q = int(np.floor(ratio + _RELATIVE_TOLERANCE))
    frac = ratio - q
    if frac <= _RELATIVE_TOLERANCE * ratio:
        return (z[q:] - z[: n - q]) / base
    n_slopes = n - q - 1
    if n_slopes < 1:
        return z[:0]
    ahead = (1.0 - frac) * z[q : q + n_slopes] + frac * z[q + 1 : q + 1 + n_slopes]
    return (ahead - z[:n_slopes]) / base


def _initial_slope(z: np.ndarray, dx: float, init_length: float) -> np.ndarray:
    """Average slope over the first ``init_length`` (or the whole profile)."""
    n = z.shape[0]
    length = min(init_length, (n - 1) * dx)
    pos = length / dx
    j = min(int(np.floor(pos + _RELATIVE_TOLERANCE)), n - 1)
    frac = pos - j
    if j >= n - 1 or frac <= _RELATIVE_TOLERANCE * max(pos, 1.0):
        height = z[j]
    else:
        height = (1.0 - frac) * z[j] + frac * z[j + 1]
    return (height - z[0]) / length


def _modal_recursion(
    a: np.ndarray, phi: np.ndarray, gamma: np.ndarray, x0: np.ndarray, u: np.ndarray
) -> np.ndarray:
    """States ``x_0 .. x_N`` of ``x_{k+1} = phi x_k + gamma u_k``, ``phi = expm(a dt)``.

    The recursion is diagonalised in the eigenvectors of ``a`` (which are
    those of ``phi``; the golden car has two distinct complex pole pairs, so
    they are well conditioned however short the step) and each mode is run
    as a first-order IIR filter, fast and numerically benign.

    ``x0`` has shape (4, L), ``u`` shape (N, L); returns shape (N + 1, 4, L).
    """
    _, vec = np.linalg.eig(a)
    vinv = np.linalg.inv(vec)
    lam = np.diag(vinv @ phi @ vec)
    g = vinv @ gamma
    w0 = vinv @ x0.astype(complex)
    n, nl = u.shape
    w = np.empty((n + 1, 4, nl), dtype=complex)
    w[0] = w0
    for m in range(4):
        zi = (lam[m] * w0[m])[np.newaxis, :]
        w[1:, m], _ = scipy.signal.lfilter([g[m]], [1.0, -lam[m]], u.astype(complex), axis=0, zi=zi)
    return np.einsum("ij,kjl->kil", vec, w).real


def _rectified_mean_continuous(r: np.ndarray) -> np.ndarray:
    """Mean of ``|r|`` along axis 0 for ``r`` linear between equally spaced points."""
    a, b = r[:-1], r[1:]
    aa, ab = np.abs(a), np.abs(b)
    same = a * b >= 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        crossing = (a * a + b * b) / (2.0 * (aa + ab))
    piece = np.where(same, 0.5 * (aa + ab), crossing)
    return piece.mean(axis=0)


def _simulate(
    z: np.ndarray,
    dx: float,
    speed_kmh: float,
    smoothing_base_m: float,
    init_length_m: float,
    averaging: str,
) -> np.ndarray:
    """IRI (m/km) of each column of the finite 2-D array ``z`` (axis 0 along track)."""
    v = speed_kmh / KMH_PER_MS
    _check_length(z.shape[0], dx, smoothing_base_m)
    slopes = _smoothed_slopes(z, dx, smoothing_base_m)
    n_slopes = slopes.shape[0]

    s0 = _initial_slope(z, dx, init_length_m)
    x0 = np.zeros((4, z.shape[1]))
    x0[0] = s0
    x0[2] = s0

    a, b = _state_space(GOLDEN_CAR)
    dt = dx / v
    if averaging == "samples":
        phi, gamma = _zoh(a, b, dt)
        states = _modal_recursion(a, phi, gamma, x0, slopes)
        r = np.einsum("j,kjl->kl", _OUTPUT_ROW, states[1:])
        return M_PER_KM * np.abs(r).mean(axis=0)

    n_sub = max(1, int(np.ceil(dx / INTEGRATION_STEP_M - _RELATIVE_TOLERANCE)))
    phi_sub, gamma_sub = _zoh(a, b, dt / n_sub)
    # Transition over j sub-steps, j = 1..n_sub; the last one is the full step.
    phis = [phi_sub]
    gammas = [gamma_sub]
    for _ in range(n_sub - 1):
        phis.append(phi_sub @ phis[-1])
        gammas.append(phi_sub @ gammas[-1] + gamma_sub)
    states = _modal_recursion(a, phis[-1], gammas[-1], x0, slopes)
    c_phi = np.array([_OUTPUT_ROW @ p for p in phis])  # (n_sub, 4)
    c_gamma = np.array([_OUTPUT_ROW @ g for g in gammas])  # (n_sub,)
    # r at sub-step j of step k, from the state at the start of step k.
    r_sub = np.einsum("jm,kml->kjl", c_phi, states[:-1]) + c_gamma[None, :, None] * slopes[:, None, :]
    r0 = (_OUTPUT_ROW @ x0)[np.newaxis, :]
    r = np.concatenate([r0, r_sub.reshape(n_slopes * n_sub, -1)], axis=0)
    return M_PER_KM * _rectified_mean_continuous(r)


def _check_length(n: int, dx: float, base: float) -> None:
    """Require at least two smoothed slopes, i.e. a profile longer than the base."""
    if n < 2:
        raise ValueError(f"profile too short: {n} sample(s), at least 2 are needed")
    if _smoothed_slopes(np.zeros((n, 1)), dx, base).shape[0] < 2:
        raise ValueError(
            f"profile too short: it spans {(n - 1) * dx:.6g} m, which must exceed the "
            f"smoothing base ({max(base, dx):.6g} m) by at least one sample interval"
        )


def _check_parameters(dx_m, speed_kmh, smoothing_base_m, init_length_m, averaging):
    return (
        _positive(dx_m, "dx_m"),
        _positive(speed_kmh, "speed_kmh"),
        _non_negative(smoothing_base_m, "smoothing_base_m"),
        _positive(init_length_m, "init_length_m"),
        _check_averaging(averaging),
    )


def iri(
    profile_m,
    dx_m: float,
    *,
    speed_kmh: float = GOLDEN_CAR.speed_kmh,
    smoothing_base_m: float = GOLDEN_CAR.smoothing_base_m,
    init_length_m: float = GOLDEN_CAR.init_length_m,
    averaging: str = "continuous",
) -> float:
    """International Roughness Index of one longitudinal profile (ASTM E1926).

    Parameters
    ----------
    profile_m : array_like, shape (n,)
        Profile heights, m, equally spaced along the track.  Must be finite:
        fill gaps first (see :func:`iri_lanes` for a gap-filling variant).
    dx_m : float
        Sample interval, m, > 0.
    speed_kmh : float, optional
        Simulated speed, km/h.  The IRI is defined at 80 km/h; other speeds
        give the golden car's response at that speed (not an IRI).
    smoothing_base_m : float, optional
        Moving-average base, m (applied when ``dx_m`` is shorter); 0
        disables it.
    init_length_m : float, optional
        Length whose average slope initialises the car, m.  A profile
        shorter than this is initialised with its whole average slope, and
        its IRI is indicative only.
    averaging : {"continuous", "samples"}, optional
        ``"continuous"`` (default) integrates the rectified slope over the
        distance; ``"samples"`` is the E1926 mean over sample instants.  See
        the module docstring.

    Returns
    -------
    float
        IRI, m/km (= mm/m).  Computed over the ``n_slopes * dx_m`` of
        travel for which a smoothed slope exists (the last base length is
        only looked ahead at).

    Raises
    ------
    ValueError
        If the profile is not 1-D, holds NaN or infinite values, is not
        longer than the smoothing base, or a parameter is out of range.
    """
    z = np.asarray(profile_m, dtype=np.float64)
    if z.ndim != 1:
        raise ValueError(
            f"profile_m must be 1-D, got shape {z.shape}; use iri_lanes() for a grid"
        )
    dx, speed, base, init, averaging = _check_parameters(
        dx_m, speed_kmh, smoothing_base_m, init_length_m, averaging
    )
    _check_finite(z, "profile_m")
    return float(_simulate(z[:, np.newaxis], dx, speed, base, init, averaging)[0])


def _fill_short_gaps(col: np.ndarray, max_gap_samples: int) -> np.ndarray:
    """Linearly interpolate interior NaN runs of at most ``max_gap_samples``.

    Runs touching either end of the lane, and longer runs, are left NaN.
    """
    bad = np.isnan(col)
    if not bad.any() or bad.all():
        return col
    out = col.copy()
    edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)  # exclusive
    use = (starts > 0) & (stops < col.size) & (stops - starts <= max_gap_samples)
    starts, stops = starts[use], stops[use]
    if starts.size:
        # All runs at once, between their two valid neighbours, as np.interp would do it one run
        # at a time (a run-by-run interp over the lane's valid samples made scattered dropouts on
        # a long road cost runs x samples).
        lengths = stops - starts
        first = np.repeat(np.cumsum(lengths) - lengths, lengths)
        idx = np.repeat(starts, lengths) + (np.arange(int(lengths.sum())) - first)
        left, right = np.repeat(starts - 1, lengths), np.repeat(stops, lengths)
        slope = (col[right] - col[left]) / (right - left).astype(np.float64)
        out[idx] = slope * (idx - left).astype(np.float64) + col[left]
    return out


def iri_lanes(
    z_grid,
    dx_m: float,
    *,
    max_gap_m: float = 0.02,
    speed_kmh: float = GOLDEN_CAR.speed_kmh,
    smoothing_base_m: float = GOLDEN_CAR.smoothing_base_m,
    init_length_m: float = GOLDEN_CAR.init_length_m,
    averaging: str = "continuous",
) -> np.ndarray:
    """IRI of every lane (column) of a road grid ``z[ix, iy]``.

    Parameters
    ----------
    z_grid : array_like, shape (nx, ny)
        Heights, m; axis 0 along the track at spacing ``dx_m``.  NaN marks
        missing data.
    dx_m : float
        Along-track sample interval, m, > 0.
    max_gap_m : float, optional
        Interior runs of NaN spanning at most this length (number of missing
        samples times ``dx_m``) are filled by linear interpolation between
        their neighbours.  A lane that still holds NaN afterwards (a longer
        gap, or missing data at either end) gets a NaN IRI.
    speed_kmh, smoothing_base_m, init_length_m, averaging
        As in :func:`iri`.

    Returns
    -------
    ndarray, shape (ny,)
        IRI per lane, m/km; NaN for lanes skipped because of missing data.

    Raises
    ------
    ValueError
        If ``z_grid`` is not 2-D, holds infinite values, is too short, or a
        parameter is out of range.
    """
    z = np.asarray(z_grid, dtype=np.float64)
    if z.ndim != 2:
        raise ValueError(f"z_grid must be 2-D (nx, ny), got shape {z.shape}")
    dx, speed, base, init, averaging = _check_parameters(
        dx_m, speed_kmh, smoothing_base_m, init_length_m, averaging
    )
    max_gap = _non_negative(max_gap_m, "max_gap_m")
    if np.isinf(z).any():
        raise ValueError("z_grid contains infinite values; only NaN may mark missing data")
    max_gap_samples = int(np.floor(max_gap / dx + _RELATIVE_TOLERANCE))
    filled = z.copy()
    if max_gap_samples > 0:
        for j in range(z.shape[1]):
            filled[:, j] = _fill_short_gaps(z[:, j], max_gap_samples)
    _check_length(z.shape[0], dx, base)
    valid = np.flatnonzero(~np.isnan(filled).any(axis=0))
    out = np.full(z.shape[1], np.nan)
    for block in column_blocks(z.shape[0], valid.size):
        cols = valid[block]
        out[cols] = _simulate(filled[:, cols], dx, speed, base, init, averaging)
    return out
