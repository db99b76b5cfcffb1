"""Tests of roadtex.surface.iri (ASTM E1926 International Roughness Index)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from roadtex.surface.iri import (
    GOLDEN_CAR,
    golden_car_slope_response,
    iri,
    iri_lanes,
    iri_sinusoid_closed_form,
)

BASE_M = GOLDEN_CAR.smoothing_base_m


def _sine(length_m, dx_m, amplitude_m, wavelength_m, phase=0.0):
    x = np.arange(0.0, length_m + dx_m / 2, dx_m)
    return amplitude_m * np.sin(2 * np.pi * x / wavelength_m + phase)


def _n_slopes(n_samples, dx_m):
    """Slopes E1926 forms from n samples (whole-sample base, as in these tests)."""
    return n_samples - max(1, round(BASE_M / dx_m))


def _steady_state_iri(z, dx_m, prefix_m):
    """IRI over [prefix_m, end], free of the start-up transient.

    The simulation of a prefix is the start of the simulation of the whole
    profile (same initialisation, same slopes), so the accumulated rectified
    slope over the tail is the difference of the two accumulations.
    """
    n1 = int(round(prefix_m / dx_m)) + 1
    total = iri(z, dx_m) * _n_slopes(z.size, dx_m)
    head = iri(z[:n1], dx_m) * _n_slopes(n1, dx_m)
    return (total - head) / (_n_slopes(z.size, dx_m) - _n_slopes(n1, dx_m))


def _class_d_profile(length_m, dx_m, seed, n_max=10.0):
    """ISO 8608 class-D-like profile: Gd(n) = 1024e-6 (n / 0.1)^-2 m^3, 0.01..n_max c/m."""
    rng = np.random.default_rng(seed)
    dn = 1.0 / length_m
    n = np.arange(0.01, n_max + dn / 2, dn)
    psd = 1024e-6 * (n / 0.1) ** -2
    amp = np.sqrt(2.0 * psd * dn)
    phase = rng.uniform(0.0, 2 * np.pi, n.size)
    x = np.arange(0.0, length_m + dx_m / 2, dx_m)
    z = np.zeros_like(x)
    for i in range(0, n.size, 256):
        sl = slice(i, i + 256)
        z += (amp[sl, None] * np.cos(2 * np.pi * n[sl, None] * x[None, :] + phase[sl, None])).sum(0)
    return z


# ---------------------------------------------------------------------------
# Closed form vs time simulation
# ---------------------------------------------------------------------------

CASES = [
    (dx, lam, amp)
    for dx in (0.05, 0.25)
    for lam, amp in ((0.5, 0.001), (1.0, 0.002), (2.0, 0.003), (5.0, 0.005), (10.0, 0.004), (20.0, 0.005))
    if lam > 2 * dx  # 0.5 m at 0.25 m spacing is the Nyquist wavelength
]


@pytest.mark.parametrize("dx, lam, amp", CASES)
def test_steady_state_matches_closed_form(dx, lam, amp):
    z = _sine(500.0, dx, amp, lam)
    measured = _steady_state_iri(z, dx, prefix_m=200.0)
    expected = iri_sinusoid_closed_form(amp, lam, dx_m=dx)
    assert measured == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("dx, lam, amp", CASES)
def test_long_profile_matches_closed_form_including_transient(dx, lam, amp):
    z = _sine(1000.0, dx, amp, lam, phase=0.3)
    expected = iri_sinusoid_closed_form(amp, lam, dx_m=dx)
    assert iri(z, dx) == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("lam", [1.0, 2.0, 5.0, 10.0, 20.0])
def test_fine_sampling_matches_continuous_closed_form(lam):
    # At 50 mm spacing the sampled reconstruction costs < 0.5 % for lambda >= 1 m.
    z = _sine(500.0, 0.05, 0.002, lam)
    measured = _steady_state_iri(z, 0.05, prefix_m=200.0)
    assert measured == pytest.approx(iri_sinusoid_closed_form(0.002, lam), rel=0.006)


def test_hold_factor_is_real_at_coarse_sampling():
    # 1 m wavelength sampled every 0.25 m: the held slope loses ~10 %, which
    # the dx-aware closed form predicts and the continuous one does not.
    z = _sine(500.0, 0.25, 0.002, 1.0)
    measured = _steady_state_iri(z, 0.25, prefix_m=200.0)
    continuous = iri_sinusoid_closed_form(0.002, 1.0)
    assert measured < 0.93 * continuous
    assert measured == pytest.approx(iri_sinusoid_closed_form(0.002, 1.0, dx_m=0.25), rel=0.01)


def test_samples_averaging_is_phase_biased_for_coarse_tones():
    # 8 samples per wavelength: the E1926 sample mean of |r| depends on where
    # the samples fall on the rectified sine; the integral does not.
    dx, lam, amp = 0.25, 2.0, 0.002
    expected = iri_sinusoid_closed_form(amp, lam, dx_m=dx)
    sample_errors = []
    for phase in (0.0, 0.2, 0.4, 0.6):
        z = _sine(500.0, dx, amp, lam, phase=phase)
        n1 = 801
        assert _steady_state_iri(z, dx, prefix_m=200.0) == pytest.approx(expected, rel=0.002)
        total = iri(z, dx, averaging="samples") * (z.size - 1)
        head = iri(z[:n1], dx, averaging="samples") * (n1 - 1)
        sample_errors.append((total - head) / (z.size - n1) / expected - 1.0)
    assert max(abs(e) for e in sample_errors) > 0.02


def test_closed_form_formula():
    lam, amp = 3.0, 0.004
    h = abs(golden_car_slope_response(lam))
    sinc = np.sin(np.pi * BASE_M / lam) / (np.pi * BASE_M / lam)
    expected = 1000.0 * (2 / np.pi) * (2 * np.pi * amp / lam) * sinc * h
    assert iri_sinusoid_closed_form(amp, lam) == pytest.approx(expected, rel=1e-12)
    # Linear in amplitude, insensitive to its sign, vectorised.
    out = iri_sinusoid_closed_form(np.array([amp, -2 * amp]), lam)
    assert out == pytest.approx([expected, 2 * expected], rel=1e-12)


def test_slope_response_limits_and_types():
    h = golden_car_slope_response(15.0)
    assert isinstance(h, complex)
    arr = golden_car_slope_response([1e4, 15.0, 1e-3])
    assert arr.shape == (3,)
    assert abs(arr[0]) < 1e-3 and abs(arr[2]) < 1e-3
    assert abs(arr[1]) > 1.0
    with pytest.raises(ValueError, match="wavelength"):
        golden_car_slope_response(0.0)


# ---------------------------------------------------------------------------
# Golden-car parameters and resonances
# ---------------------------------------------------------------------------


def test_golden_car_constants():
    assert (GOLDEN_CAR.k1, GOLDEN_CAR.k2, GOLDEN_CAR.c, GOLDEN_CAR.mu) == (653.0, 63.3, 6.0, 0.15)
    assert (GOLDEN_CAR.speed_kmh, GOLDEN_CAR.smoothing_base_m, GOLDEN_CAR.init_length_m) == (
        80.0,
        0.25,
        11.0,
    )


def test_slope_response_against_equations_of_motion():
    # Solve the two complex equations of motion directly for Z_s, Z_u.
    k1, k2, c, mu = 653.0, 63.3, 6.0, 0.15
    for lam in (0.7, 2.3, 9.0, 16.0, 40.0):
        s = 1j * 2 * np.pi * (80 / 3.6) / lam
        m = np.array([[s**2 + c * s + k2, -(c * s + k2)], [-(c * s + k2), mu * s**2 + c * s + k2 + k1]])
        zs, zu = np.linalg.solve(m, np.array([0.0, k1]))
        assert golden_car_slope_response(lam) == pytest.approx(zs - zu, rel=1e-12)


def test_two_resonances_body_and_wheel_hop():
    lam = np.geomspace(0.3, 300.0, 100_000)
    gain = np.abs(golden_car_slope_response(lam))
    inner = gain[1:-1]
    peaks = np.flatnonzero((inner > gain[:-2]) & (inner > gain[2:])) + 1
    assert peaks.size == 2, lam[peaks]
    wheel, body = sorted(lam[peaks])
    v = GOLDEN_CAR.speed_kmh / 3.6
    # Body bounce ~1.4 Hz -> ~16 m, wheel hop ~10 Hz -> ~2.3 m at 80 km/h
    # (the textbook IRI sensitivity peaks are quoted as ~15 m and ~2.4 m).
    assert 12.0 < body < 20.0
    assert 1.2 < v / body < 1.8
    assert 1.8 < wheel < 3.0
    assert 8.0 < v / wheel < 12.0
    assert body == pytest.approx(15.78, rel=0.01)
    assert wheel == pytest.approx(2.292, rel=0.01)
    # Both peaks amplify (gain > 1) and dominate the rest of the band.
    assert gain[peaks].min() > 1.4
    assert gain[(lam < 0.8) | (lam > 60.0)].max() < 0.5


# ---------------------------------------------------------------------------
# Invariances
# ---------------------------------------------------------------------------


def _smooth_profile(length_m, dx_m):
    rng = np.random.default_rng(7)
    lam = np.geomspace(2.0, 50.0, 40)
    amp = 1e-3 * (lam / 10.0)
    phase = rng.uniform(0.0, 2 * np.pi, lam.size)
    x = np.arange(0.0, length_m + dx_m / 2, dx_m)
    return (amp[:, None] * np.sin(2 * np.pi * x[None, :] / lam[:, None] + phase[:, None])).sum(0)


def test_independent_of_sample_interval():
    fine = iri(_smooth_profile(300.0, 0.025), 0.025)
    coarse = iri(_smooth_profile(300.0, 0.1), 0.1)
    assert fine > 1.0
    assert coarse == pytest.approx(fine, rel=0.01)


def test_random_profile_nearly_independent_of_sample_interval():
    # Broad band (up to 1 cycle/m), non-integer base/dx at 0.1 m.
    fine = iri(_class_d_profile(200.0, 0.025, seed=1, n_max=1.0), 0.025)
    coarse = iri(_class_d_profile(200.0, 0.1, seed=1, n_max=1.0), 0.1)
    assert coarse == pytest.approx(fine, rel=0.01)


def test_flat_profile_is_zero():
    assert iri(np.zeros(2001), 0.05) == 0.0
    assert iri(np.full(2001, 3.7), 0.05) == pytest.approx(0.0, abs=1e-12)


def test_ramp_is_absorbed_by_initialisation():
    x = np.arange(0.0, 100.0, 0.05)
    assert iri(0.03 * x + 1.0, 0.05) == pytest.approx(0.0, abs=1e-9)
    z = _smooth_profile(100.0, 0.05)
    assert iri(z + 0.02 * np.arange(z.size) * 0.05, 0.05) == pytest.approx(iri(z, 0.05), rel=1e-9)


@pytest.mark.parametrize("k", [3.0, 0.01, -2.0])
def test_linearity(k):
    z = _class_d_profile(60.0, 0.05, seed=3)
    assert iri(k * z, 0.05) == pytest.approx(abs(k) * iri(z, 0.05), rel=1e-9)


def test_samples_averaging_matches_reference_loop():
    """averaging='samples' is the E1926 recursion; check against a plain loop."""
    dx = 0.05
    z = _class_d_profile(30.0, dx, seed=4)
    k1, k2, c, mu = 653.0, 63.3, 6.0, 0.15
    a = np.array(
        [
            [0, 1, 0, 0],
            [-k2, -c, k2, c],
            [0, 0, 0, 1],
            [k2 / mu, c / mu, -(k1 + k2) / mu, -c / mu],
        ]
    )
    b = np.array([0, 0, 0, k1 / mu])
    dt = dx / (80 / 3.6)
    phi = scipy.linalg.expm(a * dt)
    gamma = np.linalg.solve(a, (phi - np.eye(4)) @ b)
    k = 5
    slopes = (z[k:] - z[:-k]) / (k * dx)
    s0 = (z[220] - z[0]) / 11.0
    state = np.array([s0, 0.0, s0, 0.0])
    total = 0.0
    for u in slopes:
        state = phi @ state + gamma * u
        total += abs(state[0] - state[2])
    expected = 1000.0 * total / slopes.size
    assert iri(z, dx, averaging="samples") == pytest.approx(expected, rel=1e-10)
    # On a broad-band profile the integral and the sample mean agree closely.
    assert iri(z, dx) == pytest.approx(expected, rel=0.005)


def test_short_profile_uses_whole_average_slope():
    x = np.arange(0.0, 5.0, 0.05)  # shorter than the 11 m initialisation
    assert iri(0.01 * x, 0.05) == pytest.approx(0.0, abs=1e-9)
    value = iri(0.002 * np.sin(2 * np.pi * x / 2.0), 0.05)
    assert np.isfinite(value) and value > 0.0


def test_speed_changes_response():
    # 8 m at 40 km/h is 1.4 Hz (body bounce); at 80 km/h it is 2.8 Hz.
    z = _sine(300.0, 0.05, 0.002, 8.0)
    slow = iri(z, 0.05, speed_kmh=40.0)
    expected = iri_sinusoid_closed_form(0.002, 8.0, speed_kmh=40.0, dx_m=0.05)
    assert slow == pytest.approx(expected, rel=0.02)
    assert slow > 1.2 * iri(z, 0.05)


# ---------------------------------------------------------------------------
# Known order of magnitude: ISO 8608 class D
# ---------------------------------------------------------------------------


def test_class_d_profile_order_of_magnitude():
    z = _class_d_profile(200.0, 0.05, seed=2024)
    value = iri(z, 0.05)
    # Random-vibration prediction from the closed-form response:
    # IRI = 1000 sqrt(2/pi) sigma_r, sigma_r^2 = int G_slope |H sinc|^2 dn,
    # with the class-D slope PSD G_slope = (2 pi n)^2 Gd(n) = const.
    n = np.linspace(0.01, 10.0, 200_001)
    gain = np.abs(golden_car_slope_response(1.0 / n)) * np.abs(np.sinc(BASE_M * n))
    g_slope = (2 * np.pi * 0.1) ** 2 * 1024e-6
    predicted = 1000.0 * np.sqrt(2 / np.pi) * np.sqrt(np.trapezoid(g_slope * gain**2, n))
    assert 10.0 < value < 25.0
    assert value == pytest.approx(predicted, rel=0.06)


# ---------------------------------------------------------------------------
# Lanes
# ---------------------------------------------------------------------------


def _grid():
    dx = 0.01
    x = np.arange(0.0, 40.0, dx)
    lanes = [0.002 * np.sin(2 * np.pi * x / lam) for lam in (2.0, 5.0, 10.0, 3.0, 7.0)]
    return np.stack(lanes, axis=1), dx


def test_iri_lanes_matches_iri_per_column():
    z, dx = _grid()
    out = iri_lanes(z, dx)
    assert out.shape == (z.shape[1],)
    for j in range(z.shape[1]):
        assert out[j] == pytest.approx(iri(z[:, j], dx), rel=1e-10)


def test_iri_lanes_fills_short_gaps_and_skips_bad_lanes():
    z, dx = _grid()
    reference = iri_lanes(z, dx)
    holed = z.copy()
    holed[1000:1002, 0] = np.nan  # 2 samples = 20 mm: filled
    holed[1500:1510, 1] = np.nan  # 100 mm: lane skipped
    holed[:1, 2] = np.nan  # at the start: cannot interpolate, lane skipped
    holed[-1:, 4] = np.nan  # at the end: lane skipped
    out = iri_lanes(holed, dx)
    assert out[0] == pytest.approx(reference[0], rel=1e-3)
    assert np.isnan(out[1]) and np.isnan(out[2]) and np.isnan(out[4])
    assert out[3] == pytest.approx(reference[3], rel=1e-12)
    # A longer tolerance fills lane 1.
    assert iri_lanes(holed, dx, max_gap_m=0.1)[1] == pytest.approx(reference[1], rel=1e-2)
    # The input is not modified.
    assert np.isnan(holed[1000, 0])


def test_iri_lanes_all_bad_gives_all_nan():
    z, dx = _grid()
    z[5:200] = np.nan
    assert np.isnan(iri_lanes(z, dx)).all()


# ---------------------------------------------------------------------------
# Bad input
# ---------------------------------------------------------------------------


def test_nan_rejected_with_message():
    z = np.zeros(1000)
    z[17] = np.nan
    with pytest.raises(ValueError, match=r"NaN.*index 17.*fill"):
        iri(z, 0.05)
    z[17] = np.inf
    with pytest.raises(ValueError, match="infinite"):
        iri(z, 0.05)


def test_two_dimensional_rejected():
    with pytest.raises(ValueError, match="1-D"):
        iri(np.zeros((100, 2)), 0.05)
    with pytest.raises(ValueError, match="2-D"):
        iri_lanes(np.zeros(100), 0.05)


@pytest.mark.parametrize("dx", [0.0, -0.05, np.nan, np.inf])
def test_bad_sample_interval(dx):
    with pytest.raises(ValueError, match="dx_m"):
        iri(np.zeros(1000), dx)
    with pytest.raises(ValueError, match="dx_m"):
        iri_lanes(np.zeros((1000, 2)), dx)


@pytest.mark.parametrize("n, dx", [(1, 0.05), (5, 0.05), (6, 0.05), (2, 0.3)])
def test_too_short(n, dx):
    with pytest.raises(ValueError, match="too short"):
        iri(np.zeros(n), dx)
    with pytest.raises(ValueError, match="too short"):
        iri_lanes(np.zeros((n, 3)), dx)


def test_shortest_accepted_profile():
    assert iri(np.zeros(7), 0.05) == 0.0  # 0.30 m > 0.25 m base
    assert iri(np.zeros(3), 0.3) == 0.0


def test_bad_options():
    z = np.zeros(1000)
    with pytest.raises(ValueError, match="averaging"):
        iri(z, 0.05, averaging="mean")
    with pytest.raises(ValueError, match="speed_kmh"):
        iri(z, 0.05, speed_kmh=0.0)
    with pytest.raises(ValueError, match="smoothing_base_m"):
        iri(z, 0.05, smoothing_base_m=-1.0)
    with pytest.raises(ValueError, match="init_length_m"):
        iri(z, 0.05, init_length_m=0.0)
    with pytest.raises(ValueError, match="max_gap_m"):
        iri_lanes(np.zeros((1000, 2)), 0.05, max_gap_m=-0.01)
