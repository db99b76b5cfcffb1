"""Radial run-out: the series, the wrapped tyre's kinematics, and the trailer riding an out-of-round tyre."""

import math

import numpy as np
import pytest

from roadtex.vehicle.point_tyre import PointFollowerTyre
from roadtex.vehicle.runout import RadialRunout, RunoutTyre


class Flat:
    def height(self, x, y):
        return np.zeros(np.shape(x))


def test_the_series_its_rate_and_orders():
    ro = RadialRunout.from_orders([1e-3, 0.4e-3], [math.radians(30), math.radians(200)])
    th = np.linspace(0, 2 * np.pi, 2001)
    expect = 1e-3 * np.cos(th - math.radians(30)) + 0.4e-3 * np.cos(2 * th - math.radians(200))
    np.testing.assert_allclose(ro.radius_change_m(th), expect, atol=1e-15)
    np.testing.assert_allclose(ro.rate_m_per_rad(th)[1:-1], np.gradient(expect, th)[1:-1], atol=2e-8)
    assert ro.amplitudes_m() == pytest.approx([1e-3, 0.4e-3])
    with pytest.raises(ValueError, match="under"):
        RadialRunout(((0.01, 0.0),))
    with pytest.raises(ValueError, match="finite pairs"):
        RadialRunout(((float("nan"), 0.0),))


def test_a_wheel_held_at_one_height_feels_the_run_out_as_a_tyre_deflection():
    """Centre held at r0 - d above a flat road, spinning at w: the point tyre reads k (d + dr(theta)), with
    theta integrated from the start angle as pybullet integrates the joint, and its damper the run-out's rate."""
    k, c, r0, d = 4e5, 500.0, 0.387, 0.01
    ro = RadialRunout.from_orders([0.8e-3, 0.3e-3], [0.4, 1.1])
    tyre = RunoutTyre(PointFollowerTyre(r0, k, c, Flat()), ro, start_angle_rad=0.7)
    rot = np.eye(3)
    w, dt = 3.6, 1e-3
    theta = 0.7
    for i in range(400):
        if i:
            theta += dt * w
        f = tyre.step(dt, np.array([0.0, 0.0, r0 - d]), rot, np.zeros(3), np.array([0.0, w, 0.0]))
        mid = theta + 0.5 * dt * w
        expect = k * (d + float(ro.radius_change_m(mid))) + c * float(ro.rate_m_per_rad(mid)) * w
        assert f.fz_N == pytest.approx(expect, rel=1e-9)
    # The force acts at the shifted centre: about the wheel centre a vertical force has no moment.
    np.testing.assert_allclose(f.torque_world_Nm, 0.0, atol=1e-12)


def test_the_trailer_on_an_out_of_round_tyre_at_walking_pace_rides_up_on_it():
    """Hitch and two wheels carry the body statically determinately: at walking pace a run-out lifts the
    wheel centre by dr(theta) (the body tilts to follow) and leaves the wheel load nearly unchanged, far
    from the ``k_s k_t / (k_s + k_t) dr`` a wheel under a held body would feel. Hence at 5 km/h the
    diagnosis hardly sees a run-out (tests/test_diagnosis_trailer_effects.py)."""
    from roadtex.vehicle.contact import TyreOnRoad
    from roadtex.vehicle.road_surface import RoadSurface
    from roadtex.vehicle.trailer import WHEELS, Trailer, TrailerParams
    from roadtex.vehicle.tyre import Tyre, TyreParams
    from tests.test_trailer import PARAMS

    p = TrailerParams(**PARAMS)
    tp = TyreParams.from_config({"resolution": "half"})
    roads = {"left": RoadSurface.flat(12.0, 0.8, 0.01, x0_m=-1.0, y0_m=0.4),
             "right": RoadSurface.flat(12.0, 0.8, 0.01, x0_m=-1.0, y0_m=-1.2)}
    ro = RadialRunout.from_orders([1e-3], [0.0])
    runs = {}
    for name in ("round", "runout"):
        tyres = {w: TyreOnRoad(Tyre(tp), roads[w]) for w in WHEELS}
        if name == "runout":
            tyres["left"] = RunoutTyre(tyres["left"], ro, 0.3)
        with Trailer(p, tyres, tp.vertical_stiffness_N_per_m, 0.0, 0.8, {"left": 0.0, "right": 0.0}) as tr:
            runs[name] = tr.run(2.0 / 3.6, 12.0, 1e-3, wheel_start_angle_rad={"left": 0.3})
        assert runs[name].stable, runs[name].message
    r, o = runs["runout"], runs["round"]
    keep = r.time_s > 2.0
    theta = r.wheel_angle_rad["left"][keep]
    a = np.column_stack([np.cos(theta), np.sin(theta)])
    lift, *_ = np.linalg.lstsq(a, (r.wheel_z_m["left"] - o.wheel_z_m["left"])[keep], rcond=None)
    assert lift[0] == pytest.approx(1e-3, rel=0.05) and abs(lift[1]) < 5e-5, lift
    load, *_ = np.linalg.lstsq(a, (r.wft["left"][:, 2] - o.wft["left"][:, 2])[keep], rcond=None)
    held = p.spring_N_per_m * tp.vertical_stiffness_N_per_m / (p.spring_N_per_m + tp.vertical_stiffness_N_per_m)
    assert np.hypot(*load) < 0.2 * held * 1e-3, (load, held * 1e-3)


def test_one_extended_run_leaves_the_run_out_out_and_says_so():
    from roadtex.vehicle.extension import ModelExtension

    ext = ModelExtension.from_dict({"tyre_factors": {"vertical_stiffness_N_per_m": 1.1},
                                    "wheel_runout": [[1e-3, 0.0], [0.0, 2e-4]]})
    one, omitted = ext.for_one_run()
    assert one.wheel_runout == [] and one.tyre_factors == ext.tyre_factors
    assert omitted == {"wheel_runout": [[1e-3, 0.0], [0.0, 2e-4]]}
    assert ModelExtension().for_one_run() == (ModelExtension(), {})
    assert ext.runout().amplitudes_m() == pytest.approx([1e-3, 2e-4])
