"""Diagnosis cases built from run series: alignment, grid, labels, time step, sensitivities, and a
hidden transducer lag found through them at three speeds."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from roadtex.diagnosis.engine import (
    Gain,
    Recalibration,
    SegmentScale,
    TimeLag,
    diagnose,
)
from roadtex.diagnosis.vehicle_cases import segment_labels, vehicle_case

SEGMENTS = [{"x_start_m": 0.0, "x_end_m": 1.0, "surface": "floor"},
            {"x_start_m": 1.0, "x_end_m": 2.2, "surface": "granite_paving"},
            {"x_start_m": 2.2, "x_end_m": 3.5, "surface": "floor"}]
RATE_HZ = 2000.0


def road_force(x, seed):
    # a load that depends on position only (the road), so runs at any speed see the same input
    rng = np.random.default_rng(seed)
    k = np.arange(1, 60)
    amp = rng.normal(0, 1, k.size) / k
    phase = rng.uniform(0, 2 * np.pi, k.size)
    return 3000.0 + 150.0 * np.sum(amp[:, None] * np.cos(2 * np.pi * k[:, None] * x[None, :] / 0.8 + phase[:, None]),
                                   axis=0)


def series(speed_kmh, x0, force, lag_s=0.0, noise=0.0, seed=0, stiff=0.0):
    v = speed_kmh / 3.6
    t = np.arange(0, 3.2 / v, 1 / RATE_HZ)
    x = x0 + v * t
    f = force(x - v * lag_s)
    if stiff:
        f = f + stiff * (f - np.convolve(f, np.ones(9) / 9, mode="same"))
    f = f + noise * np.random.default_rng(seed).standard_normal(t.size)
    return pd.DataFrame({"time_s": t, "distance_m": x, "left_fz_N": f, "left_fx_N": 0.1 * f})


def meta(speed_kmh):
    return {"measured_wheel": "left", "speed_kmh": speed_kmh, "segments": SEGMENTS}


def test_segment_labels():
    lab = segment_labels(np.array([-0.1, 0.5, 1.0, 2.19, 2.2, 3.6]), SEGMENTS)
    assert lab.tolist() == ["", "floor", "granite_paving", "granite_paving", "floor", ""]


def test_case_is_aligned_labelled_and_timed():
    force = lambda x: road_force(x, 1)
    sim = series(5.0, 0.0, force)
    meas = series(5.0, 0.03, force)  # the log starts 30 mm further on...
    meas["distance_m"] -= 0.03  # ...but its start mark says 0
    stiff = series(5.0, 0.0, force, stiff=0.1)
    case = vehicle_case("r1", meas, meta(5.0), sim, meta(5.0), "fx_N", training=True,
                        sensitivities={"stiffness": stiff})
    assert case.meta["offset_m"] == pytest.approx(0.03, abs=5e-4)
    assert case.time_step_s == pytest.approx(1e-3 / (5 / 3.6))
    grid = case.meta["distance_m"]
    assert grid[0] == pytest.approx(0.03 + 0.25, abs=1e-3) and np.all(np.diff(grid) > 0)
    assert set(case.labels.tolist()) == {"floor", "granite_paving"}
    # aligned: the measured Fx is the simulated one
    assert case.error_pct() < 0.5
    s = case.meta["sensitivities"]["stiffness"]
    assert s.shape == grid.shape and 0 < np.abs(s).max() < 0.2 * np.abs(case.predicted).max()


def test_distance_alignment_absorbs_a_time_lag_into_offsets_that_grow_with_speed():
    """Aligning a log on distance (the start mark's error) also removes a transducer lag at
    that speed: the lag is left in the alignment offsets, ``v * tau``, not in the residual.
    So the residual-based sensor_lag candidate finds nothing here, and the lag must be read
    from the offsets across speeds (next: a candidate on the offsets)."""
    lag_s = 0.006
    cases = []
    for i, v in enumerate((5.0, 10.0, 15.0)):
        force = lambda x, i=i: road_force(x, 10 + i)
        sim = series(v, 0.0, force)
        for repeat in (1, 2):
            meas = series(v, 0.0, force, lag_s=lag_s, noise=5.0, seed=repeat)
            cases.append(vehicle_case(f"v{v:g}_r{repeat}", meas, meta(v), sim, meta(v), "fz_N",
                                      training=(repeat == 1 and i < 2)))
    speeds = np.array([c.meta["speed_kmh"] / 3.6 for c in cases])
    offsets = np.array([c.meta["offset_m"] for c in cases])
    # the log lags, so it matches the simulation shifted back by v * tau
    slope = np.polyfit(speeds, offsets, 1)[0]
    assert -slope == pytest.approx(lag_s, rel=0.1)
    out = diagnose(cases, [Gain(), TimeLag(0.05), SegmentScale("granite_paving")], Recalibration())
    assert all(a["name"] != "sensor_lag" for a in out["accepted"])
