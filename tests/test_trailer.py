"""The pybullet trailer: statics, the hitch, the pitch-bounce mode, and tyres on a flat road."""

import math

import numpy as np
import pytest

from roadtex.vehicle.contact import TyreOnRoad
from roadtex.vehicle.point_tyre import PointFollowerTyre
from roadtex.vehicle.quarter_car import GRAVITY_M_S2
from roadtex.vehicle.road_surface import RoadSurface
from roadtex.vehicle.trailer import WHEELS, Trailer, TrailerParams
from roadtex.vehicle.tyre import Tyre, TyreParams

PARAMS = dict(body_mass_kg=700.0, body_inertia_kg_m2=(250.0, 600.0, 700.0), cg_ahead_of_axle_m=0.25, cg_height_m=0.6,
              hitch_ahead_of_axle_m=2.6, hitch_height_m=0.45, track_m=1.6, unsprung_mass_kg=50.0, wheel_mass_kg=32.0,
              wheel_spin_inertia_kg_m2=1.6, spring_N_per_m=6.0e4, damper_Ns_per_m=3000.0)
K_T = 4.0e5


class Flat:
    def height(self, x, y):
        return np.zeros(np.shape(x))


def point_tyres(damping=1000.0):
    return {w: PointFollowerTyre(0.387, K_T, damping, Flat()) for w in WHEELS}


def test_static_loads_add_up_to_the_weight():
    p = TrailerParams(**PARAMS)
    total = (p.body_mass_kg + 2 * p.unsprung_mass_kg) * GRAVITY_M_S2
    assert p.hitch_load_N + 2 * p.wheel_load_N == pytest.approx(total, rel=1e-12)
    # moment balance about the axle: hitch load times its arm equals the weight times the CG's
    assert p.hitch_load_N * p.hitch_ahead_of_axle_m == pytest.approx(
        p.body_mass_kg * GRAVITY_M_S2 * p.cg_ahead_of_axle_m, rel=1e-12)
    qc = p.quarter_car()
    assert qc.sprung_mass_kg * GRAVITY_M_S2 == pytest.approx(p.spring_load_N)
    assert (qc.unsprung_mass_kg, qc.spring_N_per_m) == (p.unsprung_mass_kg, p.spring_N_per_m)


def test_towed_on_a_flat_road_it_carries_its_weight_on_wheels_and_hitch():
    p = TrailerParams(**PARAMS)
    tyres = point_tyres()
    with Trailer(p, tyres, K_T, 0.0, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        run = tr.run(5 / 3.6, 2.0, 5e-4)
        hitch = tr.pb.getConstraintState(tr.hitch, physicsClientId=tr.client)
        error = tr.hitch_error_m()
    assert run.stable, run.message
    for w in WHEELS:
        deflection = 0.387 - run.wheel_z_m[w][-1]
        assert K_T * deflection == pytest.approx(p.wheel_load_N, rel=0.005)
        assert run.wheel_y_m[w][-1] == pytest.approx(0.8 if w == "left" else -0.8, abs=1e-6)
    assert hitch[2] == pytest.approx(p.hitch_load_N, rel=0.005)
    assert abs(run.body_pitch_rad[-1]) < 1e-4 and abs(run.body_roll_rad[-1]) < 1e-6
    # the towing point advances at the speed; the ball joint follows it within one step's travel
    assert error < 5 / 3.6 * 5e-4 * 1.5
    assert run.wheel_x_m["left"][-1] - run.wheel_x_m["left"][0] == pytest.approx(5 / 3.6 * 2.0, rel=1e-3)


def test_pitch_bounce_about_the_hitch_matches_the_closed_form():
    # Undamped suspension, stiff point tyres: the body rocks about the hitch ball with
    # K = 2 k_eff L^2 and J = I_yy + m d^2 (unsprung masses moving little at this frequency).
    p = TrailerParams(**{**PARAMS, "damper_Ns_per_m": 0.0})
    tyres = point_tyres(damping=0.0)
    with Trailer(p, tyres, K_T, 0.0, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        # Springs 2 % stiffer in preload than the static state needs: the body starts rocking.
        tr.spring_preload_m *= 1.02
        run = tr.run(1e-6, 4.0, 5e-4)
    assert run.stable, run.message
    k_eff = p.spring_N_per_m * K_T / (p.spring_N_per_m + K_T)
    arm = p.hitch_ahead_of_axle_m
    dx, dz = arm - p.cg_ahead_of_axle_m, p.hitch_height_m - p.cg_height_m
    j = p.body_inertia_kg_m2[1] + p.body_mass_kg * (dx * dx + dz * dz)
    f_expected = math.sqrt(2 * k_eff * arm ** 2 / j) / (2 * math.pi)
    pitch = run.body_pitch_rad - run.body_pitch_rad.mean()
    spec = np.abs(np.fft.rfft(pitch * np.hanning(pitch.size), 64 * pitch.size))
    freqs = np.fft.rfftfreq(64 * pitch.size, 5e-4)
    band = freqs > 0.5
    f_measured = freqs[band][np.argmax(spec[band])]
    assert f_measured == pytest.approx(f_expected, rel=0.02), (f_measured, f_expected)


def test_multi_element_tyres_roll_freely_on_a_flat_road():
    p = TrailerParams(**PARAMS)
    tp = TyreParams.from_config({"resolution": "half"})
    roads = {"left": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=0.6), "right": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=-1.0)}
    tyres = {w: TyreOnRoad(Tyre(tp), roads[w]) for w in WHEELS}
    with Trailer(p, tyres, tp.vertical_stiffness_N_per_m, 0.3, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        run = tr.run(5 / 3.6, 0.6, 1e-3)
    assert run.stable, run.message
    for w in WHEELS:
        f = run.wft[w][-200:].mean(axis=0)
        assert f[2] == pytest.approx(p.wheel_load_N, rel=0.01)
        # free rolling: the brush carries the rolling resistance, nothing else
        assert f[0] == pytest.approx(-tp.rolling_resistance_coefficient * f[2], rel=0.1)
        assert abs(f[1]) < 1.0 and abs(f[3]) < 1.0 and abs(f[5]) < 1.0
        assert run.in_contact[w].all()
        spin = np.diff(run.wheel_angle_rad[w][-200:]).mean() / 1e-3
        assert spin * tp.effective_rolling_radius_m == pytest.approx(5 / 3.6, rel=0.01)


def test_divergence_is_reported_not_crashed():
    # A suspension far too soft for the load sinks through its travel limit.
    p = TrailerParams(**{**PARAMS, "spring_N_per_m": 2.0e3})
    with Trailer(p, point_tyres(), K_T, 0.0, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        tr.spring_preload_m = 0.0  # start with the spring unloaded: the body falls
        run = tr.run(5 / 3.6, 5.0, 5e-4, max_travel_m=0.1)
    assert not run.stable and "suspension travel" in run.message
    assert np.isfinite(run.body_z_m).all() and run.time_s.size < 10000


@pytest.mark.parametrize("change, message", [
    ({"body_inertia_kg_m2": (1.0, 2.0)}, "body_inertia_kg_m2"),
    ({"body_mass_kg": -1.0}, "body_mass_kg"),
    ({"wheel_mass_kg": 60.0}, "wheel_mass_kg"),
    ({"cg_ahead_of_axle_m": 3.0}, "cg_ahead_of_axle_m"),
])
def test_parameters_are_checked(change, message):
    with pytest.raises(ValueError, match=message):
        TrailerParams(**{**PARAMS, **change})


def test_from_config_names_missing_and_unknown_keys():
    cfg = {k: (list(v) if isinstance(v, tuple) else v) for k, v in PARAMS.items()}
    assert TrailerParams.from_config(cfg) == TrailerParams(**PARAMS)
    with pytest.raises(ValueError, match="track_m"):
        TrailerParams.from_config({k: v for k, v in cfg.items() if k != "track_m"})
    with pytest.raises(ValueError, match="axle_mass"):
        TrailerParams.from_config({**cfg, "axle_mass": 1.0})


def test_a_wrench_goes_on_as_force_and_pure_couple():
    # Record what apply_wrench sends to pybullet: the forces must sum to the force and
    # their moments about the centre to the torque, whatever the torque's direction.
    calls = []

    class FakePb:
        WORLD_FRAME = 1

        def applyExternalForce(self, body, link, f, p, frame, physicsClientId):
            calls.append((np.array(f), np.array(p)))

    from roadtex.vehicle.trailer import apply_wrench
    centre = np.array([0.3, -0.2, 0.4])
    rng = np.random.default_rng(3)
    for torque in ([0.0, 0.0, 0.0], [5.0, 0.0, 0.0], [0.0, -7.0, 0.0], *rng.normal(size=(5, 3)) * 50):
        calls.clear()
        force = rng.normal(size=3) * 100
        apply_wrench(FakePb(), 0, 1, 2, centre, force, torque)
        total = sum(f for f, _ in calls)
        moment = sum(np.cross(p - centre, f) for f, p in calls)
        np.testing.assert_allclose(total, force, atol=1e-9)
        np.testing.assert_allclose(moment, torque, atol=1e-9)


def test_an_axle_mode_keeps_the_static_loads_and_rings_at_the_coupled_frequency():
    """The modal mass is part of the hub's mass: the wheels carry the same loads. Released from 2 mm off
    its sag, it rings the hub at the coupled frequency of modal mass, hub + wheel, tyre and suspension
    (body held: 700 kg barely moves at these frequencies; light dampers, which shift the peaks)."""
    f_s, m_s = 25.0, 6.0
    p = TrailerParams(**{**PARAMS, "damper_Ns_per_m": 300.0, "axle_mode_Hz": f_s, "axle_mode_mass_kg": m_s,
                         "axle_mode_damping_ratio": 0.02})
    dt = 2.5e-4
    with Trailer(p, point_tyres(damping=200.0), K_T, 0.0, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        j = tr.mode_joint["left"]
        sag = tr.pb.getJointState(tr.body, j, physicsClientId=tr.client)[0]
        k_s = m_s * (2 * math.pi * f_s) ** 2
        assert sag == pytest.approx(-m_s * GRAVITY_M_S2 / k_s, rel=1e-9)
        tr.pb.resetJointState(tr.body, j, sag + 0.002, physicsClientId=tr.client)
        run = tr.run(1.0, 1.5, dt)
    assert run.stable, run.message
    # Static: after the ringing has died out the tyre carries the wheel load of the trailer without a mode.
    assert K_T * (0.387 - run.wheel_z_m["left"][-1]) == pytest.approx(TrailerParams(**PARAMS).wheel_load_N, rel=0.005)
    z = run.wheel_z_m["left"][int(0.05 / dt):int(0.8 / dt)]
    z = (z - z.mean()) * np.hanning(z.size)
    spec = np.abs(np.fft.rfft(z, 16 * z.size))
    f_peak = np.fft.rfftfreq(16 * z.size, dt)[np.argmax(spec)]
    m_h = p.unsprung_mass_kg - m_s
    k = np.array([[k_s, -k_s], [-k_s, k_s + K_T + p.spring_N_per_m]])
    w2 = np.linalg.eigvals(np.linalg.solve(np.diag([m_s, m_h]), k))
    freqs = np.sqrt(np.sort(w2.real)) / (2 * math.pi)
    assert min(abs(f_peak - f) / f for f in freqs) < 0.015, (f_peak, freqs)


@pytest.mark.parametrize("mu", [0.5, 0.9])
def test_locked_wheels_slide_with_the_friction_of_the_road(mu):
    """Locked-wheel skid test: the held wheels do not turn and each tyre's longitudinal force is the
    road's friction times its load (Coulomb, full sliding); the weight still rests on wheels and hitch."""
    p = TrailerParams(**PARAMS)
    tp = TyreParams.from_config({"resolution": "half"})
    roads = {"left": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=0.6, mu=mu),
             "right": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=-1.0, mu=mu)}
    tyres = {w: TyreOnRoad(Tyre(tp), roads[w]) for w in WHEELS}
    with Trailer(p, tyres, tp.vertical_stiffness_N_per_m, 0.3, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        run = tr.run(5 / 3.6, 0.6, 1e-3, locked_wheels=True)
    assert run.stable, run.message
    fz_total = 0.0
    for w in WHEELS:
        f = run.wft[w][-200:].mean(axis=0)
        assert f[0] == pytest.approx(-mu * f[2], rel=0.01)
        assert abs(f[1]) < 0.01 * f[2]
        assert np.ptp(run.wheel_angle_rad[w]) < 1e-3
        fz_total += f[2]
    # The drag pitches the trailer about the hitch: the wheels' share of the weight changes, and a
    # friction force below the axle lifts the rear; the sum stays within the hitch's share of it.
    assert 0.8 * 2 * p.wheel_load_N < fz_total < 1.2 * 2 * p.wheel_load_N


def test_a_locked_wheel_follows_a_friction_step_within_its_contact_length():
    """Two friction sections: a locked tyre's -Fx/Fz is mu of the road under it, the change over about a
    contact length (the footprint straddles the boundary)."""
    p = TrailerParams(**PARAMS)
    tp = TyreParams.from_config({"resolution": "half"})
    step_x = 0.9
    mu = [(-10.0, 0.9), (step_x, 0.45)]
    roads = {"left": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=0.6, mu=mu),
             "right": RoadSurface.flat(2.0, 0.4, 0.01, y0_m=-1.0, mu=0.9)}
    tyres = {w: TyreOnRoad(Tyre(tp), roads[w]) for w in WHEELS}
    with Trailer(p, tyres, tp.vertical_stiffness_N_per_m, 0.3, 0.8, {"left": 0.0, "right": 0.0}) as tr:
        run = tr.run(5 / 3.6, 1.2, 1e-3, locked_wheels=True)
    assert run.stable, run.message
    x = run.wheel_x_m["left"]
    ratio = -run.wft["left"][:, 0] / run.wft["left"][:, 2]
    before = (x > 0.55) & (x < step_x - 0.1)
    after = x > step_x + 0.1
    assert before.sum() > 50 and after.sum() > 50
    assert np.median(ratio[before]) == pytest.approx(0.9, rel=0.02)
    assert np.median(ratio[after]) == pytest.approx(0.45, rel=0.02)
