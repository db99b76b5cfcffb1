"""The friction stage end to end, piece by piece: stored window spectra, the speed-free Klueppel
spectrum, Persson's G on a jagged PSD, loop damping of a Maxwell branch, the rubber fit, the
thermal calibration series, the drag-run summaries and the study's conditions and tables.

Every check has an independent reference: a time-domain integration of the loop, a
re-implementation of Persson's integrals, a rubber whose parameters are known, synthetic logs
whose damping, friction and load are known, and table inputs whose Eq. 22 errors are known in
closed form. SI units throughout (the study's keys are in mm and m/min, as in the thesis).
"""

from __future__ import annotations

import dataclasses
import json
import math

import cv2
import numpy as np
import pandas as pd
import pytest
from scipy import integrate, special

from roadtex.errors import InputError
from roadtex.friction import estimate as est
from roadtex.friction import rubber_fit, study, thermal
from roadtex.friction.experiment import (
    DragLog,
    position_grid,
    run_summary,
    surface_experiment,
)
from roadtex.friction.hysteresis import (
    HysteresisParams,
    hysteresis_friction,
    klueppel_wavenumbers,
    profile_psd_from_isotropic,
)
from roadtex.friction.persson import PerssonParams, persson_friction
from roadtex.friction.rubber import (
    THESIS_E_M_PA,
    Prony,
    Zener,
    loop_damping_N_s_m,
    shear_factor_m,
)
from roadtex.friction.rubber_fit import (
    RubberFitParams,
    contact_area_at,
    damping_table,
    fit_rubber,
    rubber_for_speed,
)
from tests.test_friction_estimate import (
    PARAMS,
    SIGMA0_PA,
    SPEED_M_S,
    T_RUBBER_C,
    crop,
    self_affine_scan,
)

M_MIN = 1.0 / 60.0  # m/s per m/min

# Hysteresis-test geometry (thesis: +-3 mm stroke, 2 mm compression; 10 mm block).
AMPLITUDE_M = 3e-3
THICKNESS_M = 10e-3
COMPRESSION_M = 2e-3
AREA_M2 = 6e-4


@pytest.fixture(scope="module")
def piece():
    return crop(self_affine_scan())


@pytest.fixture(scope="module")
def spectra(piece):
    return est.window_spectra(piece, PARAMS)


def self_affine_psd(rms_m=0.2e-3, hurst=0.8, q0=2 * math.pi / 10e-3, q1=math.pi / 0.12e-3, n=200):
    q = np.geomspace(q0, q1, n)
    C = (q / q0) ** (-2 * (1 + hurst))
    C *= rms_m**2 / (2 * math.pi * integrate.simpson(q * C, x=q))
    return q, C


# ---------------------------------------------------------------------------
# 1-2. stored window spectra
# ---------------------------------------------------------------------------


def _spectra_arrays(path):
    with np.load(path, allow_pickle=False) as data:
        return {k: data[k] for k in data.files}


def _write_npz(path, arrays):
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def test_window_spectra_round_trip_and_estimate(tmp_path, piece, spectra):
    path = tmp_path / "spectra.npz"
    spectra.save(path)
    back = est.WindowSpectra.load(path)
    for f in dataclasses.fields(est.WindowSpectra):
        a, b = getattr(spectra, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and a.shape == b.shape, f.name
            np.testing.assert_array_equal(b, a, err_msg=f.name)
        else:
            assert b == a, f.name
    assert set(back.params) == set(est.SPECTRA_FIELDS)
    assert len(back) == 9 and np.all(back.status == est.WINDOW_OK)
    from_file = est.estimate_from_spectra(back, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, PARAMS)
    direct = est.estimate_along_scan(piece, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, PARAMS)
    pd.testing.assert_frame_equal(from_file, direct)
    assert np.all(direct["mu_klueppel"] > 0) and np.all(direct["mu_persson"] > 0)


def test_window_spectra_load_errors_name_file_and_field(tmp_path, spectra):
    good = tmp_path / "good.npz"
    spectra.save(good)
    arrays = _spectra_arrays(good)

    missing = dict(arrays)
    del missing["C1_m3"]
    _write_npz(tmp_path / "no_c1.npz", missing)

    bad_shape = dict(arrays, C_m4=arrays["C_m4"][:, :-1])
    _write_npz(tmp_path / "short_psd.npz", bad_shape)

    meta = json.loads(str(arrays["meta"]))
    meta["format"] = "some_other_format"
    _write_npz(tmp_path / "other_format.npz", dict(arrays, meta=np.array(json.dumps(meta))))

    for name, field in (("no_c1.npz", "C1_m3"), ("short_psd.npz", "C_m4"), ("other_format.npz", "meta.format")):
        with pytest.raises(InputError) as info:
            est.WindowSpectra.load(tmp_path / name)
        text = str(info.value)
        assert name in text and field in text, text
        assert info.value.field == field and info.value.path.name == name


def test_estimate_from_spectra_checks_the_spectra_fields(spectra):
    other_cut = dataclasses.replace(PARAMS, cut_fraction_of_rms=0.3)
    with pytest.raises(ValueError, match="cut_fraction_of_rms"):
        est.estimate_from_spectra(spectra, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, other_cut)
    other_block = dataclasses.replace(PARAMS, block_width_m=0.015)
    with pytest.raises(ValueError, match="block_width_m"):
        est.estimate_from_spectra(spectra, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, other_block)
    # Fields that act after the spectra (rubber, Persson numerics) may differ.
    ref = est.estimate_from_spectra(spectra, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, PARAMS)
    for changed in (dataclasses.replace(PARAMS, tg_C=PARAMS.tg_C - 5.0), dataclasses.replace(PARAMS, n_q=101)):
        out = est.estimate_from_spectra(spectra, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, changed)
        assert np.all(np.isfinite(out["mu_klueppel"])) and np.all(np.isfinite(out["mu_persson"]))
        assert not np.allclose(out["mu_persson"], ref["mu_persson"], rtol=1e-12, atol=0.0)


# The project configuration's friction.estimate, with the test's Tg.
ESTIMATE_CONFIG = {"drag_step_mm": 1.0, "cut_fraction_of_rms": 0.5, "area_correction": "divide", "psd_bins": None,
                   "psd_window": "hann", "min_valid_fraction": 0.9, "lambda_min_steps": 2.0, "tg_C": PARAMS.tg_C,
                   "poisson_ratio": 0.5, "n_omega": 201, "n_projection": 96, "persson_gamma": 1.0, "n_q": 201,
                   "n_phi": 32}


def test_study_params_of_spectra_and_estimate(tmp_path, piece):
    geometry = {"block_length_m": 0.032, "block_width_m": 0.018, "y_m": 0.001}
    sp = study.spectra_params(ESTIMATE_CONFIG, 4, geometry)
    assert sp.drag_step_m == pytest.approx(1e-3) and sp.fill_max_gap_points == 4
    assert (sp.block_length_m, sp.block_width_m, sp.y_centre_m) == (0.032, 0.018, 0.001)
    spectra = est.window_spectra(piece, sp)
    path = tmp_path / "s.npz"
    spectra.save(path)
    loaded = est.WindowSpectra.load(path)
    # A config whose shape fields changed since the spectra were made: the spectra's own win.
    later = {**ESTIMATE_CONFIG, "cut_fraction_of_rms": 0.3, "drag_step_mm": 2.0, "n_q": 101}
    ep = study.estimate_params(loaded, later, {"reference_temperature_C": 20.0}, "prony", {})
    assert ep.cut_fraction_of_rms == 0.5 and ep.drag_step_m == pytest.approx(1e-3) and ep.n_q == 101
    assert ep.block_width_m == 0.018 and ep.fill_max_gap_points == 4 and ep.reference_temperature_C == 20.0
    out = est.estimate_from_spectra(loaded, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, ep)
    direct = est.estimate_along_scan(piece, SPEED_M_S, SIGMA0_PA, T_RUBBER_C, None, ep)
    pd.testing.assert_frame_equal(out, direct)
    assert np.all(np.isfinite(out["mu_klueppel"])) and np.all(np.isfinite(out["mu_persson"]))


# ---------------------------------------------------------------------------
# 3. the Klueppel profile spectrum does not depend on the speed
# ---------------------------------------------------------------------------


def test_precomputed_profile_psd_gives_the_same_mu_at_every_speed():
    q, C = self_affine_psd()
    params = HysteresisParams()
    rubber = Prony.from_config(dict(est.DEFAULT_PRONY_PARAMS))
    C1 = profile_psd_from_isotropic(klueppel_wavenumbers(params), q, C, params.n_projection)
    mus = []
    for v in (0.01, 0.1):
        plain = hysteresis_friction(q, C, rubber, v, SIGMA0_PA, params=params)
        pre = hysteresis_friction(q, C, rubber, v, SIGMA0_PA, params=params, profile_psd_m3=C1)
        assert pre.mu == pytest.approx(plain.mu, rel=1e-12) and pre.z_p_m == plain.z_p_m
        # The spectrum passed in is the one used: mu is linear in it.
        doubled = hysteresis_friction(q, C, rubber, v, SIGMA0_PA, params=params, profile_psd_m3=2.0 * C1)
        assert doubled.mu == pytest.approx(2.0 * plain.mu, rel=1e-12)
        mus.append(plain.mu)
    assert mus[0] > 0 and mus[1] > 0 and not math.isclose(mus[0], mus[1], rel_tol=1e-3)
    with pytest.raises(ValueError, match="profile_psd_m3"):
        hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA, params=params, profile_psd_m3=C1[:-1])
    with pytest.raises(ValueError, match="profile_psd_m3"):
        hysteresis_friction(q, C, rubber, 0.05, SIGMA0_PA, params=params, profile_psd_m3=-C1)


# ---------------------------------------------------------------------------
# 4. Persson's G held non-decreasing
# ---------------------------------------------------------------------------


def persson_reference(q_nodes, C_nodes, rubber, v, sigma0, n_q, n_phi=32, nu=0.5, gamma=1.0):
    """Persson's 2001 integrals written out anew, without holding G's running maximum."""
    q = np.geomspace(q_nodes[0], q_nodes[-1], n_q | 1)
    C = np.exp(np.interp(np.log(q), np.log(q_nodes), np.log(C_nodes)))
    x, w = np.polynomial.legendre.leggauss(n_phi)
    phi = 0.25 * np.pi * (x + 1.0)  # quarter turn; the integrands are even in cos(phi)
    w = 0.25 * np.pi * w
    E = np.asarray(rubber.modulus(np.outer(q * v, np.cos(phi))))
    s = (1 - nu**2) * sigma0
    loss = 4.0 * (E.imag * np.cos(phi)) @ w / s
    stiff = 4.0 * (np.abs(E) ** 2) @ w / s**2
    G = integrate.cumulative_simpson(q**4 * C * stiff, x=np.log(q), initial=0.0) / 8.0
    with np.errstate(divide="ignore"):
        P = special.erf(0.5 / np.sqrt(G))
    S = gamma + (1 - gamma) * P**2
    return 0.5 * integrate.simpson(q**4 * C * P * S * loss, x=np.log(q)), G


def test_persson_jagged_psd_keeps_g_non_decreasing():
    rubber = Prony.from_config(dict(est.DEFAULT_PRONY_PARAMS))
    n = 61
    q = np.geomspace(2 * np.pi / 32e-3, np.pi / 0.12e-3, n)
    _, C_smooth = self_affine_psd(q0=q[0], q1=q[-1], n=n)
    C = C_smooth * np.where(np.arange(n) % 2 == 0, 1.0, 1e-4)  # neighbours 1e4 apart, all positive
    params = PerssonParams()
    # About three q nodes per PSD interval: the log-log interpolated C rises 1e4-fold
    # over a few nodes, and Simpson's parabolas undershoot there.
    _, G_raw = persson_reference(q, C, rubber, SPEED_M_S, SIGMA0_PA, n_q=params.n_q)
    assert np.any(np.diff(G_raw) < 0)  # the quadrature dips: the case the clamp is for
    res = persson_friction(q, C, rubber, SPEED_M_S, SIGMA0_PA, params=params)
    assert math.isfinite(res.mu) and res.mu > 0
    assert np.all(np.isfinite(res.G)) and res.G[0] == 0.0 and np.all(np.diff(res.G) >= 0)
    assert np.all(np.isfinite(res.P)) and np.all(np.diff(res.P) <= 0) and np.all((res.P > 0) & (res.P <= 1))
    # Where the quadrature rises, the exact G is kept.
    rising = np.r_[True, G_raw[1:] >= np.maximum.accumulate(G_raw)[:-1]]
    np.testing.assert_allclose(res.G[rising], np.maximum(G_raw[rising], 0.0), rtol=1e-12)


def test_persson_smooth_psd_is_unchanged_by_the_clamp():
    rubber = Prony.from_config(dict(est.DEFAULT_PRONY_PARAMS))
    q, C = self_affine_psd()
    for v in (0.01, 0.1):
        mu_ref, G_ref = persson_reference(q, C, rubber, v, SIGMA0_PA, n_q=PerssonParams().n_q)
        assert np.all(np.diff(G_ref) >= 0)
        res = persson_friction(q, C, rubber, v, SIGMA0_PA)
        np.testing.assert_allclose(res.G, G_ref, rtol=1e-12, atol=0.0)
        assert res.mu == pytest.approx(mu_ref, rel=1e-9)
        assert 0.0 < res.mu < 5.0


# ---------------------------------------------------------------------------
# 5-6. loop damping against a time-domain integration
# ---------------------------------------------------------------------------


def integrated_loop_damping(k_N_m, tau_s, amplitude_m, v_m_s, motion, n_periods=12, steps_per_period=8000):
    """Force of one Maxwell branch (spring k, time tau) driven by x(t), trapezoidal steps from rest.

    ``dF/dt = k dx/dt - F / tau``; the motion starts at ``x = -A`` going up, and
    the damping is read off the last period at ``x = 0``: ``(F_up - F_down) / (2 v)``.
    """
    A = amplitude_m
    if motion == "triangular":
        period = 4 * A / v_m_s
    else:
        period = 2 * np.pi * A / v_m_s
    t = np.arange(n_periods * steps_per_period + 1) * (period / steps_per_period)
    phase = (t / period) % 1.0
    if motion == "triangular":
        x = np.where(phase < 0.5, -A + 4 * A * phase, 3 * A - 4 * A * phase)
    else:
        x = -A * np.cos(2 * np.pi * phase)
    dt = period / steps_per_period
    r = 0.5 * dt / tau_s
    F = np.empty_like(x)
    F[0] = 0.0
    dx = np.diff(x)
    decay, gain = (1 - r) / (1 + r), k_N_m / (1 + r)
    for i in range(dx.size):
        F[i + 1] = decay * F[i] + gain * dx[i]
    last = (n_periods - 1) * steps_per_period
    i_up, i_down = last + steps_per_period // 4, last + 3 * steps_per_period // 4
    assert abs(x[i_up]) < 1e-12 * A and abs(x[i_down]) < 1e-12 * A
    return (F[i_up] - F[i_down]) / (2 * v_m_s)


@pytest.mark.parametrize("a", [0.3, 1.0, 3.0])
def test_triangular_loop_damping_matches_time_integration(a):
    tau_s = 1e-2
    zener = Zener(10e6, 1e9, tau_s)
    sf = shear_factor_m(AREA_M2, THICKNESS_M, COMPRESSION_M)
    v = AMPLITUDE_M / (a * tau_s)
    reference = integrated_loop_damping(sf * (zener.E_m_Pa - zener.E_e_Pa), tau_s, AMPLITUDE_M, v, "triangular")
    assert loop_damping_N_s_m(zener, sf, AMPLITUDE_M, v, "triangular") == pytest.approx(reference, rel=5e-3)
    # The elastic branch opens no loop, the sinusoid gives the same branch at omega = v / A.
    sine = integrated_loop_damping(sf * (zener.E_m_Pa - zener.E_e_Pa), tau_s, AMPLITUDE_M, v, "sinusoidal")
    assert loop_damping_N_s_m(zener, sf, AMPLITUDE_M, v, "sinusoidal") == pytest.approx(sine, rel=5e-3)


def test_sinusoidal_damping_prony_linearity_and_motion():
    sf = shear_factor_m(AREA_M2, THICKNESS_M, COMPRESSION_M)
    assert sf == pytest.approx(AREA_M2 / ((THICKNESS_M - COMPRESSION_M) * 3.0))
    zener = Zener(10e6, 1e9, 3e-3)
    v = np.array([1.0, 4.0, 12.0]) * M_MIN
    omega = v / AMPLITUDE_M
    x = omega * zener.tau_s
    closed = sf * (zener.E_m_Pa - zener.E_e_Pa) * x / (1 + x**2) / omega
    np.testing.assert_allclose(loop_damping_N_s_m(zener, sf, AMPLITUDE_M, v, "sinusoidal"), closed, rtol=1e-12)

    prony = Prony.broad(1e9, 3e6, 1e-6, 1e0, 9)
    per_branch = sum(loop_damping_N_s_m(Zener(prony.E_inf_Pa, prony.E_inf_Pa + E_k, tau), sf, AMPLITUDE_M, v)
                     for E_k, tau in zip(prony.E_k_Pa, prony.tau_k_s))
    np.testing.assert_allclose(loop_damping_N_s_m(prony, sf, AMPLITUDE_M, v, "triangular"), per_branch, rtol=1e-12)
    scalar = loop_damping_N_s_m(prony, sf, AMPLITUDE_M, float(v[1]))
    assert isinstance(scalar, float) and scalar == pytest.approx(per_branch[1], rel=1e-12)
    with pytest.raises(ValueError, match="motion"):
        loop_damping_N_s_m(prony, sf, AMPLITUDE_M, v, "square")


def test_rig_damping_is_the_library_closed_form():
    from roadtex.site.instruments.rubber_rig import RubberRigSpec

    for motion in ("triangular", "sinusoidal"):
        spec = RubberRigSpec(motion=motion)
        for speed_m_min in (1.0, 5.0, 12.0):
            v = speed_m_min * M_MIN
            rig = spec.effective_damping_N_s_m(v)
            lib = loop_damping_N_s_m(spec.rubber, spec.shear_factor_m, spec.amplitude_m, v, spec.motion)
            assert rig["viscoelastic_N_s_m"] == pytest.approx(lib, rel=1e-12)
            assert rig["total_N_s_m"] == pytest.approx(lib + spec.friction_force_N / v, rel=1e-12)


# ---------------------------------------------------------------------------
# 7-10. the rubber fit and the rubber the estimate uses
# ---------------------------------------------------------------------------

TRUE_LOG10_TAU_MIN_S = -7.3
TRUE_FRICTION_N = 150.0
TRUE_DECADES = 9.0
FIT_SPEEDS_M_MIN = np.arange(1.0, 13.0)


def damping_frame(c_N_s_m, speeds_m_min=FIT_SPEEDS_M_MIN):
    v = speeds_m_min * M_MIN
    eta = c_N_s_m * (THICKNESS_M - COMPRESSION_M) / AREA_M2
    return pd.DataFrame({"speed_m_min": speeds_m_min, "speed_m_s": v, "damping_N_s_per_m": c_N_s_m,
                         "viscosity_Pa_s": eta, "tau_zener_s": 3 * eta / (THESIS_E_M_PA - 1e7),
                         "fz_mean_N": 400.0, "n_cycles": 5}, columns=list(rubber_fit.DAMPING_COLUMNS))


FIT_PARAMS = RubberFitParams()


def true_damping(params=FIT_PARAMS):
    sf = shear_factor_m(AREA_M2, THICKNESS_M, COMPRESSION_M, params.poisson_ratio)
    v = FIT_SPEEDS_M_MIN * M_MIN
    visc = loop_damping_N_s_m(params.prony(TRUE_LOG10_TAU_MIN_S, TRUE_DECADES), sf, AMPLITUDE_M, v, "triangular")
    return visc + TRUE_FRICTION_N / v, visc


def _fit(frame):
    return fit_rubber(frame, AMPLITUDE_M, THICKNESS_M, COMPRESSION_M, AREA_M2, "triangular")


@pytest.fixture(scope="module")
def fitted():
    return _fit(damping_frame(true_damping()[0]))


def test_fit_rubber_recovers_known_parameters(fitted):
    total, visc = true_damping()
    # Both parts matter over the speeds (else one parameter would not be identifiable).
    assert np.all(visc > 0.1 * total) and np.all(TRUE_FRICTION_N / (FIT_SPEEDS_M_MIN * M_MIN) > 0.01 * total)
    p = fitted["prony"]
    assert p["log10_tau_min_s"] == pytest.approx(TRUE_LOG10_TAU_MIN_S, rel=0.01)
    assert p["decades"] == pytest.approx(TRUE_DECADES, rel=0.01)
    assert p["friction_force_N"] == pytest.approx(TRUE_FRICTION_N, rel=0.01)
    assert p["at_bounds"] == []
    assert p["rms_log_residual"] < 1e-6
    np.testing.assert_allclose(p["loop_damping_N_s_per_m"], total, rtol=1e-5)
    np.testing.assert_allclose(p["viscoelastic_damping_N_s_per_m"], visc, rtol=1e-4)
    assert p["config"]["tau_max_s"] / p["config"]["tau_min_s"] == pytest.approx(10 ** p["decades"], rel=1e-9)
    np.testing.assert_allclose(p["viscoelastic_share"], visc / total, rtol=1e-4)
    assert fitted["test"]["shear_factor_m"] == pytest.approx(AREA_M2 / (8e-3 * 3.0))


def test_fit_rubber_with_noise_is_within_its_standard_errors():
    rng = np.random.default_rng(11)
    total, _ = true_damping()
    p = _fit(damping_frame(total * (1 + 0.02 * rng.standard_normal(total.size))))["prony"]
    for name, truth in (("log10_tau_min_s", TRUE_LOG10_TAU_MIN_S), ("decades", TRUE_DECADES),
                        ("friction_force_N", TRUE_FRICTION_N)):
        se = p[f"{name}_se"]
        assert math.isfinite(se) and se > 0, name
        assert abs(p[name] - truth) <= 4 * se, (name, p[name], truth, se)
    assert 0.005 < p["rms_log_residual"] < 0.05


def loop_log(speed_m_min, k_N_m, c_N_s_m, fz_N=400.0, cycles=3.25, rate_Hz=2000.0):
    """Triangular +-A loop of a spring plus dashpot, F = k x + c v sign(dx/dt), starting at x = 0 going up."""
    v = speed_m_min * M_MIN
    period = 4 * AMPLITUDE_M / v
    t = np.arange(0.0, cycles * period, 1.0 / rate_Hz)
    phase = (t / period * 4.0) % 4.0
    x = AMPLITUDE_M * np.where(phase < 1, phase, np.where(phase < 3, 2 - phase, phase - 4))
    direction = np.where((phase < 1) | (phase >= 3), 1.0, -1.0)
    return pd.DataFrame({"time_s": t, "x_m": x, "fx_N": k_N_m * x + c_N_s_m * v * direction + 3.0,
                         "fz_N": fz_N + 0.5 * np.sin(t)})


def test_zener_element_reproduces_each_loop(fitted):
    # tau = 2 (1 + nu) eta / (E_m - E_e): the element's own loop gives that speed's damping back
    total, _ = true_damping()
    np.testing.assert_allclose(fitted["zener"]["loop_damping_N_s_per_m"], total, rtol=1e-6)


def test_fit_rubber_standard_errors_need_more_speeds_than_parameters():
    total, _ = true_damping()
    p = _fit(damping_frame(total[:3], FIT_SPEEDS_M_MIN[:3]))["prony"]
    assert all(math.isnan(p[f"{k}_se"]) for k in ("log10_tau_min_s", "decades", "friction_force_N"))


def test_damping_table_of_a_spring_and_dashpot():
    k, c = 2e5, 2.5e3
    logs = [(loop_log(6.0, k, c), 6.0), (loop_log(2.0, k, c), 2.0)]
    table = damping_table(logs, THICKNESS_M, COMPRESSION_M, AREA_M2)
    assert list(table.columns) == list(rubber_fit.DAMPING_COLUMNS)
    assert table["speed_m_min"].tolist() == [2.0, 6.0]
    np.testing.assert_allclose(table["speed_m_s"], [2 * M_MIN, 6 * M_MIN], rtol=1e-12)
    np.testing.assert_allclose(table["damping_N_s_per_m"], c, rtol=0.01)
    eta = table["damping_N_s_per_m"] * (THICKNESS_M - COMPRESSION_M) / AREA_M2
    np.testing.assert_allclose(table["viscosity_Pa_s"], eta, rtol=1e-12)
    np.testing.assert_allclose(table["viscosity_Pa_s"], c * 8e-3 / AREA_M2, rtol=0.01)
    # tensile (Trouton) viscosity 3 eta over the Maxwell arm's E_m - E_e
    np.testing.assert_allclose(table["tau_zener_s"], 3 * table["viscosity_Pa_s"] / (1e10 - 1e7), rtol=1e-12)
    np.testing.assert_allclose(table["fz_mean_N"], 400.0, atol=0.5)
    assert np.all(table["n_cycles"] >= 2)
    with pytest.raises(ValueError, match="one speed"):
        damping_table([(loop_log(6.0, k, c), 6.0), (loop_log(6.0, k, 2 * c), 6.0)], THICKNESS_M, COMPRESSION_M,
                      AREA_M2)


def test_rubber_for_speed(fitted):
    record = {"zener": {"E_m_Pa": 1e10, "E_e_Pa": 1e7, "tau_s_by_speed": {"4": 2.5e-4, "1": 1e-3, "12": 1e-4}},
              "prony": fitted["prony"]}
    model, p = rubber_for_speed(record, "zener", 4.0)
    assert model == "zener" and p == {"E_m_Pa": 1e10, "E_e_Pa": 1e7, "tau_s": pytest.approx(2.5e-4, rel=1e-12)}
    # tau ~ v^-1 between 1 and 4 m/min: log-log interpolation gives 5e-4 s at 2 m/min.
    assert rubber_for_speed(record, "zener", 2.0)[1]["tau_s"] == pytest.approx(5e-4, rel=1e-12)
    # A speed within rounding of a tested one is that speed.
    assert rubber_for_speed(record, "zener", 0.2 * 60)[1]["tau_s"] == pytest.approx(1e-4, rel=1e-9)
    assert isinstance(Zener.from_config(p), Zener)
    for outside in (0.5, 13.0):
        with pytest.raises(ValueError, match="m/min"):
            rubber_for_speed(record, "zener", outside)
    with pytest.raises(ValueError, match="rubber model"):
        rubber_for_speed(record, "maxwell", 4.0)
    model, p = rubber_for_speed(record, "prony", 7.0)
    assert model == "prony" and set(p) == {"E_inf_Pa", "E_k_Pa", "tau_k_s"}
    assert p["E_inf_Pa"] == fitted["prony"]["E_inf_Pa"]
    assert p["E_k_Pa"] == fitted["prony"]["E_k_Pa"] and p["tau_k_s"] == fitted["prony"]["tau_k_s"]
    built = Prony.from_config(p)
    expected = RubberFitParams().prony(fitted["prony"]["log10_tau_min_s"], fitted["prony"]["decades"])
    assert built == expected
    assert est.EstimateParams(rubber_model="prony", rubber_params=p).build_rubber() == built


def test_contact_area_at():
    areas = pd.DataFrame({"displacement_mm": [3.0, 1.0, 2.0], "contact_area_m2": [6e-4, 4e-4, 5.5e-4]})
    assert contact_area_at(areas, 1.0) == pytest.approx(4e-4)
    assert contact_area_at(areas, 1.5) == pytest.approx(4.75e-4)
    assert contact_area_at(areas, 2.5) == pytest.approx(5.75e-4)
    assert contact_area_at(areas, 3.0) == pytest.approx(6e-4)
    for outside in (0.5, 3.01):
        with pytest.raises(ValueError, match="no imprint"):
            contact_area_at(areas, outside)


# ---------------------------------------------------------------------------
# 11. thermal camera: regions and the calibration series
# ---------------------------------------------------------------------------

DISK = {"centre_row": 30, "centre_col": 40, "radius": 12}


def test_disk_and_rectangle_masks():
    for radius in (10, 20):
        mask = thermal.disk_mask({"centre_row": 30, "centre_col": 40, "radius": radius})
        assert mask.shape == thermal.FRAME_SHAPE
        assert mask.sum() == pytest.approx(math.pi * radius**2, rel=0.05)
        rows, cols = np.nonzero(mask)
        assert rows.min() == 30 - radius and rows.max() == 30 + radius and cols.min() == 40 - radius
    rect = thermal.rectangle_mask({"row0": 5, "col0": 10, "rows": 20, "cols": 30})
    assert rect.sum() == 600 and rect[5, 10] and rect[24, 39] and not rect[25, 39]
    for bad in ({"row0": 50, "col0": 0, "rows": 20, "cols": 10}, {"row0": 0, "col0": 70, "rows": 5, "cols": 20},
                {"row0": -1, "col0": 0, "rows": 5, "cols": 5}):
        with pytest.raises(ValueError, match="inside"):
            thermal.rectangle_mask(bad)
    with pytest.raises(ValueError, match="no pixel"):
        thermal.disk_mask({"centre_row": 500, "centre_col": 500, "radius": 3})


def _frames(tmp_path, n=5):
    rows, cols = np.indices(thermal.FRAME_SHAPE)
    frames = []
    for i in range(n):
        # A warm spot on a gradient: the disk's mean differs from the frame's.
        spot = 3000.0 * np.exp(-((rows - 30) ** 2 + (cols - 40) ** 2) / 200.0) * (1 - 0.15 * i)
        frame = np.rint(7000 + 10 * cols + spot).astype(np.uint16)
        name = f"cal_{i}.png"
        assert cv2.imwrite(str(tmp_path / name), frame)
        frames.append((name, frame))
    return frames


def _calibration_csv(path, names, times, temps, columns=thermal.CALIBRATION_COLUMNS):
    df = pd.DataFrame({"frame": names, "time_s": times, "reference_T_C": temps})
    df[list(columns)].to_csv(path, index=False)
    return path


def test_read_calibration_series_means_over_the_disk(tmp_path):
    frames = _frames(tmp_path)
    names = [n for n, _ in frames]
    path = _calibration_csv(tmp_path / "calibration.csv", names, [0.0, 120.0, 240.0, 360.0, 480.0],
                            [70.0, 60.0, 52.0, 45.0, 40.0])
    out = thermal.read_calibration_series(path, DISK)
    assert list(out.columns) == [*thermal.CALIBRATION_COLUMNS, "counts_mean"]
    assert out["frame"].tolist() == names
    mask = thermal.disk_mask(DISK)
    expected = [float(f[mask].mean()) for _, f in frames]
    np.testing.assert_allclose(out["counts_mean"], expected, rtol=1e-12)
    assert all(m > f.mean() for m, (_, f) in zip(expected, frames))  # the disk sits on the warm spot
    np.testing.assert_array_equal(out["reference_T_C"], [70.0, 60.0, 52.0, 45.0, 40.0])
    # The series feeds the quadratic fit directly.
    fit = thermal.fit_calibration(out["counts_mean"], out["reference_T_C"])
    assert fit.count_min == min(expected) and fit.count_max == max(expected)


def test_read_calibration_series_errors_name_file_and_field(tmp_path):
    frames = _frames(tmp_path)
    names = [n for n, _ in frames]
    times, temps = [0.0, 120.0, 240.0, 360.0, 480.0], [70.0, 60.0, 52.0, 45.0, 40.0]
    cases = [
        (_calibration_csv(tmp_path / "no_ref.csv", names, times, temps, columns=("frame", "time_s")),
         "no_ref.csv", "reference_T_C"),
        (_calibration_csv(tmp_path / "three.csv", names[:3], times[:3], temps[:3]), "three.csv", "rows"),
        (_calibration_csv(tmp_path / "backwards.csv", names, [0.0, 120.0, 120.0, 360.0, 480.0], temps),
         "backwards.csv", "time_s"),
    ]
    assert cv2.imwrite(str(tmp_path / "small.png"), np.full((50, 70), 8000, np.uint16))
    cases.append((_calibration_csv(tmp_path / "with_small.csv", [*names[:4], "small.png"], times, temps),
                  "small.png", "size"))
    for path, file_name, field in cases:
        with pytest.raises(InputError) as info:
            thermal.read_calibration_series(path, DISK)
        text = str(info.value)
        assert file_name in text and field in text, text
        assert info.value.path.name == file_name and info.value.field == field


# ---------------------------------------------------------------------------
# 12. drag runs of a surface
# ---------------------------------------------------------------------------

RATE_HZ = 1000.0
DWELL_S = 0.2
TRAVEL_M = 0.06
PEAK_MU = 1.5
PEAK_TRAVEL_M = 2e-3


def drag_log(speed_m_min, mu_of_x, fz_N=300.0, seed=0):
    """Dwell, then the CNC at the stated speed; a static peak over the first 2 mm, then mu_of_x."""
    v = speed_m_min * M_MIN
    t = np.arange(0.0, DWELL_S + TRAVEL_M / v, 1.0 / RATE_HZ)
    x = np.maximum(t - DWELL_S, 0.0) * v
    mu = np.where(t <= DWELL_S, 0.1, np.where(x < PEAK_TRAVEL_M, PEAK_MU, mu_of_x(x)))
    fz = fz_N + 2.0 * np.random.default_rng(seed).standard_normal(t.size)
    return pd.DataFrame({"time_s": t, "x_m": x, "fx_N": mu * fz, "fy_N": 0.0, "fz_N": fz,
                         "mx_N_m": 0.0, "my_N_m": 0.0, "mz_N_m": 0.0})


def wavy(base):
    return lambda x: base + 0.1 * np.sin(2 * np.pi * x / 0.05)


def test_position_grid():
    grid = position_grid(0.0, 0.01, 0.001)
    assert grid.size == 11 and grid[0] == 0.0 and grid[-1] == pytest.approx(0.01, abs=1e-15)
    np.testing.assert_allclose(np.diff(grid), 0.001, rtol=1e-9)
    assert position_grid(0.016, 0.2345, 1e-3).size == 219  # the thesis's 219 windows
    for bad in ((0.01, 0.0, 0.001), (0.0, 0.0, 0.001), (0.0, 0.01, 0.0), (0.0, 0.01, -0.001),
                (float("nan"), 0.01, 0.001), (0.0, float("inf"), 0.001)):
        with pytest.raises(ValueError, match="drag line"):
            position_grid(*bad)


def test_run_summary_and_surface_trend():
    runs = [DragLog("c_d2_v3_r1", drag_log(3.0, lambda x: np.full_like(x, 0.7), 300.0, 1), "concrete", 2, 3, 1),
            DragLog("c_d2_v3_r2", drag_log(3.0, lambda x: np.full_like(x, 0.75), 320.0, 2), "concrete", 2, 3, 2),
            DragLog("c_d1_v6_r1", drag_log(6.0, wavy(1.0), 250.0, 3), "concrete", 1, 6, 1),
            DragLog("c_d1_v1_r1", drag_log(1.0, wavy(0.8), 250.0, 4), "concrete", 1, 1, 1)]
    summary = run_summary(runs)
    assert summary["run"].tolist() == ["c_d1_v1_r1", "c_d1_v6_r1", "c_d2_v3_r1", "c_d2_v3_r2"]
    flat = summary.set_index("run").loc[["c_d2_v3_r1", "c_d2_v3_r2"]]
    np.testing.assert_allclose(flat["mu_steady"], [0.7, 0.75], rtol=1e-12)
    np.testing.assert_allclose(flat["fz_mean_N"], [300.0, 320.0], atol=0.3)
    np.testing.assert_allclose(summary["mu_peak"], PEAK_MU, rtol=1e-12)
    np.testing.assert_allclose(summary["cruise_speed_m_s"], summary["speed_m_min"] * M_MIN, rtol=1e-6)
    # Steady sliding starts after the static peak and its release.
    assert np.all(summary["x_sliding_start_m"] > PEAK_TRAVEL_M)
    np.testing.assert_allclose(summary["x_sliding_stop_m"], TRAVEL_M, atol=1e-3)

    grid = position_grid(0.02, 0.055, 1e-3)
    positions, trend = surface_experiment(runs, grid)
    d1 = positions[positions["displacement_mm"] == 1.0]
    slow = d1[np.isclose(d1["speed_m_min"], 1.0)]["mu_experimental"].to_numpy()
    fast = d1[np.isclose(d1["speed_m_min"], 6.0)]["mu_experimental"].to_numpy()
    assert slow.size == fast.size == grid.size
    np.testing.assert_allclose(slow, wavy(0.8)(grid), atol=1e-3)
    np.testing.assert_allclose(fast, wavy(1.0)(grid), atol=1e-3)
    t1 = trend[trend["displacement_mm"] == 1.0]
    np.testing.assert_allclose(t1["x_m"], grid)
    np.testing.assert_allclose(t1["mu_trend"], 0.5 * (slow + fast), rtol=1e-12)
    assert (t1["n_speeds"] == 2).all()
    # Repeats at one speed are averaged into one curve.
    d2 = positions[positions["displacement_mm"] == 2.0]
    assert (d2["n_runs"] == 2).all()
    np.testing.assert_allclose(d2["mu_experimental"], 0.725, rtol=1e-9)
    np.testing.assert_allclose(trend[trend["displacement_mm"] == 2.0]["mu_trend"], 0.725, rtol=1e-9)


# ---------------------------------------------------------------------------
# 13-14. the study: conditions of an estimate and Tables 6-9
# ---------------------------------------------------------------------------


def study_inputs():
    runs = pd.DataFrame({"run": ["r1", "r2", "r3"], "surface": ["concrete", "concrete", "paving"],
                         "displacement_mm": [2.0, 2.0, 2.0], "speed_m_min": [6.0, 6.0, 6.0],
                         "fz_mean_N": [100.0, 110.0, 500.0]})
    temperatures = pd.DataFrame({"run": ["r1", "r2", "r3"], "T_before_C": [21.0, 23.0, 19.0],
                                 "T_after_C": [25.0, 27.0, 40.0]})
    areas = pd.DataFrame({"displacement_mm": [1.0, 3.0], "contact_area_m2": [4e-4, 6e-4]})
    return runs, temperatures, areas


def test_estimate_conditions():
    runs, temperatures, areas = study_inputs()
    c = study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 6.0)
    assert c["fz_N"] == pytest.approx(105.0) and c["contact_area_m2"] == pytest.approx(5e-4)
    assert c["sigma0_Pa"] == pytest.approx(105.0 / 5e-4)
    assert c["temperature_C"] == pytest.approx(26.0) and c["temperature_source"] == "after"
    assert c["speed_m_s"] == pytest.approx(0.1) and sorted(c["runs"]) == ["r1", "r2"]
    before = study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 6.0, "before")
    assert before["temperature_C"] == pytest.approx(22.0) and before["sigma0_Pa"] == pytest.approx(2.1e5)
    ref = study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 6.0, "reference", reference_C=18.5)
    assert ref["temperature_C"] == 18.5
    with pytest.raises(ValueError, match="reference"):
        study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 6.0, "reference")
    with pytest.raises(ValueError, match="temperature_source"):
        study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 6.0, "during")
    with pytest.raises(ValueError, match="no drag run"):
        study.estimate_conditions(runs, temperatures, areas, "concrete", 2.0, 12.0)
    with pytest.raises(ValueError, match="no drag run"):
        study.estimate_conditions(runs, temperatures, areas, "asphalt", 2.0, 6.0)
    with pytest.raises(ValueError, match=r"r2"):
        study.estimate_conditions(runs, temperatures[temperatures["run"] != "r2"], areas, "concrete", 2.0, 6.0)
    far = runs.assign(displacement_mm=4.0)
    with pytest.raises(ValueError, match="no imprint"):
        study.estimate_conditions(far, temperatures, areas, "concrete", 4.0, 6.0)


STUDY_SPEEDS_M_MIN = (1.0, 6.0)
STUDY_RESOLUTIONS_MM = (0.12, 0.24)
STUDY_GRID_M = position_grid(0.02, 0.06, 1e-3)
COLUMN = study.estimate_column("klueppel", "prony")


def study_experiments(displacements, mu_exp, mu_trend):
    positions = pd.concat([pd.DataFrame({"displacement_mm": d, "speed_m_min": v, "x_m": STUDY_GRID_M,
                                         "mu_experimental": mu_exp, "n_runs": 1})
                           for d in displacements for v in STUDY_SPEEDS_M_MIN], ignore_index=True)
    trend = pd.concat([pd.DataFrame({"displacement_mm": d, "x_m": STUDY_GRID_M, "mu_trend": mu_trend,
                                     "n_speeds": len(STUDY_SPEEDS_M_MIN)}) for d in displacements],
                      ignore_index=True)
    return positions, trend


def study_estimates(surface, displacements, mu):
    # Window centres 1 mm apart, a little off the grid and covering it.
    x = np.arange(0.0195, 0.0615, 1e-3)
    return {(surface, d, v, r): pd.DataFrame({"x_m": x, COLUMN: mu, "mu_persson_prony": 5.0})
            for d in displacements for v in STUDY_SPEEDS_M_MIN for r in STUDY_RESOLUTIONS_MM}


def test_friction_tables_known_errors():
    assert COLUMN == "mu_klueppel_prony"
    estimates = {**study_estimates("concrete", (1.0, 2.0, 3.0), 0.9), **study_estimates("paving", (2.0, 3.0), 0.9)}
    experiments = {"concrete": study_experiments((1.0, 2.0, 3.0), 0.8, 0.8),
                   "paving": study_experiments((2.0, 3.0), 0.8, 0.8)}
    layout = study.study_layout(estimates)
    assert layout["speeds_m_min"] == {s: list(STUDY_SPEEDS_M_MIN) for s in ("concrete", "paving")}
    assert layout["displacements_mm"] == {"concrete": [1.0, 2.0, 3.0], "paving": [2.0, 3.0]}
    assert layout["native_mm"] == {"concrete": 0.12, "paving": 0.12}
    assert layout["resolution_displacement_mm"] == {"concrete": 3.0, "paving": 3.0}
    tables = study.friction_tables(estimates, experiments, layout, COLUMN)
    assert set(tables) == {"table6_concrete_displacement", "table7_concrete_resolution",
                           "table8_paving_displacement", "table9_paving_resolution"}

    t6 = tables["table6_concrete_displacement"][0]
    assert t6["velocity_m_per_min"].tolist() == [1, 6]
    # Against the constant mu = 1: |1 - 0.9| / 1 and |1 - 0.8| / 1.
    np.testing.assert_allclose(t6.filter(like="estimation").to_numpy(), 10.0, rtol=1e-9)
    np.testing.assert_allclose(t6.filter(like="experimental").to_numpy(), 20.0, rtol=1e-9)
    assert t6.shape == (2, 7)
    # Against the trend line 0.8: |0.8 - 0.9| / 0.8; the experiment is the trend line.
    t8 = tables["table8_paving_displacement"][0]
    assert list(t8.columns[1:]) == ["disp2_estimation_pct", "disp2_experimental_pct", "disp3_estimation_pct",
                                    "disp3_experimental_pct"]
    np.testing.assert_allclose(t8.filter(like="estimation").to_numpy(), 12.5, rtol=1e-9)
    np.testing.assert_allclose(t8.filter(like="experimental").to_numpy(), 0.0, atol=1e-9)
    t7 = tables["table7_concrete_resolution"][0]
    t9 = tables["table9_paving_resolution"][0]
    assert list(t7.columns) == ["velocity_m_per_min", "res_0.120mm_pct", "res_0.240mm_pct"]
    np.testing.assert_allclose(t7.drop(columns="velocity_m_per_min").to_numpy(), 10.0, rtol=1e-9)
    np.testing.assert_allclose(t9.drop(columns="velocity_m_per_min").to_numpy(), 12.5, rtol=1e-9)
    # Every grid position is compared (the estimates span the grid).
    assert set(t6.attrs["n_positions"].values()) == {STUDY_GRID_M.size}

    # Without a resolution displacement among the displacements, no resolution tables.
    no_res = study.friction_tables(estimates, experiments, study.study_layout(estimates, 5.0), COLUMN)
    assert set(no_res) == {"table6_concrete_displacement", "table8_paving_displacement"}
    # A surface without experiments gives no tables.
    only_concrete = study.friction_tables(estimates, {"concrete": experiments["concrete"]}, layout, COLUMN)
    assert set(only_concrete) == {"table6_concrete_displacement", "table7_concrete_resolution"}
    # The resolution estimates are the ones compared: a worse coarse scan shows in its column only.
    worse = dict(estimates)
    for v in STUDY_SPEEDS_M_MIN:
        frame = worse[("concrete", 3.0, v, 0.24)].copy()
        frame[COLUMN] = 0.7
        worse[("concrete", 3.0, v, 0.24)] = frame
    t7w = study.friction_tables(worse, experiments, layout, COLUMN)["table7_concrete_resolution"][0]
    np.testing.assert_allclose(t7w["res_0.240mm_pct"], 30.0, rtol=1e-9)
    np.testing.assert_allclose(t7w["res_0.120mm_pct"], 10.0, rtol=1e-9)


def test_scan_steps_are_checked_per_axis(tmp_path):
    from roadtex.friction.scan import MicroScan, read_scan, write_scan

    z = np.random.default_rng(3).normal(0, 1e-4, (60, 40))
    path = tmp_path / "line_laser.npz"
    write_scan(path, MicroScan(z, 0.12e-3, 0.2e-3, 0.0, 0.0), {"step": "test"})
    scan = read_scan(path, expected_step_m=(0.12e-3, 0.2e-3))
    assert (scan.dx_m, scan.dy_m) == (0.12e-3, 0.2e-3)
    assert scan.meta["processing"] == [{"step": "test"}]
    with pytest.raises(InputError, match="dy_m"):
        read_scan(path, expected_step_m=0.12e-3)
    with pytest.raises(ValueError, match="expected_step_m"):
        read_scan(path, expected_step_m=(0.12e-3, -1.0))


def test_drag_line_must_lie_on_the_scan(tmp_path):
    from types import SimpleNamespace

    from roadtex.friction.campaign_inputs import check_drag_line
    from roadtex.friction.scan import MicroScan

    scan = MicroScan(np.zeros((501, 201)), 0.2e-3, 0.2e-3, 1.0, -0.02)  # x 1.0-1.1 m, y -0.02-0.02 m
    campaign = SimpleNamespace(manifest_path=tmp_path / "campaign.yaml")
    line = {"run": "drag_x", "block_length_m": 0.032, "block_width_m": 0.02, "x_start_m": 1.016,
            "x_end_m": 1.084, "y_m": 0.0}
    check_drag_line(campaign, "paving", scan, line)
    with pytest.raises(InputError, match="drag_x.metadata.drag_line"):
        check_drag_line(campaign, "paving", scan, {**line, "x_start_m": 0.016, "x_end_m": 0.084})
    with pytest.raises(InputError, match="drag_line.y_m"):
        check_drag_line(campaign, "paving", scan, {**line, "y_m": 0.015})


def test_the_spectra_take_only_the_settings_that_shape_them():
    """A friction-model setting (Persson's gamma, the glass transition, the wavenumber grid of the
    estimate) is not a param of the spectra rule, so changing it does not re-run the spectra; the spectra's own
    parameters are the same from the filtered config as from the whole one."""
    import dataclasses

    import yaml

    from roadtex.friction.estimate import SPECTRA_FIELDS
    from roadtex.friction.study import spectra_config, spectra_params
    from tests.conftest import REPO

    full = yaml.safe_load((REPO / "config" / "config.yaml").read_text())["friction"]["estimate"]
    kept = spectra_config(full)
    assert "persson_gamma" not in kept and "tg_C" not in kept and "n_q" not in kept
    assert {"drag_step_mm", "cut_fraction_of_rms", "psd_window", "lambda_min_steps"} <= set(kept)
    geometry = {"block_length_m": 0.032, "block_width_m": 0.02, "y_m": 0.0}
    a, b = spectra_params(full, None, geometry), spectra_params(kept, None, geometry)
    fields = {f.name for f in dataclasses.fields(a)} & set(SPECTRA_FIELDS)
    assert fields and all(getattr(a, f) == getattr(b, f) for f in fields)
