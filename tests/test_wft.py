"""Wheel-force transducer: the virtual sensor model, the wft_csv reader and the manifest entry."""

import copy
import dataclasses
import math

import numpy as np
import pandas as pd
import pytest

from roadtex.campaign.manifest import load_campaign, write_manifest
from roadtex.campaign.wft import (
    WFT_CHANNELS,
    measured_series,
    read_wft_csv,
    wft_columns,
)
from roadtex.errors import InputError
from roadtex.site.instruments.wft import WftSensorSpec, record, write_wft_csv
from tests.test_campaign import VALID, make_campaign

WHEELS = ["left", "right"]
# The high-fidelity simulation's step (0.25 ms) and a finer one.
INPUT_RATES_HZ = [4000.0, 8000.0]
QUIET = WftSensorSpec(force_noise_N=0.0, moment_noise_N_m=0.0, force_offset_sd_N=0.0, moment_offset_sd_N_m=0.0)


def true_series(rate_Hz=8000.0, duration_s=2.0, wheels=WHEELS, value=0.0, speed_rad_s=20.0):
    t = np.arange(round(duration_s * rate_Hz) + 1) / rate_Hz
    df = pd.DataFrame({"time_s": t})
    for w in wheels:
        for c in WFT_CHANNELS:
            df[f"{w}_{c}"] = np.full_like(t, value)
        df[f"{w}_angle_rad"] = speed_rad_s * t
    return df


def sine_fit(t, y, f_Hz):
    """Amplitude and delay of y against sin(2 pi f t)."""
    w = 2 * np.pi * f_Hz
    a, b, _ = np.linalg.lstsq(np.column_stack([np.sin(w * t), np.cos(w * t), np.ones_like(t)]), y, rcond=None)[0]
    return math.hypot(a, b), math.atan2(-b, a) / w


def record_sine(f_Hz, rate_Hz, amplitude_N=1000.0):
    df = true_series(rate_Hz)
    df["left_fz_N"] = amplitude_N * np.sin(2 * np.pi * f_Hz * df["time_s"])
    out = record(df, WHEELS, QUIET, np.random.default_rng(0))
    # Past the filter's response to the sine's switch-on (its poles decay in a few ms).
    keep = out["time_s"].to_numpy() > 0.1
    return out["time_s"].to_numpy()[keep], out["left_fz_N"].to_numpy()[keep]


# --- the sensor model -------------------------------------------------------------------

@pytest.mark.parametrize("rate_Hz", INPUT_RATES_HZ)
def test_filter_passes_5_Hz_and_stops_1500_Hz(rate_Hz):
    amp, _ = sine_fit(*record_sine(5.0, rate_Hz), 5.0)
    assert abs(amp / 1000.0 - 1.0) < 0.005
    _, y = record_sine(1500.0, rate_Hz)
    # The 1.5 kHz tone aliases to 500 Hz at 2 kHz; whatever remains must be 40 dB down.
    peak_ratio = np.sqrt(2.0) * np.sqrt(np.mean(y ** 2)) / 1000.0
    assert 20 * np.log10(peak_ratio) < -40.0


@pytest.mark.parametrize("rate_Hz", INPUT_RATES_HZ)
def test_group_delay_matches_butterworth(rate_Hz):
    spec = WftSensorSpec()
    n, wc = spec.filter_order, 2 * np.pi * spec.anti_alias_cutoff_Hz
    # Zero-frequency delay of an order-n Butterworth: sum of Re(-pole) / wc^2 = 1 / (wc sin(pi / 2n)).
    poles = wc * np.exp(1j * np.pi * (2 * np.arange(1, n + 1) + n - 1) / (2 * n))
    analytic_s = float(np.sum(-poles.real) / wc ** 2)
    assert spec.group_delay_s == pytest.approx(analytic_s, rel=1e-12)
    t, y = record_sine(5.0, rate_Hz)
    _, delay_s = sine_fit(t, y, 5.0)
    assert delay_s == pytest.approx(analytic_s, rel=0.05)
    assert 0.5e-3 < delay_s < 2e-3  # about two samples at the defaults, not zero


def test_constant_input_has_no_start_transient():
    out = record(true_series(value=4000.0), WHEELS, QUIET, np.random.default_rng(0))
    np.testing.assert_allclose(out["left_fz_N"], 4000.0, rtol=1e-12)


def test_sampling_instants_are_exact():
    df = true_series(rate_Hz=4000.0, duration_s=1.0)
    df["time_s"] += 3.25
    out = record(df, WHEELS, WftSensorSpec(), np.random.default_rng(1))
    t = out["time_s"].to_numpy()
    assert len(t) == 2001 and t[0] == 3.25
    np.testing.assert_allclose(t, 3.25 + np.arange(2001) / 2000.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.diff(t), 5e-4, rtol=0, atol=1e-12)
    assert list(out.columns) == wft_columns(WHEELS)
    assert all(out[c].dtype == np.float64 for c in out.columns)


def test_noise_and_offset_statistics():
    spec = WftSensorSpec()
    offsets_f, offsets_m, rms_f, rms_m = [], [], [], []
    df = true_series(rate_Hz=4000.0, duration_s=0.5, value=100.0)
    forces = [f"{w}_{c}" for w in WHEELS for c in WFT_CHANNELS[:3]]
    moments = [f"{w}_{c}" for w in WHEELS for c in WFT_CHANNELS[3:]]
    for seed in range(200):
        out = record(df, WHEELS, spec, np.random.default_rng(seed)) - 100.0
        offsets_f += list(out[forces].mean())
        offsets_m += list(out[moments].mean())
        rms_f += list(out[forces].std())
        rms_m += list(out[moments].std())
    # 1200 offset draws per kind: their sd is known to about 2 %; the mean to sd / 35.
    assert np.std(offsets_f) == pytest.approx(spec.force_offset_sd_N, rel=0.08)
    assert np.std(offsets_m) == pytest.approx(spec.moment_offset_sd_N_m, rel=0.08)
    assert abs(np.mean(offsets_f)) < 4 * spec.force_offset_sd_N / np.sqrt(len(offsets_f))
    assert abs(np.mean(offsets_m)) < 4 * spec.moment_offset_sd_N_m / np.sqrt(len(offsets_m))
    assert np.mean(rms_f) == pytest.approx(spec.force_noise_N, rel=0.02)
    assert np.mean(rms_m) == pytest.approx(spec.moment_noise_N_m, rel=0.02)


def test_offset_is_constant_within_a_run():
    spec = dataclasses.replace(WftSensorSpec(), force_noise_N=0.0, moment_noise_N_m=0.0)
    out = record(true_series(duration_s=0.5), WHEELS, spec, np.random.default_rng(3))
    assert out["left_fx_N"].std() < 1e-9 and abs(out["left_fx_N"].iloc[0]) > 0


def test_same_seed_same_log():
    df = true_series(duration_s=0.5)
    a = record(df, WHEELS, WftSensorSpec(), np.random.default_rng(42))
    b = record(df, WHEELS, WftSensorSpec(), np.random.default_rng(42))
    c = record(df, WHEELS, WftSensorSpec(), np.random.default_rng(43))
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["left_fz_N"], c["left_fz_N"])


def test_angle_is_quantised_to_the_encoder():
    spec = WftSensorSpec()
    step = 2 * np.pi / 4096
    df = true_series(duration_s=1.0, speed_rad_s=31.3)
    # A logger may store the angle wrapped; the instrument reports it cumulative.
    df["right_angle_rad"] = np.angle(np.exp(1j * df["right_angle_rad"]))
    out = record(df, WHEELS, spec, np.random.default_rng(0))
    true = 31.3 * out["time_s"].to_numpy()
    for w in WHEELS:
        counts = out[f"{w}_angle_rad"].to_numpy() / step
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        err = true - out[f"{w}_angle_rad"].to_numpy()
        assert np.all(err >= -1e-9) and np.all(err < step + 1e-9)
    assert spec.encoder_step_rad == pytest.approx(step)


def test_record_refuses_a_coarse_or_uneven_input():
    with pytest.raises(ValueError, match="below 2 x"):
        record(true_series(rate_Hz=3000.0), WHEELS, WftSensorSpec(), np.random.default_rng(0))
    df = true_series()
    df.loc[10, "time_s"] += 1e-5
    with pytest.raises(ValueError, match="uniform"):
        record(df, WHEELS, WftSensorSpec(), np.random.default_rng(0))
    with pytest.raises(ValueError, match="right_mz_N_m"):
        record(true_series().drop(columns="right_mz_N_m"), WHEELS, WftSensorSpec(), np.random.default_rng(0))


def test_spec_from_config():
    assert WftSensorSpec.from_config({}) == WftSensorSpec()
    assert WftSensorSpec.from_config({"filter_order": 2.0, "sample_rate_Hz": 1000}).filter_order == 2
    with pytest.raises(ValueError, match="cutoff_hz"):
        WftSensorSpec.from_config({"cutoff_hz": 100})
    with pytest.raises(ValueError, match="Nyquist"):
        WftSensorSpec.from_config({"anti_alias_cutoff_Hz": 1000.0})
    for key, value in [("force_noise_N", -1.0), ("filter_order", 0), ("filter_order", 2.5),
                       ("encoder_counts_per_rev", 0), ("sample_rate_Hz", float("nan"))]:
        with pytest.raises(ValueError, match=key):
            WftSensorSpec.from_config({key: value})


# --- the file ---------------------------------------------------------------------------

def test_write_read_round_trip(tmp_path):
    df = true_series(duration_s=0.5, value=1234.5678)
    df["left_my_N_m"] = -87.654321 * np.cos(7 * df["time_s"])
    log = record(df, WHEELS, WftSensorSpec(), np.random.default_rng(5))
    log["temperature_C"] = 21.5
    path = write_wft_csv(log, tmp_path / "wft" / "run.csv")
    assert not [p for p in path.parent.iterdir() if p != path]  # no temporary file left
    back = read_wft_csv(path, WHEELS, 2000.0)
    assert list(back.columns) == list(log.columns)
    tolerance = {"time_s": 5e-7, "angle_rad": 5e-7}
    for c in log.columns:
        kind = "time_s" if c == "time_s" else c.split("_", 1)[-1]
        atol = tolerance.get(kind, 5e-4 if kind.startswith("f") else 5e-5 if kind.startswith("m") else 1e-9)
        np.testing.assert_allclose(back[c], log[c], rtol=0, atol=atol + 1e-12, err_msg=c)


def write_rows(path, rows, columns=None):
    columns = columns or wft_columns(["left"])
    path.write_text(",".join(columns) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def good_rows(n=300, rate_Hz=2000.0):
    return [[f"{k / rate_Hz:.6f}"] + ["1.0"] * 7 for k in range(n)]


def with_value(row, col, value):
    rows = good_rows()
    rows[row][col] = value
    return rows


def _cases():
    rows_back = good_rows()
    rows_back[50][0] = rows_back[49][0]
    rows_gap = good_rows()
    del rows_gap[100:103]
    return [
        ("missing", None, "file", "not found"),
        ("empty", "", "file", "empty"),
        ("ragged", "time_s,left_fx_N\n0,1\n0.0005,1,2,3\n", "file", "readable CSV"),
        ("no_column", (good_rows(), wft_columns(["left"])[:-1]), "left_angle_rad", "expected columns"),
        ("text", with_value(7, 3, "abc"), "left_fz_N", "data row 8"),
        ("nan", with_value(9, 5, "nan"), "left_my_N_m", "data row 10"),
        ("inf", with_value(4, 0, "inf"), "time_s", "data row 5"),
        ("blank", with_value(2, 7, ""), "left_angle_rad", "data row 3"),
        ("back", rows_back, "time_s", "data row 51"),
        ("rate", good_rows(rate_Hz=2500.0), "time_s", "2500 Hz"),
        ("gap", rows_gap, "time_s", "0.049500"),
        ("short", good_rows(n=10), "time_s", "10 samples"),
    ]


@pytest.mark.parametrize("name, content, field, words", _cases(), ids=[c[0] for c in _cases()])
def test_bad_log_names_file_and_field(tmp_path, name, content, field, words):
    path = tmp_path / f"{name}.csv"
    if isinstance(content, str):
        path.write_text(content)
    elif isinstance(content, tuple):
        write_rows(path, *content)
    elif content is not None:
        write_rows(path, content)
    with pytest.raises(InputError) as err:
        read_wft_csv(path, ["left"], 2000.0)
    assert err.value.field == field, str(err.value)
    assert str(path) in str(err.value) and field in str(err.value)
    assert words in str(err.value)


def test_rate_message_gives_both_rates(tmp_path):
    path = write_rows(tmp_path / "r.csv", good_rows(rate_Hz=1000.0))
    with pytest.raises(InputError, match=r"1000 Hz .*sample_rate_Hz 2000 Hz"):
        read_wft_csv(path, ["left"], 2000.0)
    assert len(read_wft_csv(path, ["left"], 1000.0)) == 300


def test_measured_series_distance(tmp_path):
    log = record(true_series(duration_s=0.5), WHEELS, WftSensorSpec(), np.random.default_rng(0))
    log["time_s"] += 10.0
    series = measured_series(log, {"speed_kmh": 36.0, "x_start_m": -2.0, "wheels": WHEELS})
    assert list(series.columns[:2]) == ["time_s", "distance_m"]
    assert list(series.columns[2:10]) == ["left_x_m"] + wft_columns(["left"])[1:]
    np.testing.assert_allclose(series["distance_m"], -2.0 + 10.0 * (log["time_s"] - 10.0), atol=1e-12)
    np.testing.assert_array_equal(series["left_x_m"], series["distance_m"])
    np.testing.assert_array_equal(series["right_x_m"], series["distance_m"])
    np.testing.assert_array_equal(series["right_fz_N"], log["right_fz_N"])


# --- the manifest -----------------------------------------------------------------------

WFT_MEASUREMENT = {
    "id": "wft_trailer_block_1", "instrument": "wheel_force_transducer", "section": "track",
    "file": "wft/trailer_block_1.csv", "format": "wft_csv",
    "units": {"force": "N", "moment": "N m", "angle": "rad", "time": "s"},
    "metadata": {"vehicle": "trailer", "speed_kmh": 10.0, "sample_rate_Hz": 2000.0, "wheels": ["left", "right"],
                 "wheel_on_section": "left", "x_start_m": -1.5, "repeat": 1},
}


def wft_manifest(**metadata):
    m = copy.deepcopy(VALID)
    wft = copy.deepcopy(WFT_MEASUREMENT)
    for key, value in metadata.items():
        if value is KeyError:
            del wft["metadata"][key]
        else:
            wft["metadata"][key] = value
    m["measurements"].append(wft)
    return m


def test_manifest_accepts_a_wft_measurement(tmp_path):
    root = make_campaign(tmp_path / "c")
    (root / "wft").mkdir()
    (root / "wft" / "trailer_block_1.csv").write_text("time_s\n")
    second = copy.deepcopy(WFT_MEASUREMENT)
    second.update(id="wft_a")
    m = wft_manifest()
    m["measurements"].append(second)
    write_manifest(m, root)
    c = load_campaign(root)
    assert [r.id for r in c.wheel_force_runs()] == ["wft_a", "wft_trailer_block_1"]
    assert [r.id for r in c.wheel_force_runs("track")] == ["wft_a", "wft_trailer_block_1"]
    assert c.wheel_force_runs("elsewhere") == []
    assert c.wheel_force_runs()[0].metadata["wheels"] == ["left", "right"]
    # A locked-wheel (skid) run says so; a free-rolling one may leave it out.
    m["measurements"][-1]["metadata"]["brake"] = "locked"
    write_manifest(m, root)
    assert [r.metadata.get("brake", "free") for r in load_campaign(root).wheel_force_runs()] == ["locked", "free"]


@pytest.mark.parametrize("metadata, field", [
    ({"speed_kmh": KeyError}, "measurements[1].metadata"),
    ({"speed_kmh": -10.0}, "measurements[1].metadata.speed_kmh"),
    ({"sample_rate_Hz": 0}, "measurements[1].metadata.sample_rate_Hz"),
    ({"vehicle": "bicycle"}, "measurements[1].metadata.vehicle"),
    ({"wheels": ["left", "left"]}, "measurements[1].metadata.wheels"),
    ({"wheels": ["Left"]}, "measurements[1].metadata.wheels[0]"),
    ({"repeat": 0}, "measurements[1].metadata.repeat"),
    ({"brake": "handbrake"}, "measurements[1].metadata.brake"),
])
def test_manifest_rejects_bad_wft_metadata(tmp_path, metadata, field):
    with pytest.raises(InputError) as err:
        write_manifest(wft_manifest(**metadata), tmp_path)
    assert err.value.field == field, str(err.value)
    assert str(tmp_path / "campaign.yaml") in str(err.value)


def test_manifest_rejects_wrong_format_and_missing_units(tmp_path):
    m = wft_manifest()
    m["measurements"][1]["format"] = "opencrg"
    with pytest.raises(InputError) as err:
        write_manifest(m, tmp_path)
    assert err.value.field == "measurements[1].format"
    m = wft_manifest()
    del m["measurements"][1]["units"]["moment"]
    with pytest.raises(InputError) as err:
        write_manifest(m, tmp_path)
    assert err.value.field == "measurements[1].units"


def test_manifest_rejects_wheel_on_section_not_in_wheels(tmp_path):
    root = make_campaign(tmp_path / "c", wft_manifest(wheel_on_section="middle"))
    with pytest.raises(InputError) as err:
        load_campaign(root, check_files=False)
    assert err.value.field == "measurements[wft_trailer_block_1].metadata.wheel_on_section"
    assert str(root / "campaign.yaml") in str(err.value) and "middle" in str(err.value)


def test_sensor_effects_act_on_the_log_only_as_configured():
    from types import SimpleNamespace

    from roadtex.site.instruments import trailer_runs as tr

    t = np.arange(0, 1, 1 / 2000.0)
    log = pd.DataFrame({"time_s": t, **{f"left_{c}": np.sin(2 * np.pi * 3 * t) * (i + 1)
                                         for i, c in enumerate(("fx_N", "fy_N", "fz_N", "mx_N_m", "my_N_m", "mz_N_m"))}})
    world = SimpleNamespace(log_processors=[], tyre=None)
    rng = np.random.default_rng(0)
    tr.EFFECTS["wft_lag"](world, {"lag_s": 0.004, "channels": ["fz_N"]}, rng)
    tr.EFFECTS["wft_crosstalk"](world, {"from": "fz_N", "to": "fx_N", "coefficient": 0.03}, rng)
    out = log
    for f in world.log_processors:
        out = f(out)
    k = 8  # 4 ms at 2 kHz
    np.testing.assert_allclose(out["left_fz_N"].to_numpy()[k:], log["left_fz_N"].to_numpy()[:-k], atol=1e-12)
    # the cross-talk leaks the logged (already delayed) Fz into Fx
    np.testing.assert_allclose(out["left_fx_N"], log["left_fx_N"] + 0.03 * out["left_fz_N"], atol=1e-12)
    np.testing.assert_array_equal(out["left_fy_N"], log["left_fy_N"])
    with pytest.raises(ValueError, match="wft_crosstalk"):
        tr.EFFECTS["wft_crosstalk"](world, {"from": "fz_N", "to": "fz_N", "coefficient": 0.03}, rng)
    with pytest.raises(ValueError, match="wft_lag"):
        tr.EFFECTS["wft_lag"](world, {"lag_s": -0.1}, rng)


def test_tyre_calibration_effect_scales_the_physical_tyre():
    from types import SimpleNamespace

    from roadtex.site.instruments import trailer_runs as tr
    from roadtex.vehicle.tyre import TyreParams

    world = SimpleNamespace(log_processors=[], tyre=TyreParams())
    rec = tr.EFFECTS["tyre_calibration"](world, {"stiffness_factor": 1.1}, np.random.default_rng(0))
    assert world.tyre.vertical_stiffness_N_per_m == pytest.approx(1.1 * TyreParams().vertical_stiffness_N_per_m)
    assert world.tyre.ring_damping_N_s_per_m == TyreParams().ring_damping_N_s_per_m
    assert rec["factors"]["vertical_stiffness_N_per_m"] == 1.1
    with pytest.raises(ValueError, match="tyre_calibration"):
        tr.EFFECTS["tyre_calibration"](world, {"damping_factor": 10}, np.random.default_rng(0))
