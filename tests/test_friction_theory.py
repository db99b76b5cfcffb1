"""Friction theory: GW statistics, Klueppel hysteresis friction, Persson friction, flash temperature.

Checks follow ../shared/notes/friction.md: GW reference values, the static
limit of Persson's G(q), dimensionless results under a change of unit system,
closed forms, typical magnitudes and the short-wavelength cut-off sensitivity.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy import integrate, special

from roadtex.friction.greenwood import (
    F_n,
    SummitStatistics,
    penetration_depth,
    spectral_moments,
)
from roadtex.friction.hysteresis import (
    KLUEPPEL_PREFACTOR,
    HysteresisParams,
    hysteresis_friction,
    profile_psd_from_isotropic,
    temporal_height_psd,
    temporal_slope_psd,
)
from roadtex.friction.persson import (
    PERSSON_2006_GAMMA,
    PerssonParams,
    flash_temperature_rise_K,
    persson_friction,
    persson_friction_batch,
)

# Surface and load of the brief: self-affine, H = 0.8, q0 = 2 pi / 10 mm, q1 = pi / 0.12 mm.
HURST = 0.8
Q0_RADPM = 2 * math.pi / 10e-3
Q1_RADPM = math.pi / 0.12e-3
Q1_COARSE_RADPM = math.pi / 0.24e-3
SIGMA0_PA = 0.3e6
SPEEDS_M_S = (0.01, 0.05, 0.2)
MM_PER_M = 1e3
MPA_PER_PA = 1e-6


# ---------------------------------------------------------------------------
# Stand-ins for the rubber models (roadtex.friction.rubber is written elsewhere)
# ---------------------------------------------------------------------------


class ZenerStandIn:
    """E(w) = E_e + (E_m - E_e) i w tau / (1 + i w tau)."""

    def __init__(self, E_e_Pa, E_m_Pa, tau_s):
        self.E_e, self.E_m, self.tau = E_e_Pa, E_m_Pa, tau_s

    def modulus(self, omega_rad_s):
        iwt = 1j * np.asarray(omega_rad_s, dtype=float) * self.tau
        return self.E_e + (self.E_m - self.E_e) * iwt / (1 + iwt)


class ConstantModulus:
    """Frequency-independent complex modulus."""

    def __init__(self, E_Pa: complex):
        self.E = complex(E_Pa)

    def modulus(self, omega_rad_s):
        return np.full(np.shape(omega_rad_s), self.E, dtype=complex)


class BroadPronyStandIn:
    """Tread-like broad compound: Maxwell branches with weights ~ tau^-1/2.

    Weights falling as ``tau^-alpha`` give ``|E| ~ omega^alpha`` and
    ``tan delta -> tan(alpha pi / 2) = 1`` for ``alpha = 1/2`` inside the
    relaxation band: tan delta 0.75-1 from 10 to 1e6 rad/s, |E| 5-1350 MPa.
    """

    def __init__(self, E_e_Pa=1e6, weight_Pa=1e6, alpha=0.5, log10_tau_s=(-9, 3), per_decade=2):
        lo, hi = log10_tau_s
        self.tau = np.logspace(lo, hi, (hi - lo) * per_decade + 1)
        self.E_e = E_e_Pa
        self.E_k = weight_Pa * self.tau ** (-alpha) / per_decade

    def modulus(self, omega_rad_s):
        iwt = 1j * np.asarray(omega_rad_s, dtype=float)[..., None] * self.tau
        return self.E_e + (self.E_k * iwt / (1 + iwt)).sum(axis=-1)


class ScaledModulus:
    """The same rubber with its modulus expressed in another pressure unit."""

    def __init__(self, rubber, factor):
        self.rubber, self.factor = rubber, factor

    def modulus(self, omega_rad_s):
        return self.factor * self.rubber.modulus(omega_rad_s)


class ShiftedRubber:
    """E_ref(omega * shift): what an aT shift must reproduce."""

    def __init__(self, rubber, shift):
        self.rubber, self.shift = rubber, shift

    def modulus(self, omega_rad_s):
        return self.rubber.modulus(np.asarray(omega_rad_s) * self.shift)


def self_affine_psd(rms_m=0.2e-3, hurst=HURST, q0=Q0_RADPM, q1=Q1_RADPM, n=400):
    """C = C0 (q/q0)^(-2(1+H)) on [q0, q1], scaled so that 2 pi int q C dq = rms^2 exactly."""
    q = np.geomspace(q0, q1, n)
    exponent = 2 * (1 + hurst)
    # 2 pi C0 q0^e int q^(1-e) dq over [q0, q1]
    band = q0**exponent * (q0 ** (2 - exponent) - q1 ** (2 - exponent)) / (exponent - 2)
    C0 = rms_m**2 / (2 * math.pi * band)
    return q, C0 * (q / q0) ** (-exponent)


def to_mm(q_radpm, C_m4):
    return q_radpm / MM_PER_M, C_m4 * MM_PER_M**4


# ---------------------------------------------------------------------------
# Greenwood-Williamson
# ---------------------------------------------------------------------------

# The note's values with the unit of their last quoted digit: 1e-4 relative,
# or half that unit where the note quotes fewer digits (h = 3: 3.82e-4, 2.64e-4).
GW_REFERENCE = {
    0.0: ((0.5, 1e-5), (0.39894, 1e-5), (0.43002, 1e-5)),
    1.0: ((0.15866, 1e-5), (0.08332, 1e-5), (0.07567, 1e-5)),
    2.0: ((0.02275, 1e-5), (0.008491, 1e-6), (0.006648, 1e-6)),
    3.0: ((0.00135, 1e-5), (3.82e-4, 1e-6), (2.64e-4, 1e-6)),
}


@pytest.mark.parametrize("h", sorted(GW_REFERENCE))
def test_gw_functions_match_the_note(h):
    for n, (ref, last_digit) in zip((0, 1, 1.5), GW_REFERENCE[h]):
        got = F_n(h, n)
        tol = max(1e-4 * ref, 0.5 * last_digit)
        assert abs(got - ref) <= tol, (h, n, got, ref)


def _F_quad(h, n):
    return integrate.quad(lambda s: (s - h) ** n * np.exp(-s * s / 2) / math.sqrt(2 * math.pi), h, np.inf,
                          epsabs=0, epsrel=1e-13, limit=200)[0]


def test_gw_functions_against_quadrature_and_closed_forms():
    h = np.array([[-3.0, -1.0, 0.0], [0.5, 2.0, 4.0]])
    for n in (0, 1, 1.5, 2, 2.5):
        got = F_n(h, n)
        assert got.shape == h.shape
        want = np.vectorize(_F_quad)(h, n)
        np.testing.assert_allclose(got, want, rtol=1e-10)
    phi = np.exp(-h * h / 2) / math.sqrt(2 * math.pi)
    F0 = 0.5 * special.erfc(h / math.sqrt(2))
    np.testing.assert_allclose(F_n(h, 0), F0, rtol=1e-14)
    np.testing.assert_allclose(F_n(h, 1), phi - h * F0, rtol=1e-13)
    np.testing.assert_allclose(F_n(h, 2), (1 + h * h) * F0 - h * phi, rtol=1e-10)
    assert isinstance(F_n(1.0, 1.5), float)
    with pytest.raises(ValueError, match="order"):
        F_n(0.0, -1)


def test_spectral_moments_and_mccool_summits():
    rms = 0.2e-3
    q, C = self_affine_psd(rms, n=4000)
    m0, m2, m4 = spectral_moments(q, C)
    assert m0 == pytest.approx(rms**2, rel=1e-4)
    # Power-law closed forms of pi int q^3 C and (3 pi / 4) int q^5 C.
    C0 = C[0] * Q0_RADPM ** (2 * (1 + HURST))
    m2_exact = math.pi * C0 * (Q1_RADPM ** (2 - 2 * HURST) - Q0_RADPM ** (2 - 2 * HURST)) / (2 - 2 * HURST)
    m4_exact = 0.75 * math.pi * C0 * (Q1_RADPM ** (4 - 2 * HURST) - Q0_RADPM ** (4 - 2 * HURST)) / (4 - 2 * HURST)
    assert m2 == pytest.approx(m2_exact, rel=1e-4)
    assert m4 == pytest.approx(m4_exact, rel=1e-4)
    s = SummitStatistics.from_psd(q, C)
    alpha = m0 * m4 / m2**2
    assert s.summit_density_per_m2 == pytest.approx(m4 / (6 * math.pi * math.sqrt(3) * m2))
    assert s.summit_radius_m == pytest.approx(0.375 * math.sqrt(math.pi / m4))
    assert s.summit_height_rms_m == pytest.approx(math.sqrt((1 - 0.8968 / alpha) * m0))
    top = SummitStatistics.from_psd(q, C, height_rms_m=0.5 * rms)
    assert top.summit_height_rms_m < s.summit_height_rms_m


def test_penetration_depth_solves_the_load_balance():
    q, C = self_affine_psd(0.2e-3)
    summits = SummitStatistics.from_psd(q, C)
    E = 3e6 + 1e6j
    res = penetration_depth(SIGMA0_PA, E, summits, poisson_ratio=0.5)
    e_star = abs(E) / 0.75
    assert res.reduced_modulus_Pa == pytest.approx(e_star)
    sigma_back = (4 / 3 * e_star * summits.summit_density_per_m2 * math.sqrt(summits.summit_radius_m)
                  * summits.summit_height_rms_m**1.5 * F_n(res.separation_ratio, 1.5))
    assert sigma_back == pytest.approx(SIGMA0_PA, rel=1e-10)
    assert res.z_p_m == pytest.approx(summits.summit_height_rms_m * F_n(res.separation_ratio, 1.0), rel=1e-12)
    assert res.separation_m == pytest.approx(res.separation_ratio * summits.summit_height_rms_m)
    assert 0 < res.summit_contact_fraction < 1
    # A stiffer rubber penetrates less, a higher pressure more.
    assert penetration_depth(SIGMA0_PA, 10 * E, summits).z_p_m < res.z_p_m
    assert penetration_depth(3 * SIGMA0_PA, E, summits).z_p_m > res.z_p_m
    # Dimensionally consistent: the same contact in mm and MPa.
    qm, Cm = to_mm(q, C)
    res_mm = penetration_depth(SIGMA0_PA * MPA_PER_PA, E * MPA_PER_PA, SummitStatistics.from_psd(qm, Cm))
    assert res_mm.z_p_m == pytest.approx(res.z_p_m * MM_PER_M, rel=1e-9)
    assert res_mm.separation_ratio == pytest.approx(res.separation_ratio, abs=1e-9)
    print(f"\nGW: sigma_s = {summits.summit_height_rms_m * 1e3:.3f} mm, eta_s = "
          f"{summits.summit_density_per_m2 * 1e-6:.2f} /mm^2, beta = {summits.summit_radius_m * 1e3:.3f} mm, "
          f"d/sigma_s = {res.separation_ratio:.3f}, <z_p> = {res.z_p_m * 1e3:.4f} mm")


# ---------------------------------------------------------------------------
# Klueppel hysteresis friction
# ---------------------------------------------------------------------------


def test_profile_psd_parseval_and_temporal_normalisation():
    q, C = self_affine_psd(0.2e-3, n=2000)
    qx = np.geomspace(q[0] * 1e-3, q[-1], 6001)
    C1 = profile_psd_from_isotropic(qx, q, C, n_nodes=200)
    # The profile PSD vanishes beyond q1 and is flat (finite) below q0.
    total = integrate.simpson(C1 * qx, x=np.log(qx)) + C1[0] * qx[0]
    assert total == pytest.approx(2 * math.pi * integrate.trapezoid(q * C, q), rel=2e-3)
    # omega = q v: the temporal PSDs integrate to the same variances at any speed.
    v = 0.05
    omega = qx * v
    S_h = temporal_height_psd(omega, q, C, v, n_nodes=200)
    S_slope = temporal_slope_psd(omega, q, C, v, n_nodes=200)
    np.testing.assert_allclose(S_h, C1 / v, rtol=1e-12)
    np.testing.assert_allclose(S_slope, qx**2 * C1 / v, rtol=1e-12)
    slope2 = integrate.simpson(S_slope * omega, x=np.log(omega))
    assert slope2 == pytest.approx(spectral_moments(q, C)[1], rel=5e-3)


def test_hysteresis_closed_form_constant_loss_power_law():
    # E'' = const, C = C0 q^-2(1+H) on a band reaching far beyond omega_max / v so that the
    # 1-D projection is the exact power law 2 B(1/2, H + 1/2) C0 q^-(1+2H):
    #   mu = P z_p / (sigma0 v) * E'' * v * int q^3 C1 dq
    #      = 2 P z_p E'' B C0 (q_hi^(3-2H) - q_lo^(3-2H)) / (sigma0 (3 - 2H)).
    H, E2, z_p, v = HURST, 2e6, 0.1e-3, 0.05
    params = HysteresisParams(xi_m=32e-3, lambda_min_m=0.24e-3, n_omega=401, n_projection=128)
    q_lo, q_hi = 2 * math.pi / params.xi_m, 2 * math.pi / params.lambda_min_m
    q = np.geomspace(q_lo, 1e3 * q_hi, 50)
    C0 = 1e-19
    C = C0 * q ** (-2 * (1 + H))
    mu = hysteresis_friction(q, C, ConstantModulus(5e6 + 1j * E2), v, SIGMA0_PA, z_p_m=z_p, params=params).mu
    B = special.beta(0.5, H + 0.5)
    mu_exact = (2 * KLUEPPEL_PREFACTOR * z_p * E2 * B * C0
                * (q_hi ** (3 - 2 * H) - q_lo ** (3 - 2 * H)) / (SIGMA0_PA * (3 - 2 * H)))
    assert mu == pytest.approx(mu_exact, rel=1e-5)
    # Linear in E'' and z_p, independent of the storage modulus and (here) of v.
    mu_v = hysteresis_friction(q, C, ConstantModulus(9e6 + 1j * E2), 4 * v, SIGMA0_PA, z_p_m=z_p, params=params).mu
    assert mu_v == pytest.approx(mu, rel=1e-9)


def test_hysteresis_mu_is_dimensionless():
    q, C = self_affine_psd(0.2e-3)
    rubber = BroadPronyStandIn()
    zener = ZenerStandIn(10e6, 100e6, 1e-3)
    p_si = HysteresisParams()
    p_mm = HysteresisParams(xi_m=p_si.xi_m * MM_PER_M, lambda_min_m=p_si.lambda_min_m * MM_PER_M)
    qm, Cm = to_mm(q, C)
    for r in (rubber, zener):
        for v in SPEEDS_M_S:
            si = hysteresis_friction(q, C, r, v, SIGMA0_PA, params=p_si)
            mm = hysteresis_friction(qm, Cm, ScaledModulus(r, MPA_PER_PA), v * MM_PER_M, SIGMA0_PA * MPA_PER_PA,
                                     params=p_mm)
            assert mm.mu == pytest.approx(si.mu, rel=1e-9)
            assert mm.z_p_m == pytest.approx(si.z_p_m * MM_PER_M, rel=1e-9)
            assert si.mu > 0
    # The unit trap: with the temporal *height* PSD in place of the slope PSD the same
    # formula changes by (m/mm)^2 between the two unit systems, i.e. it carries m^2.
    v = 0.05
    res = hysteresis_friction(q, C, rubber, v, SIGMA0_PA, params=p_si)
    omega = np.geomspace(res.omega_min_rad_s, res.omega_max_rad_s, 401)

    def literal(qq, CC, rr, vv, s0, zp):
        S_h = temporal_height_psd(omega, qq, CC, vv)
        return KLUEPPEL_PREFACTOR * zp / (s0 * vv) * integrate.simpson(
            omega**2 * rr.modulus(omega).imag * S_h, x=np.log(omega))

    lit_si = literal(q, C, rubber, v, SIGMA0_PA, res.z_p_m)
    lit_mm = literal(qm, Cm, ScaledModulus(rubber, MPA_PER_PA), v * MM_PER_M, SIGMA0_PA * MPA_PER_PA,
                     res.z_p_m * MM_PER_M)
    assert lit_mm / lit_si == pytest.approx(MM_PER_M**2, rel=1e-9)


def test_hysteresis_temperature_shift_and_config():
    q, C = self_affine_psd(0.2e-3)
    rubber = BroadPronyStandIn()
    shift = 0.01  # warmer rubber: the loss curve moves to higher frequencies

    def aT(T_C):
        return shift if T_C == 45.0 else 1.0

    hot = hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA, temperature_C=45.0, aT=aT)
    ref = hysteresis_friction(q, C, ShiftedRubber(rubber, shift), 0.05, SIGMA0_PA)
    cold = hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA, temperature_C=20.0, aT=aT)
    assert hot.mu == pytest.approx(ref.mu, rel=1e-12)
    assert cold.mu == pytest.approx(hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA).mu, rel=1e-12)
    assert hot.mu != pytest.approx(cold.mu, rel=1e-3)
    with pytest.raises(ValueError, match="both temperature_C and aT"):
        hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA, temperature_C=45.0)
    assert HysteresisParams.from_config({"lambda_min_m": 0.5e-3}).lambda_min_m == 0.5e-3
    with pytest.raises(ValueError, match="'lambda_mm'"):
        HysteresisParams.from_config({"lambda_mm": 0.5})


# ---------------------------------------------------------------------------
# Persson
# ---------------------------------------------------------------------------


def test_persson_static_limit_of_G():
    q, C = self_affine_psd(0.2e-3, n=50)
    E, nu = 4e6 + 0.5e6j, 0.5
    res = persson_friction(q, C, ConstantModulus(E), 0.05, SIGMA0_PA, params=PerssonParams(n_q=4001, n_phi=8))
    C0 = C[0] * Q0_RADPM ** (2 * (1 + HURST))
    e = 2 - 2 * HURST
    int_q3C = C0 * (res.q_radpm**e - Q0_RADPM**e) / e
    G_static = math.pi / 4 * (abs(E) / ((1 - nu**2) * SIGMA0_PA)) ** 2 * int_q3C
    np.testing.assert_allclose(res.G[1:], G_static[1:], rtol=1e-6)
    assert res.G[0] == 0 and res.P[0] == 1
    # Constant E: mu = 2 E'' / ((1 - nu^2) sigma0) int q^3 C P dq, P = erf(1 / (2 sqrt(G))).
    scale = math.pi / 4 * (abs(E) / ((1 - nu**2) * SIGMA0_PA)) ** 2 * C0

    def integrand(qq):
        G = scale * (qq**e - Q0_RADPM**e) / e
        P = special.erf(0.5 / math.sqrt(G)) if G > 0 else 1.0
        return qq**3 * C0 * qq ** (-2 * (1 + HURST)) * P

    exact = 2 * E.imag / ((1 - nu**2) * SIGMA0_PA) * integrate.quad(integrand, Q0_RADPM, Q1_RADPM, limit=200,
                                                                     epsrel=1e-10)[0]
    assert res.mu == pytest.approx(exact, rel=1e-6)


def test_persson_mu_vanishes_with_the_loss_modulus():
    q, C = self_affine_psd(0.2e-3)
    mus = [persson_friction(q, C, ConstantModulus(5e6 * (1 + 1j * eps)), 0.05, SIGMA0_PA).mu
           for eps in (0.1, 0.01, 0.001, 0.0)]
    assert mus[-1] == 0.0
    assert mus[0] > mus[1] > mus[2] > 0
    assert mus[2] / 0.001 == pytest.approx(mus[1] / 0.01, rel=1e-3)  # linear in E'' as E'' -> 0
    # A Zener element whose relaxation strength goes to zero is purely elastic.
    zeners = [persson_friction(q, C, ZenerStandIn(5e6, 5e6 * (1 + d), 1e-3), 0.05, SIGMA0_PA).mu
              for d in (1.0, 0.1, 0.01, 0.0)]
    assert zeners[0] > zeners[1] > zeners[2] > zeners[3] == 0.0


def test_persson_batch_is_the_single_call_exactly():
    # The force table's truth tabulates hundreds of footprints per speed through the batch.
    q, C = self_affine_psd(0.2e-3)
    rows = np.vstack([C, 2.0 * C, C * (q / q[0]) ** -0.3])
    sigma = np.array([SIGMA0_PA, 0.5 * SIGMA0_PA, 3.0 * SIGMA0_PA])
    rubber = ZenerStandIn(5e6, 1e7, 1e-3)
    batch = persson_friction_batch(q, rows, rubber, 0.05, sigma)
    single = [persson_friction(q, c, rubber, 0.05, s).mu for c, s in zip(rows, sigma)]
    np.testing.assert_array_equal(batch, single)
    with pytest.raises(ValueError, match="sigma0_Pa"):
        persson_friction_batch(q, rows, rubber, 0.05, [SIGMA0_PA, -1.0, SIGMA0_PA])
    with pytest.raises(ValueError, match="one per PSD"):
        persson_friction_batch(q, rows, rubber, 0.05, [SIGMA0_PA, SIGMA0_PA])
    with pytest.raises(ValueError, match="at least one"):
        persson_friction_batch(q, np.empty((0, q.size)), rubber, 0.05, SIGMA0_PA)


def test_persson_mu_is_dimensionless():
    q, C = self_affine_psd(0.2e-3)
    qm, Cm = to_mm(q, C)
    for r in (BroadPronyStandIn(), ZenerStandIn(10e6, 10e9, 1e-4)):
        for gamma in (1.0, PERSSON_2006_GAMMA):
            for v in SPEEDS_M_S:
                si = persson_friction(q, C, r, v, SIGMA0_PA, params=PerssonParams(gamma=gamma))
                mm = persson_friction(qm, Cm, ScaledModulus(r, MPA_PER_PA), v * MM_PER_M, SIGMA0_PA * MPA_PER_PA,
                                      params=PerssonParams(gamma=gamma))
                assert mm.mu == pytest.approx(si.mu, rel=1e-9)
                np.testing.assert_allclose(mm.G, si.G, rtol=1e-9)


def test_persson_typical_magnitude_and_cutoff_sensitivity():
    rubber = BroadPronyStandIn()
    print("\nPersson mu (broad compound, H = 0.8, sigma0 = 0.3 MPa); "
          "drop when q1 goes from pi/0.12 mm to pi/0.24 mm; Klueppel mu_H for comparison")
    for rms in (0.1e-3, 0.2e-3, 0.3e-3):
        q, C = self_affine_psd(rms)
        for v in SPEEDS_M_S:
            fine = persson_friction(q, C, rubber, v, SIGMA0_PA).mu
            coarse = persson_friction(q, C, rubber, v, SIGMA0_PA, params=PerssonParams(q1_radpm=Q1_COARSE_RADPM)).mu
            corrected = persson_friction(q, C, rubber, v, SIGMA0_PA, params=PerssonParams(gamma=PERSSON_2006_GAMMA)).mu
            kh = hysteresis_friction(q, C, rubber, v, SIGMA0_PA)
            print(f"  rms {rms * 1e3:.1f} mm  v {v:5.2f} m/s  mu {fine:.3f} (gamma 0.5: {corrected:.3f})  "
                  f"drop {100 * (1 - coarse / fine):5.1f} %  mu_H {kh.mu:.3f} (<z_p> {kh.z_p_m * 1e3:.3f} mm)")
            assert coarse < fine
            assert corrected < fine
            if rms == 0.3e-3:
                assert 0.5 <= fine <= 1.5


def test_persson_band_and_config_errors():
    q, C = self_affine_psd(0.2e-3)
    with pytest.raises(ValueError, match="inside the PSD"):
        persson_friction(q, C, BroadPronyStandIn(), 0.05, SIGMA0_PA, params=PerssonParams(q1_radpm=2 * Q1_RADPM))
    assert PerssonParams.from_config({"gamma": 0.5}).gamma == 0.5
    with pytest.raises(ValueError, match="'nu'"):
        PerssonParams.from_config({"nu": 0.5})


def test_speed_of_one_evaluation():
    q, C = self_affine_psd(0.2e-3)
    rubber = BroadPronyStandIn()
    for name, fn in (("Persson", persson_friction), ("Klueppel", hysteresis_friction)):
        fn(q, C, rubber, 0.05, SIGMA0_PA)  # warm-up
        t0 = time.perf_counter()
        repeats = 5
        for _ in range(repeats):
            fn(q, C, rubber, 0.05, SIGMA0_PA)
        print(f"\n{name}: {1e3 * (time.perf_counter() - t0) / repeats:.1f} ms per mu at one speed (budget 50 ms)")


# ---------------------------------------------------------------------------
# Flash temperature
# ---------------------------------------------------------------------------


def test_flash_temperature_sanity_values():
    slow = flash_temperature_rise_K(1.0, SIGMA0_PA, 1.0 / 60.0, 30.0, 700.0, 1700.0)
    fast = flash_temperature_rise_K(1.0, SIGMA0_PA, 12.0 / 60.0, 2.5, 700.0, 1700.0)
    print(f"\nflash temperature: {slow:.2f} K after 30 s at 1 m/min, {fast:.2f} K after 2.5 s at 12 m/min")
    assert slow == pytest.approx(13.0, abs=0.5)
    assert fast == pytest.approx(45.0, abs=1.0)
    assert flash_temperature_rise_K(1.0, SIGMA0_PA, 1.0 / 60.0, 30.0) == pytest.approx(slow)
    t = np.array([0.0, 1.0, 4.0])
    np.testing.assert_allclose(flash_temperature_rise_K(0.5, SIGMA0_PA, 0.1, t)[1:] / np.sqrt(t[1:]),
                               flash_temperature_rise_K(0.5, SIGMA0_PA, 0.1, 1.0))
