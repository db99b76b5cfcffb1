"""Tyre model: static stiffness, brush limits, rolling resistance, slopes, enveloping, convergence.

All rolls are quasi-static: the wheel centre height and forward motion are
prescribed and the speed is low enough for the dampers not to matter, unless
the test says otherwise.
"""

import math

import numpy as np
import pytest

from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.road_surface import RoadSurface
from roadtex.vehicle.tyre import RESOLUTIONS, Tyre, TyreForces, TyreParams

PARAMS = TyreParams()
R0 = PARAMS.unloaded_radius_m
R_E = PARAMS.effective_rolling_radius_m
K_V = PARAMS.vertical_stiffness_N_per_m
LOAD_N = 4000.0
FLAT = RoadSurface.flat(6.0, 0.6, 0.002, x0_m=-1.0)


def _spin(angle):
    """Wheel body rotated by ``angle`` about its spin axis (world y)."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _profile_road(profile, length=1.0, dx=0.001, dy=0.005, half_width=0.2, mu=1.0):
    """A road uniform across, with heights ``profile(x)`` along it."""
    x = np.arange(0.0, length + dx / 2, dx)
    y = np.arange(-half_width, half_width + dy / 2, dy)
    return RoadSurface(RoadGrid(np.repeat(profile(x)[:, None], y.size, axis=1), dx, dy, 0.0, -half_width), mu=mu)


def _height_for_load(load, params=PARAMS, road=FLAT, spin=0.0):
    """Wheel-centre height at which the tyre carries ``load`` at rest on a level road
    (secant iterations from the linear estimate; the stiffness is nearly k_v)."""
    def fz(h):
        return Tyre(params).solve_static([0.0, 0.0, h], _spin(spin), road).fz_N
    h0 = params.unloaded_radius_m - load / params.vertical_stiffness_N_per_m
    h1 = h0 - 1e-4
    f0, f1 = fz(h0) - load, fz(h1) - load
    for _ in range(20):
        if abs(f1) < 1e-6 * load:
            return h1
        h0, h1 = h1, h1 - f1 * (h1 - h0) / (f1 - f0)
        f0, f1 = f1, fz(h1) - load
    raise AssertionError("no height found for the load")


def _roll(tyre, road, h, x_start, x_end, step_m, speed=1.0, kappa=0.0, lateral_speed=0.0):
    """Start from static equilibrium, then roll at prescribed height, speed and slip; return
    (x, forces) per step. ``kappa = (omega r_e - V) / V``."""
    omega = speed * (1.0 + kappa) / tyre.params.effective_rolling_radius_m
    dt = step_m / speed
    tyre.solve_static([x_start, 0.0, h], _spin(0.0), road)
    xs, out = [], []
    for i in range(1, round((x_end - x_start) / step_m) + 1):
        t = i * dt
        x = x_start + speed * t
        out.append(tyre.step(dt, [x, lateral_speed * t, h], _spin(omega * t), [speed, lateral_speed, 0.0],
                             [0.0, omega, 0.0], road))
        xs.append(x)
    return np.array(xs), out


def _steady(forces, field):
    """Mean of a force field over the second half of a roll (after one contact length)."""
    return float(np.mean([getattr(f, field) for f in forces[len(forces) // 2:]]))


def _brush_stiffness(forces, params=PARAMS):
    """Brush slip stiffness k_t'' b r0 r_e Theta^2 / 2 from the model's own patch angle."""
    per_strip = _steady(forces, "n_contact_elements") / params.n_strips
    theta = per_strip * 2 * math.pi / (params.n_segments * params.n_contact_elements)
    return (params.tread_shear_stiffness_N_per_m3 * params.tread_width_m * params.unloaded_radius_m
            * params.effective_rolling_radius_m * theta ** 2 / 2)


H_4KN = _height_for_load(LOAD_N)


# ----------------------------------------------------------------------------- parameters


def test_resolutions_are_the_thesis_ones():
    assert RESOLUTIONS == {"half": (40, 20, 10), "standard": (80, 40, 20), "double": (160, 80, 40)}
    assert (PARAMS.n_segments, PARAMS.n_contact_elements, PARAMS.n_strips) == RESOLUTIONS["standard"]
    double = PARAMS.with_resolution("double")
    assert (double.n_segments, double.n_contact_elements, double.n_strips) == (160, 80, 40)
    assert TyreParams.from_config({"resolution": "half"}).n_segments == 40


@pytest.mark.parametrize("config, match", [
    ({"radius": 0.4}, "unknown tyre parameter 'radius'"),
    ({"vertical_stiffness_N_per_m": -1.0}, "vertical_stiffness_N_per_m"),
    ({"tread_width_m": float("nan")}, "tread_width_m"),
    ({"rolling_resistance_coefficient": True}, "rolling_resistance_coefficient"),
    ({"n_segments": 80.5}, "n_segments"),
    ({"n_strips": 0}, "n_strips"),
    ({"effective_rolling_radius_m": 0.5}, "effective_rolling_radius_m"),
    ({"resolution": "triple"}, "resolution"),
    ({"resolution": "half", "n_strips": 10}, "n_strips"),
])
def test_from_config_names_the_bad_key(config, match):
    with pytest.raises(ValueError, match=match):
        TyreParams.from_config(config)


def test_from_config_takes_defaults_and_overrides():
    p = TyreParams.from_config({"vertical_stiffness_N_per_m": 4.4e5, "resolution": "standard"})
    assert p.vertical_stiffness_N_per_m == 4.4e5 and p.unloaded_radius_m == R0
    with pytest.raises(ValueError, match="mapping"):
        TyreParams.from_config([("n_segments", 80)])


def test_too_soft_belt_is_rejected_with_the_parameters_to_raise():
    with pytest.raises(ValueError, match="belt_foundation_stiffness_N_per_m2"):
        Tyre(TyreParams(belt_foundation_stiffness_N_per_m2=1e6, belt_bending_stiffness_N_m2=0.5))


# ----------------------------------------------------------------------------- vertical


@pytest.mark.parametrize("load", [2000.0, 3000.0, 4000.0, 6000.0, 8000.0])
@pytest.mark.parametrize("spin", [0.0, 0.5 * 2 * math.pi / 80])
def test_static_vertical_stiffness_is_the_parameter_within_2_percent(load, spin):
    """Secant stiffness F / deflection on a flat road, at two rotation phases (segment
    node and mid-segment under the wheel). Measured: within 0.08 % from 2 to 8 kN
    (0.11 % from 0.5 kN); the load ripples by 0.017 % with the rotation phase."""
    deflection = R0 - _height_for_load(load, spin=spin)
    assert load / deflection == pytest.approx(K_V, rel=0.02)


@pytest.mark.parametrize("resolution", ["half", "double"])
def test_static_stiffness_holds_at_other_resolutions(resolution):
    """Measured at 4 kN: +0.04 % (half), -0.03 % (double)."""
    params = PARAMS.with_resolution(resolution)
    deflection = params.unloaded_radius_m - _height_for_load(LOAD_N, params)
    assert LOAD_N / deflection == pytest.approx(K_V, rel=0.02)


def test_load_deflection_is_monotonic_and_the_patch_grows():
    loads, lengths = [], []
    for deflection in np.linspace(0.5e-3, 30e-3, 15):
        out = Tyre().solve_static([0.0, 0.0, R0 - deflection], _spin(0.0), FLAT)
        loads.append(out.fz_N)
        lengths.append(out.contact_length_m)
    assert np.all(np.diff(loads) > 0) and np.all(np.diff(lengths) > 0)
    # About 0.10 m at 4 kN: light truck tyre at its working pressure.
    out = Tyre().solve_static([0.0, 0.0, H_4KN], _spin(0.0), FLAT)
    assert 0.08 < out.contact_length_m < 0.13
    assert out.loaded_radius_m == pytest.approx(H_4KN, abs=1e-3)


def test_loss_of_contact_gives_zero_forces_and_a_flag():
    tyre = Tyre()
    assert tyre.solve_static([0.0, 0.0, H_4KN], _spin(0.0), FLAT).in_contact
    out = tyre.step(1e-3, [0.0, 0.0, R0 + 0.02], _spin(0.0), [0, 0, 0.5], [0, 0, 0], FLAT)
    assert not out.in_contact and out.n_contact_elements == 0
    np.testing.assert_array_equal(out.wft, 0.0)
    np.testing.assert_array_equal(out.force_world_N, 0.0)
    assert out.road_lookups < 10  # culled without reading the road element by element
    for _ in range(50):  # the ring and belt relax through their dampers
        out = tyre.step(1e-3, [0.0, 0.0, R0 + 0.02], _spin(0.0), [0, 0, 0], [0, 0, 0], FLAT)
    assert abs(out.ring_deflection_m) < 1e-6 and out.max_belt_deflection_m < 1e-6
    back = tyre.step(1e-3, [0.0, 0.0, H_4KN], _spin(0.0), [0, 0, 0], [0, 0, 0], FLAT)
    assert back.in_contact and back.fz_N > 0


@pytest.mark.parametrize("field, value", [
    ("dt", float("nan")), ("dt", 0.0), ("dt", -1e-3),
    ("position", [0.0, np.inf, H_4KN]), ("velocity", [np.nan, 0, 0]), ("omega", [0, 0, np.inf]),
    ("rotation", 2 * np.eye(3)), ("rotation", np.diag([1.0, 1.0, -1.0])), ("position", [0.0, 0.0]),
])
def test_non_finite_or_malformed_inputs_raise(field, value):
    args = {"dt": 1e-3, "position": [0.0, 0.0, H_4KN], "rotation": _spin(0.0), "velocity": [1.0, 0, 0],
            "omega": [0, 1 / R_E, 0]}
    args[field] = value
    with pytest.raises(ValueError):
        Tyre().step(args["dt"], args["position"], args["rotation"], args["velocity"], args["omega"], FLAT)


def test_sunk_wheel_is_rejected():
    with pytest.raises(ValueError, match="overlaps the road"):
        Tyre().solve_static([0.0, 0.0, 0.1], _spin(0.0), FLAT)


def test_a_slope_gives_a_force_normal_to_the_road():
    """A wheel at rest on a 5 % slope: its contact follows the road normal, so the force
    is along it (measured tangential / normal = 2e-7) and there is no drive or brake
    torque. A contact point vertically below the wheel centre would give a
    tangential force of 5 % of the load."""
    slope, dx = 0.05, 0.002
    x = np.arange(-1.0, 1.0 + dx / 2, dx)
    y = np.arange(-0.3, 0.3 + dx / 2, dx)
    road = RoadSurface(RoadGrid(slope * x[:, None] + 0 * y[None, :], dx, dx, -1.0, -0.3))
    normal = np.array([-slope, 0.0, 1.0]) / math.hypot(slope, 1.0)
    centre = np.array([0.1, 0.0, slope * 0.1]) + (R0 - 0.01) * normal
    out = Tyre().solve_static(centre, _spin(0.2), road)
    np.testing.assert_allclose(out.road_axes[:, 2], normal, atol=1e-12)
    fx_r, fy_r, fz_r = out.force_road_N
    assert fz_r == pytest.approx(LOAD_N, rel=0.01)
    assert math.hypot(fx_r, fy_r) < 1e-4 * fz_r
    assert abs(out.my_N_m) < 0.1
    assert abs(out.fx_N) < 1e-4 * fz_r  # WFT x lies in the road plane


# ----------------------------------------------------------------------------- brush


def test_small_longitudinal_slip_gives_the_brush_slip_stiffness():
    """Central difference over kappa = +-0.2 %: measured 1.3 % above the brush result
    ``k_t'' b r0 r_e Theta^2 / 2`` (Theta from the model's own patch), 61 kN = 15 x the
    load. Rolling at omega r_e = V carries a small kinematic offset (-18 N at 4 kN,
    0.45 % of the load: the belt is inclined at the patch edges), which the difference
    removes."""
    kappa = 0.002
    _, drive = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.4, 0.002, kappa=kappa)
    _, brake = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.4, 0.002, kappa=-kappa)
    slope = (_steady(drive, "fx_N") - _steady(brake, "fx_N")) / (2 * kappa)
    stiffness = 0.5 * (_brush_stiffness(drive) + _brush_stiffness(brake))
    assert slope == pytest.approx(stiffness / (1 - kappa ** 2), rel=0.03)
    # About 15 times the load per unit slip: a light-truck tyre.
    assert 12 < slope / LOAD_N < 20


@pytest.mark.parametrize("kappa", [0.5, -0.5])
def test_large_longitudinal_slip_saturates_at_mu_fz(kappa):
    mu = 0.7
    road = RoadSurface.flat(6.0, 0.6, 0.002, x0_m=-1.0, mu=mu)
    _, forces = _roll(Tyre(), road, H_4KN, 0.0, 0.4, 0.002, kappa=kappa)
    ratio = _steady(forces, "fx_N") / (mu * _steady(forces, "fz_N"))
    assert math.copysign(1, ratio) == math.copysign(1, kappa)
    assert 0.95 < abs(ratio) <= 1.0 + 1e-9


def test_small_lateral_slip_gives_the_brush_cornering_stiffness():
    """Slip angle 0.2 %: Fy within 3 % of the same brush stiffness (measured 1.3 %),
    opposing the lateral sliding, with a self-aligning moment."""
    alpha = 0.002
    v_lat = -math.tan(alpha)  # the wheel heads alpha to the left of its path
    _, forces = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.4, 0.002, lateral_speed=v_lat)
    assert _steady(forces, "fy_N") == pytest.approx(_brush_stiffness(forces) * math.tan(alpha), rel=0.03)
    assert _steady(forces, "mz_N_m") < 0  # the patch's force acts behind its centre


def test_large_lateral_slip_saturates_at_mu_fz():
    _, forces = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.4, 0.002, lateral_speed=-math.tan(0.3))
    assert 0.95 < _steady(forces, "fy_N") / _steady(forces, "fz_N") <= 1.0 + 1e-9


def test_friction_sections_of_the_road_limit_the_force():
    road = RoadSurface.flat(6.0, 0.6, 0.002, x0_m=-1.0, mu=[(-1.0, 1.0), (0.5, 0.4)])
    _, forces = _roll(Tyre(), road, H_4KN, 0.6, 0.9, 0.002, kappa=-0.5)
    assert _steady(forces, "fx_N") / _steady(forces, "fz_N") == pytest.approx(-0.4, rel=0.01)


def test_free_rolling_carries_the_rolling_resistance():
    """Zero torque about the spin axis (found by a secant on the slip): the brush then
    carries Fx = -f_rr Fz (measured -40.3 N for -40.0 N, at kappa = -3.7e-4) and no
    lateral force."""
    def moment(kappa):
        _, forces = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.3, 0.002, kappa=kappa)
        return _steady(forces, "my_N_m"), forces
    k0, k1 = 0.0, -0.002
    m0, _ = moment(k0)
    m1, _ = moment(k1)
    k_free = k1 - m1 * (k1 - k0) / (m1 - m0)
    my, forces = moment(k_free)
    fz = _steady(forces, "fz_N")
    assert abs(my) < 0.5
    assert _steady(forces, "fx_N") == pytest.approx(-PARAMS.rolling_resistance_coefficient * fz, rel=0.05)
    assert abs(_steady(forces, "fy_N")) < 1e-6 * fz
    assert abs(k_free) < 2e-3  # the free-rolling radius is the parameter to 0.2 %


# ----------------------------------------------------------------------------- enveloping


def test_a_short_cleat_is_enveloped_unlike_a_point_follower():
    """10 mm x 10 mm cleat, wheel centre at the 4 kN height, rolled at 1 mm per step.

    Measured (standard): Fz rises by 1.29 kN at most, from 10 % of that rise to its peak
    over 70 mm (static contact length 0.10 m), stays above 10 % over 206 mm, and changes
    by at most 73 N per mm. A point follower (the vertical stiffness under the wheel
    centre) jumps by k_v x 10 mm = 4 kN within the cleat's 10 mm. Half and double
    resolution give a peak rise of 1.40 and 1.28 kN; Fx (-0.48 / +0.72 kN at standard)
    depends more on resolution on so sharp an obstacle (double: -0.46 / +0.38 kN; half
    never positive), as a 30 mm belt segment cannot bend around a 10 mm cleat.
    """
    cleat = _profile_road(lambda x: np.where((x >= 0.5) & (x <= 0.51), 0.01, 0.0))
    h = _height_for_load(LOAD_N, road=cleat)
    static = Tyre().solve_static([0.3, 0.0, h], _spin(0.0), cleat)
    xs, forces = _roll(Tyre(), cleat, h, 0.35, 0.65, 0.001, speed=0.05)
    fz = np.array([f.fz_N for f in forces])
    rise = fz - static.fz_N
    follower = K_V * np.maximum(0.0, np.interp(xs, *_cleat_xy()) + R0 - h) - static.fz_N
    peak = rise.max()
    assert follower.max() == pytest.approx(K_V * 0.01, rel=0.01)
    assert peak < 0.5 * follower.max()
    first = np.argmax(rise > 0.1 * peak)
    assert xs[np.argmax(rise)] - xs[first] >= 0.5 * static.contact_length_m
    assert np.ptp(xs[rise > 0.1 * peak]) >= static.contact_length_m  # spread over the patch and beyond
    assert np.abs(np.diff(fz)).max() < 0.1 * peak  # no spike at the cleat edges
    assert np.abs(np.diff(follower)).max() > 0.9 * follower.max()  # the follower's is one step
    # The cleat pushes the wheel back as it comes, forward as it leaves.
    fx = np.array([f.fx_N for f in forces])
    assert fx[(xs > 0.42) & (xs < 0.46)].mean() < -100 and fx[(xs > 0.55) & (xs < 0.58)].mean() > 100


def _cleat_xy():
    x = np.array([0.0, 0.4995, 0.5, 0.51, 0.5105, 1.0])
    return x, np.array([0.0, 0.0, 0.01, 0.01, 0.0, 0.0])


def _sine_run(resolution):
    road = _SINE
    params = PARAMS.with_resolution(resolution)
    h = params.unloaded_radius_m - 0.01
    xs, forces = _roll(Tyre(params), road, h, 0.3, 0.62, 0.002, speed=0.05)
    keep = xs >= 0.42  # after more than one contact length
    fz = np.array([f.fz_N for f in forces])[keep]
    fx = np.array([f.fx_N for f in forces])[keep]
    return fz, fx


_SINE = _profile_road(lambda x: 0.005 * np.sin(2 * np.pi * x / 0.1))


def test_resolution_convergence_on_a_sinusoidal_road():
    """Quasi-static roll over a 0.1 m wavelength, 5 mm amplitude sinusoid at the 4 kN
    height (10 mm below r0), 2 mm per step. Measured, standard against double: mean Fz
    0.08 %, Fz fluctuation (std) 0.43 %, mean Fx 5.2 %, Fx std 2.3 %; half against
    standard: 0.50 %, 1.5 %, 14 %, 13 %. As time series, relative to the load: rms
    differences 0.08 % (Fz) and 0.22 % (Fx) standard/double, 0.54 % and 0.58 %
    half/standard. Fz converges fast with the Hermite belt; Fx (about +170 N on 5 kN,
    a small balance of normal-force tilts and brush forces) more slowly."""
    half, standard, double = (_sine_run(r) for r in ("half", "standard", "double"))

    def rel(a, b):
        return abs(a - b) / abs(b)

    (fz_s, fx_s), (fz_d, fx_d), (fz_h, fx_h) = standard, double, half
    assert rel(fz_s.mean(), fz_d.mean()) < 0.01 and rel(fz_s.std(), fz_d.std()) < 0.02
    assert rel(fx_s.mean(), fx_d.mean()) < 0.10 and rel(fx_s.std(), fx_d.std()) < 0.10
    assert rel(fz_h.mean(), fz_s.mean()) < 0.02 and rel(fz_h.std(), fz_s.std()) < 0.04
    assert rel(fx_h.mean(), fx_s.mean()) < 0.25 and rel(fx_h.std(), fx_s.std()) < 0.25
    # The time series themselves, relative to the load: within 1 % for Fz and Fx.
    scale = fz_d.mean()
    assert np.sqrt(np.mean((fz_s - fz_d) ** 2)) / scale < 0.01
    assert np.sqrt(np.mean((fx_s - fx_d) ** 2)) / scale < 0.01


# ----------------------------------------------------------------------------- outputs and state


def test_outputs_agree_between_axes():
    _, forces = _roll(Tyre(), FLAT, H_4KN, 0.0, 0.1, 0.002, kappa=0.01, lateral_speed=-0.01)
    out: TyreForces = forces[-1]
    axes = out.wft_axes
    np.testing.assert_allclose(axes.T @ axes, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(axes @ out.wft[:3], out.force_world_N, atol=1e-9)
    np.testing.assert_allclose(axes @ out.wft[3:], out.torque_world_N_m, atol=1e-9)
    np.testing.assert_allclose(out.road_axes @ out.force_road_N, out.force_world_N, atol=1e-9)
    np.testing.assert_allclose(axes[:, 0], [1, 0, 0], atol=1e-12)  # heading +x, spin axis +y
    assert out.fx_N > 0 and out.fy_N > 0 and out.fz_N > 0  # drive slip, wheel sliding to the right


def test_runs_are_deterministic_and_state_round_trips():
    def run(tyre, n=20):
        return np.array([f.wft for f in _roll(tyre, _SINE, H_4KN, 0.3, 0.3 + 0.002 * n, 0.002, speed=0.05)[1]])
    np.testing.assert_array_equal(run(Tyre()), run(Tyre()))
    a, b = Tyre(), Tyre()
    run(a)
    b.set_state(a.get_state())
    step = (0.04, [0.5, 0.0, H_4KN], _spin(0.1), [0.05, 0, 0], [0, 0.05 / R_E, 0], _SINE)
    np.testing.assert_array_equal(a.step(*step).wft, b.step(*step).wft)


# ----------------------------------------------------------------------------- compiled kernels


def test_kernel_bilinear_lookup_equals_the_road_surface():
    """The kernels' fused height-and-slope lookup is RoadSurface.height_and_slope (random
    points, a fifth of them outside the grid and clamped, with zero slope across the edge)."""
    from roadtex.vehicle import tyre_kernels

    rng = np.random.default_rng(7)
    road = RoadSurface(RoadGrid(rng.normal(0.0, 0.002, (301, 121)), 0.001, 0.002, -0.1, -0.12))
    x = rng.uniform(-0.13, 0.23, 20000)
    y = rng.uniform(-0.14, 0.14, 20000)
    h, hx, hy, n_out = tyre_kernels.height_and_slope(*tyre_kernels.road_arrays(road), x, y)
    h0, hx0, hy0 = road.height_and_slope(x, y)
    for got, want in ((h, h0), (hx, hx0), (hy, hy0)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=0.0)
    assert n_out == road.out_of_grid_queries > 0.1 * x.size


@pytest.mark.parametrize("mu", [lambda x, y: np.full(np.shape(x), 0.7), "grid"])
def test_friction_callable_or_grid_gives_what_uniform_friction_gives(mu):
    """The kernels' friction paths (a Python callable, asked once per step at the contact
    points; a grid, interpolated in the kernel) against a uniform value, sliding hard."""
    def run(mu_spec):
        if isinstance(mu_spec, str):  # the flat road's grid is 3001 x 301 nodes
            mu_spec = np.full((3001, 301), 0.7)
        road = RoadSurface.flat(6.0, 0.6, 0.002, x0_m=-1.0, mu=mu_spec)
        return np.array([f.wft for f in _roll(Tyre(), road, H_4KN, 0.0, 0.02, 0.002, kappa=-0.5)[1]])
    uniform = run(0.7)
    np.testing.assert_allclose(run(mu), uniform, rtol=1e-12, atol=1e-9)
    assert np.abs(uniform[:, 0]).max() > 1000.0


def test_kernel_skip_field_bounds_the_road_slope_near_each_cell():
    """The Newton iterates skip elements by a bound on the road's slope within
    SKIP_CELLS grid cells (tyre_kernels.skip_field, 1 / sqrt(1 + L^2)): height
    differences between random points that close never exceed it."""
    from roadtex.vehicle import tyre_kernels

    rng = np.random.default_rng(3)
    z = rng.normal(0.0, 0.002, (201, 81))
    z[100:, :] += 0.01  # a 10 mm step across the road
    road = RoadSurface(RoadGrid(z, 0.001, 0.002, 0.0, 0.0))
    zf, geo, dims = tyre_kernels.road_arrays(road)
    q = tyre_kernels.skip_field(zf, geo, dims)
    reach = tyre_kernels.SKIP_CELLS * 0.001  # (the smaller pitch)
    p = np.column_stack([rng.uniform(0.0, 0.2, 20000), rng.uniform(0.0, 0.16, 20000)])
    angle = rng.uniform(0.0, 2 * np.pi, p.shape[0])
    step = rng.uniform(0.0, reach, p.shape[0])[:, None] * np.column_stack([np.cos(angle), np.sin(angle)])
    p2 = np.clip(p + step, 0.0, [0.2, 0.16])
    h1, h2 = road.height(p[:, 0], p[:, 1]), road.height(p2[:, 0], p2[:, 1])
    ix = np.minimum((p[:, 0] / 0.001).astype(int), 199)
    iy = np.minimum((p[:, 1] / 0.002).astype(int), 79)
    qk = q[ix * 81 + iy].astype(np.float64)
    slope_bound = np.sqrt(1.0 / qk ** 2 - 1.0)
    dist = np.hypot(*(p2 - p).T)
    assert np.all(np.abs(h2 - h1) <= slope_bound * dist + 1e-12)
    cells = q.reshape(201, 81)[:-1, :-1]  # (cell k = ix ny + iy; the last row and column are no cells)
    assert 0.0 < cells.min() and cells.max() <= 1.0


def _skip_field_whole(z, dx, dy, r):
    """skip_field's definition on whole fields (numpy): the slope of every cell, its running
    maximum over r cells along x, then along y."""
    ex = np.maximum(np.abs(z[1:, :-1] - z[:-1, :-1]), np.abs(z[1:, 1:] - z[:-1, 1:])) / dx
    ey = np.maximum(np.abs(z[:-1, 1:] - z[:-1, :-1]), np.abs(z[1:, 1:] - z[1:, :-1])) / dy
    slope = np.sqrt(ex * ex + ey * ey)
    n, m = slope.shape
    along = np.array([slope[max(i - r, 0): i + r + 1].max(axis=0) for i in range(n)])
    both = np.array([along[:, max(j - r, 0): j + r + 1].max(axis=1) for j in range(m)]).T
    out = np.zeros(z.shape, dtype=np.float32)
    out[:-1, :-1] = (1.0 / np.sqrt(1.0 + both * both) * (1.0 - 1e-6)).astype(np.float32)
    return out.ravel()


@pytest.mark.parametrize("shape", [(201, 81), (3, 5), (6, 2), (40, 3)])
def test_kernel_skip_field_row_by_row_is_the_whole_field_s(shape):
    from roadtex.vehicle import tyre_kernels

    z = np.random.default_rng(5).normal(0.0, 0.002, shape)
    road = RoadSurface(RoadGrid(z, 0.001, 0.002, 0.0, 0.0))
    zf, geo, dims = tyre_kernels.road_arrays(road)
    np.testing.assert_array_equal(tyre_kernels.skip_field(zf, geo, dims),
                                  _skip_field_whole(z, 0.001, 0.002, tyre_kernels.SKIP_CELLS))


def test_skipping_the_cells_that_cannot_touch_changes_nothing(monkeypatch):
    """With a skip field that allows no skipping (every element read in every Newton
    iterate), a roll over the sinusoidal road gives bit for bit the same forces and
    the same lookup counts."""
    import roadtex.vehicle.tyre as tyre_module

    def roll():
        _, forces = _roll(Tyre(), _SINE, H_4KN, 0.3, 0.36, 0.002, speed=0.5)
        return np.array([f.wft for f in forces]), [f.road_lookups for f in forces]
    skipping, lookups = roll()
    monkeypatch.setattr(tyre_module, "_skip_field", lambda road, arrays: np.zeros(arrays[0].size, np.float32))
    reading_all, lookups_all = roll()
    np.testing.assert_array_equal(skipping, reading_all)
    assert lookups == lookups_all


def test_state_keeps_the_row_strip_layout_of_the_bristles():
    """The tyre stores its bristles strip by strip; its state gives them per element row
    (around the belt) and strip, as always."""
    tyre = Tyre()
    _roll(tyre, FLAT, H_4KN, 0.0, 0.02, 0.002, kappa=0.05)
    d = tyre.get_state()["bristle_m"]
    assert d.shape == (PARAMS.n_segments * PARAMS.n_contact_elements, PARAMS.n_strips, 3)
    rows = np.flatnonzero(np.any(d != 0.0, axis=(1, 2))) % (PARAMS.n_segments * PARAMS.n_contact_elements)
    phi = (rows + 0.5) / (PARAMS.n_segments * PARAMS.n_contact_elements) * 2 * np.pi
    assert rows.size > 0 and np.all(np.cos(phi - tyre._phi_foot) > 0.99)  # the rows under the wheel
