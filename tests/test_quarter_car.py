"""The pybullet quarter car against the closed-form two-degree-of-freedom response."""

import numpy as np
import pytest

from roadtex.vehicle.analytic import natural_frequencies_hz, quarter_car_frf
from roadtex.vehicle.point_tyre import PointFollowerTyre
from roadtex.vehicle.quarter_car import GRAVITY_M_S2, QuarterCar, QuarterCarParams

PARAMS = QuarterCarParams(sprung_mass_kg=300.0, unsprung_mass_kg=40.0, wheel_mass_kg=25.0,
                          wheel_spin_inertia_kg_m2=1.5, spring_N_per_m=2.0e4, damper_Ns_per_m=1500.0)
K_T, C_T, R0 = 4.0e5, 0.0, 0.387
SPEED = 10.0
# Forces are applied explicitly, so the error is first order in the step: measured 5 % near
# wheel hop at 0.5 ms and 1 % at 0.1 ms, the step the vehicle runs use.
DT = 1e-4


class SineRoad:
    def __init__(self, amplitude_m, wavelength_m):
        self.a, self.lam = amplitude_m, wavelength_m

    def height(self, x, y):
        return self.a * np.sin(2 * np.pi * np.asarray(x) / self.lam)


class FlatRoad:
    def height(self, x, y):
        return np.zeros(np.shape(x))


def test_closed_form_limits():
    f = np.array([1e-4, 1e3])
    hs, hu = quarter_car_frf(f, 300, 40, 2e4, 1500, 4e5)
    # Quasi-static input: everything follows the road; far above wheel hop nothing does.
    np.testing.assert_allclose(np.abs(hs[0]), 1, atol=1e-6)
    np.testing.assert_allclose(np.abs(hu[0]), 1, atol=1e-6)
    assert np.abs(hs[1]) < 1e-4 and np.abs(hu[1]) < 0.1
    f_body, f_hop = natural_frequencies_hz(300, 40, 2e4, 4e5)
    # Textbook approximations: body sqrt(k kt / (k + kt) / ms), hop sqrt((k + kt) / mu).
    assert f_body == pytest.approx(np.sqrt(2e4 * 4e5 / 4.2e5 / 300) / (2 * np.pi), rel=0.02)
    assert f_hop == pytest.approx(np.sqrt(4.2e5 / 40) / (2 * np.pi), rel=0.02)


def test_static_load_within_half_a_percent():
    with QuarterCar(PARAMS, PointFollowerTyre(R0, K_T, 2000.0, FlatRoad()), K_T) as car:
        run = car.run(SPEED, 3.0, DT)
    assert run.stable and run.in_contact.all()
    fz = run.force_world_N[-5000:, 2].mean()
    weight = (PARAMS.sprung_mass_kg + PARAMS.unsprung_mass_kg) * GRAVITY_M_S2
    assert fz == pytest.approx(weight, rel=0.005)


def _amplitude(t, z, f):
    a = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t), np.ones_like(t), t])
    coef, *_ = np.linalg.lstsq(a, z, rcond=None)
    return np.hypot(coef[0], coef[1])


@pytest.mark.parametrize("freq_hz", [0.5, 1.0, 2.0, 5.0, 10.0, 15.0, 20.0])
def test_response_to_a_sine_road_matches_the_closed_form(freq_hz):
    amp = 0.002
    road = SineRoad(amp, SPEED / freq_hz)
    periods = max(8, int(np.ceil(4.0 * freq_hz)))
    settle = 3.0
    duration = settle + periods / freq_hz
    with QuarterCar(PARAMS, PointFollowerTyre(R0, K_T, C_T, road), K_T) as car:
        run = car.run(SPEED, duration, DT)
    assert run.stable and run.in_contact.all()
    keep = run.time_s >= settle
    # The road at the wheel is a sine in time of the excitation frequency.
    hs, hu = quarter_car_frf(freq_hz, PARAMS.sprung_mass_kg, PARAMS.unsprung_mass_kg, PARAMS.spring_N_per_m,
                             PARAMS.damper_Ns_per_m, K_T, C_T)
    t = run.time_s[keep]
    assert _amplitude(t, run.body_z_m[keep], freq_hz) / amp == pytest.approx(abs(hs), rel=0.03)
    assert _amplitude(t, run.hub_z_m[keep], freq_hz) / amp == pytest.approx(abs(hu), rel=0.03)


def test_divergence_is_reported_not_crashed():
    # A road step far beyond the suspension travel: the run stops and says why.
    class Cliff:
        def height(self, x, y):
            return np.where(np.asarray(x) > 1.0, 0.5, 0.0)

    with QuarterCar(PARAMS, PointFollowerTyre(R0, K_T, 0.0, Cliff()), K_T) as car:
        run = car.run(SPEED, 1.0, DT)
    assert not run.stable and "travel" in run.message
    assert run.time_s.size < 10000 and np.isfinite(run.body_z_m).all()


def test_quarter_car_on_the_multi_element_tyre_carries_its_weight_and_rolls():
    """The study's tyre in the pybullet car: static load within 0.5 % on a flat road at
    5 km/h (1 ms steps). The wheel starts spinning at v / r0, too slow for its rolling
    radius r_e: the brush force must spin it up to v / r_e (measured within 0.05 %),
    leaving rolling resistance (1 % of the load) as the only drag."""
    from roadtex.vehicle.contact import TyreOnRoad
    from roadtex.vehicle.road_surface import RoadSurface
    from roadtex.vehicle.tyre import Tyre, TyreParams

    params = TyreParams.from_config({"resolution": "half"})
    tyre = TyreOnRoad(Tyre(params), RoadSurface.flat(6.0, 0.6, 0.002))
    speed, dt = 5 / 3.6, 1e-3
    with QuarterCar(PARAMS, tyre, params.vertical_stiffness_N_per_m, x0_m=0.5) as car:
        run = car.run(speed, 2.5, dt)
    assert run.stable and run.in_contact.all()
    weight = (PARAMS.sprung_mass_kg + PARAMS.unsprung_mass_kg) * GRAVITY_M_S2
    late = slice(-500, None)
    assert run.force_world_N[late, 2].mean() == pytest.approx(weight, rel=0.005)
    fx = run.force_world_N[late, 0].mean()
    assert -0.03 * weight < fx < 0
    omega = np.median(np.diff(run.wheel_angle_rad[late]) / dt)
    assert omega == pytest.approx(speed / params.effective_rolling_radius_m, rel=0.01)


def test_quarter_car_parameters_are_checked():
    cfg = {f: getattr(PARAMS, f) for f in PARAMS.__dataclass_fields__}
    assert QuarterCarParams.from_config(cfg) == PARAMS
    with pytest.raises(ValueError, match="spring_N_per_m"):
        QuarterCarParams.from_config({k: v for k, v in cfg.items() if k != "spring_N_per_m"})
    with pytest.raises(ValueError, match="sprung_mass_kg must be positive"):
        QuarterCarParams.from_config({**cfg, "sprung_mass_kg": -1.0})
    with pytest.raises(ValueError, match="wheel_mass_kg is part of unsprung_mass_kg"):
        QuarterCarParams.from_config({**cfg, "wheel_mass_kg": 50.0})
