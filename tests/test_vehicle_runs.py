"""Vehicle runs from parameters: time stepping, the run-series format, the flat track, and
the measured world's trailer runs (the campaign's wheel-force logs)."""

import copy
import json

import numpy as np
import pandas as pd
import pytest
import yaml

from roadtex.campaign.wft import measured_series, read_wft_csv
from roadtex.site.instruments import trailer_runs
from roadtex.surface.grid import RoadGrid
from roadtex.tables.vehicle_tables import load_run
from roadtex.vehicle.runs import WFT_CHANNELS, SimulationSettings, _block_mean, flat_track_height, level_on_segments
from roadtex.vehicle.study import run_from_config
from tests.conftest import REPO

CONFIG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
SEGMENTS = [{"name": "approach", "x_start_m": 0.0, "x_end_m": 0.3, "surface": "floor"},
            {"name": "block", "x_start_m": 0.3, "x_end_m": 1.2, "surface": "granite_paving"}]


def test_substeps_keep_the_travel_per_step_and_the_output_rate():
    s = SimulationSettings()
    assert s.substeps(5 / 3.6) == (1, 5e-4)
    n, dt = s.substeps(60 / 3.6)
    assert n == 9 and dt * 60 / 3.6 <= 1e-3 and n * dt == pytest.approx(5e-4)
    assert SimulationSettings(min_substeps=2).substeps(1e-3)[0] == 2
    with pytest.raises(ValueError, match="output_rate_Hz"):
        SimulationSettings(output_rate_Hz=0)
    with pytest.raises(ValueError, match="unknown simulation setting 'dt'"):
        SimulationSettings.from_config({"dt": 1e-3})


def test_block_mean_is_the_mean_of_each_output_interval():
    a = np.arange(12.0)
    np.testing.assert_array_equal(_block_mean(a, 3), [1, 4, 7, 10])
    np.testing.assert_array_equal(_block_mean(a[:, None] * [1, 2], 4), [[1.5, 3], [5.5, 11], [9.5, 19]])


def test_flat_track_is_levelled_on_the_floor_segments():
    z = np.zeros((121, 11))
    z[:31] = 0.002  # the floor
    z[31:] = 0.06
    z[5, 5] = np.nan
    grid = RoadGrid(z, 0.01, 0.01, 0.0, -0.05)
    assert flat_track_height(grid, SEGMENTS, ["floor"]) == pytest.approx(0.002)
    with pytest.raises(ValueError, match="no segment"):
        flat_track_height(grid, SEGMENTS, ["gravel"])


def _sine_grid(length_m=1.4, step=0.005):
    x = np.arange(0, length_m + step / 2, step)
    y = np.arange(-0.25, 0.25 + step / 2, step)
    z = 0.003 * np.sin(2 * np.pi * x / 0.25)[:, None] + 0 * y[None, :]
    return RoadGrid(z, step, step, 0.0, -0.25)


def test_quarter_car_run_writes_the_series_format():
    cfg = copy.deepcopy(CONFIG["vehicle"])
    series, meta = run_from_config("quarter_car", _sine_grid(), SEGMENTS, cfg, 10.0, "half")
    assert meta["stable"] and meta["measured_wheel"] == "wheel" and meta["tyre_resolution"] == "half"
    assert meta["substeps"] == 2 and meta["dt_s"] == pytest.approx(2.5e-4) and meta["output_rate_Hz"] == 2000
    cols = ["time_s", "distance_m", "wheel_x_m", *(f"wheel_{c}" for c in WFT_CHANNELS), "wheel_angle_rad",
            "wheel_in_contact"]
    assert list(series.columns) == cols
    np.testing.assert_allclose(np.diff(series["time_s"]), 5e-4, rtol=1e-9)
    assert np.all(np.diff(series["distance_m"]) > 0)
    assert series["distance_m"].iloc[0] == pytest.approx(0.2, abs=1e-3)
    assert series["distance_m"].iloc[-1] == pytest.approx(1.2 - 0.2, abs=2e-3)
    # the mean load is about the quarter car's weight (the body's bounce, 1.8 Hz and 0.3 of
    # critical, has not settled within this short run); the sine road makes it fluctuate
    from roadtex.vehicle.trailer import TrailerParams
    qc = TrailerParams.from_config(cfg["trailer"]).quarter_car()
    weight = (qc.sprung_mass_kg + qc.unsprung_mass_kg) * 9.81
    late = series["distance_m"] > 0.5
    assert series.loc[late, "wheel_fz_N"].mean() == pytest.approx(weight, rel=0.05)
    assert series.loc[late, "wheel_fz_N"].std() > 50
    assert series["wheel_in_contact"].all()


def test_trailer_run_puts_the_right_wheel_on_a_level_track(tmp_path):
    cfg = copy.deepcopy(CONFIG["vehicle"])
    cfg["trailer_run"]["start_x_m"] = -0.3
    grid = _sine_grid()
    series, meta = run_from_config("trailer", grid, SEGMENTS, cfg, 5.0, "half")
    assert meta["stable"], meta["message"]
    assert meta["wheels"] == ["left", "right"] and meta["measured_wheel"] == "left"
    # the road is levelled on its floor (the approach) first; the level track lies at the floor's median
    levelled, fit = level_on_segments(grid, SEGMENTS, ["floor"])
    assert meta["levelling"] == fit
    assert meta["flat_track_height_m"] == pytest.approx(float(np.median(levelled.z[:61])), abs=1e-9)
    # the sine road excites the left wheel, the level track leaves the right one steadier
    assert series["left_fz_N"].std() > 2 * series["right_fz_N"].std()
    series.to_parquet(tmp_path / "series.parquet")
    (tmp_path / "run.json").write_text(json.dumps({**meta, "section": "s", "road_resolution_mm": 5.0}))
    s, m = load_run(tmp_path / "series.parquet", tmp_path / "run.json")
    assert len(s) == len(series) and m["vehicle"] == "trailer"


def _small_site():
    cfg = copy.deepcopy(CONFIG["campaign"])
    cfg["seed"] = 11
    cfg["trailer_block"].update(width_m=0.3, block_length_m=0.2, block_height_mm=20, approach_m=0.1)
    cfg["wft"].update(repeats=1, tyre_resolution="half", start_x_m=-0.2, end_margin_m=0.1, effects=[])
    return cfg


def test_measured_world_log_reads_back_as_a_run(tmp_path):
    cfg = _small_site()
    trailer_runs.write_run(cfg, 1, tmp_path)
    entry = trailer_runs.manifest_entry(cfg, 1)
    md = entry["metadata"]
    log = read_wft_csv(tmp_path / entry["file"], md["wheels"], md["sample_rate_Hz"])
    truth = json.loads((tmp_path / "truth" / "wft" / "trailer_5kmh_r1.json").read_text())
    true = pd.read_parquet(tmp_path / "truth" / "wft" / "trailer_5kmh_r1.parquet")
    assert truth["effects"] == [] and truth["true_axle_start_x_m"] == -0.2
    # the manifest's start mark carries the light gate's error, the truth keeps the real start
    assert md["x_start_m"] == pytest.approx(truth["reported_start_mark_m"], abs=1e-6)
    assert md["x_start_m"] != truth["true_axle_start_x_m"]
    # 2 kHz log of a 4 kHz truth: the sensor's mean load equals the true one within its offset
    assert np.diff(log["time_s"]).mean() == pytest.approx(5e-4, rel=1e-6)
    sd = cfg["wft"]["sensor"]["force_offset_sd_N"]
    assert abs(log["left_fz_N"].mean() - true["left_fz_N"].mean()) < 4 * sd
    series = measured_series(log, md)
    assert series["distance_m"].iloc[0] == pytest.approx(md["x_start_m"])


def test_effects_act_on_the_measured_world_only(tmp_path):
    cfg = _small_site()
    cfg["wft"]["effects"] = [{"name": "wft_gain", "channel": "fz_N", "gain": 1.05}]
    world, applied = trailer_runs.measured_world(cfg, 1)
    assert applied == [{"name": "wft_gain", "wheel": "left", "channel": "fz_N", "gain": 1.05}]
    log = pd.DataFrame({"left_fz_N": [100.0], "left_fx_N": [1.0]})
    out = world.log_processors[0](log)
    assert out["left_fz_N"].iloc[0] == pytest.approx(105.0) and out["left_fx_N"].iloc[0] == 1.0
    cfg["wft"]["effects"] = [{"name": "tyre_on_fire"}]
    with pytest.raises(ValueError, match="unknown effect 'tyre_on_fire'"):
        trailer_runs.measured_world(cfg, 1)


def test_levelling_removes_the_tilt_of_the_floor_segments():
    x = np.arange(0, 1.2 + 1e-9, 0.01)
    y = np.arange(-0.05, 0.05 + 1e-9, 0.01)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    block = np.where(xx > 0.3, 0.06, 0.0)
    tilted = block + 0.02 * xx - 0.01 * yy + 0.001
    grid = RoadGrid(tilted, 0.01, 0.01, 0.0, -0.05)
    segments = SEGMENTS + [{"name": "exit", "x_start_m": 1.25, "x_end_m": 1.5, "surface": "floor"}]
    # only the approach is floor inside this grid: the plane comes from it alone
    levelled, fit = level_on_segments(grid, segments, ["floor"])
    assert fit["slope_x"] == pytest.approx(0.02, abs=1e-9) and fit["slope_y"] == pytest.approx(-0.01, abs=1e-9)
    assert fit["rms_residual_m"] < 1e-12
    floor = levelled.z[:31]
    np.testing.assert_allclose(floor, floor.mean(), atol=1e-12)
    # the block keeps its height above the floor
    assert levelled.z[100, 5] - floor.mean() == pytest.approx(0.06, abs=1e-9)


def test_on_the_true_road_the_pipeline_trailer_reproduces_the_measured_world(tmp_path):
    # Same tyre resolution and trailer in both worlds, no effects: what remains between the
    # pipeline's run on the true road and the measured world's true signals is the step
    # (0.5 ms against 0.25 ms) and the floor texture under the right wheel (level in the model).
    cfg = _small_site()
    trailer_runs.write_run(cfg, 1, tmp_path)
    truth = json.loads((tmp_path / "truth" / "wft" / "trailer_5kmh_r1.json").read_text())
    true = pd.read_parquet(tmp_path / "truth" / "wft" / "trailer_5kmh_r1.parquet")
    world, _ = trailer_runs.measured_world(cfg, 1)
    vcfg = copy.deepcopy(CONFIG["vehicle"])
    vcfg["trailer_run"].update(start_x_m=cfg["wft"]["start_x_m"], end_margin_m=cfg["wft"]["end_margin_m"],
                               track_y_m=truth["left_track_y_m"])
    from roadtex.site.sections import build_site
    segments = build_site(cfg, cfg["seed"]).get("trailer_block").describe()["segments"]
    series, meta = run_from_config("trailer", world.left_road.grid, segments, vcfg, 5.0, "half")
    assert meta["stable"] and abs(meta["levelling"]["slope_x"]) < 1e-3
    for lo, hi in ((-0.15, 0.0), (0.25, 0.4)):
        a = series[(series["distance_m"] > lo) & (series["distance_m"] < hi)]
        b = true[(true["distance_m"] > lo) & (true["distance_m"] < hi)]
        for ch, tol in (("fx_N", 5.0), ("fy_N", 5.0), ("fz_N", 10.0), ("mx_N_m", 3.0), ("mz_N_m", 1.0)):
            assert a[f"left_{ch}"].mean() == pytest.approx(b[f"left_{ch}"].mean(), abs=tol), (lo, ch)


def test_the_new_tyre_and_axle_effects_edit_the_world_and_refuse_bad_parameters():
    cfg = _small_site()
    cfg["wft"]["effects"] = [{"name": "tyre_enveloping", "bending_factor": 3.0},
                             {"name": "axle_mode", "frequency_Hz": 14.0, "mass_kg": 6.0},
                             {"name": "tyre_runout", "order1_mm": 0.8, "phase1_deg": 30.0}]
    world, applied = trailer_runs.measured_world(cfg, 1)
    assert world.trailer.axle_mode_Hz == 14.0 and world.trailer.axle_mode_mass_kg == 6.0
    assert applied[0]["bending_length_factor"] == pytest.approx(3.0 ** 0.25)
    assert world.left_runout.amplitudes_m() == pytest.approx([0.8e-3, 0.0])
    assert applied[2]["phase1_deg"] == pytest.approx(30.0)
    # Every repeat starts at its own wheel angle, with or without a run-out.
    cfg["wft"]["effects"] = []
    angles = {trailer_runs.measured_world(cfg, r)[0].left_start_angle_rad for r in (1, 2, 3)}
    assert len(angles) == 3
    for bad, message in (({"name": "tyre_enveloping", "bending_factor": 20.0}, "bending_factor must lie"),
                         ({"name": "axle_mode", "frequency_Hz": 14.0, "mass_kg": 30.0}, "axle_mode_mass_kg"),
                         ({"name": "axle_mode", "frequency_Hz": -1.0, "mass_kg": 5.0}, "0 < frequency_Hz"),
                         ({"name": "tyre_runout", "order1_mm": 7.0}, "order1_mm must lie"),
                         ({"name": "tyre_runout"}, "give order1_mm or order2_mm")):
        cfg["wft"]["effects"] = [bad]
        with pytest.raises(ValueError, match=message):
            trailer_runs.measured_world(cfg, 1)


def test_a_bad_run_out_in_an_extension_names_the_key():
    from roadtex.vehicle.extension import ModelExtension

    with pytest.raises(ValueError, match="wheel_runout: expected"):
        ModelExtension.from_dict({"wheel_runout": [[0.01, 0.0]]}, "macro.json: extension")
    with pytest.raises(ValueError, match="wheel_runout: expected"):
        ModelExtension.from_dict({"wheel_runout": [[0.001]]}, "macro.json: extension")
