"""Tread-block drag tests: the virtual force table (measured world) and the processing of its logs."""

import dataclasses
import os
import stat
import time

import numpy as np
import pandas as pd
import pytest
import yaml

from roadtex.errors import InputError
from roadtex.friction import force_table as pf
from roadtex.friction.persson import persson_friction
from roadtex.site.instruments import force_table as ft
from roadtex.site.sections import JOINT, build_site
from roadtex.surface.psd import area_psd_radial
from tests.conftest import REPO

CFG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
# A coarser true surface than the default 0.02 mm keeps the module fast; the model is the same.
TEST_STEP_M = 0.1e-3
SEED = 7


@pytest.fixture(scope="module")
def site():
    return build_site(CFG["campaign"], CFG["seed"])


@pytest.fixture(scope="module")
def spec():
    return ft.DragTestSpec(true_step_m=TEST_STEP_M)


@pytest.fixture(scope="module")
def lines(site, spec):
    return ft.drag_lines(site, spec)


@pytest.fixture(scope="module")
def concrete(site, spec, lines):
    line = lines["concrete"]
    return ft.DragSurface.prepare(site[line.section], line, spec)


@pytest.fixture(scope="module")
def concrete_d1(concrete):
    return concrete.loaded(1e-3)


@pytest.fixture(scope="module")
def concrete_d3(concrete):
    return concrete.loaded(3e-3)


@pytest.fixture(scope="module")
def paving_d2(site, spec, lines):
    line = lines["paving"]
    return ft.DragSurface.prepare(site[line.section], line, spec).loaded(2e-3)


def _run(loaded, speed, seed=SEED, spec=None):
    model = loaded if spec is None else loaded.with_run_spec(spec)
    return ft.simulate_drag(model, speed, np.random.default_rng(seed))


# ---------------------------------------------------------------------------
# spec, runs, lines
# ---------------------------------------------------------------------------


def test_spec_from_config_nested_and_unknown_keys():
    spec = ft.DragTestSpec.from_config({
        "sample_rate_Hz": 500, "speeds_m_min": [1, 6, 12], "persson": {"n_q": 41},
        "rubber": {"E_glassy_Pa": 1e9, "E_rubbery_Pa": 4e6, "tau_min_s": 1e-9, "tau_max_s": 1.0, "n": 11},
    })
    assert spec.sample_rate_Hz == 500.0 and spec.speeds_m_min == (1.0, 6.0, 12.0)
    assert spec.persson.n_q == 41 and spec.rubber.E_inf_Pa == 4e6
    with pytest.raises(ValueError, match="sample_rate_hz"):
        ft.DragTestSpec.from_config({"sample_rate_hz": 500})
    with pytest.raises(ValueError, match="true_step_m"):
        ft.DragTestSpec(true_step_m=0.03e-3)  # does not divide 1 mm


def test_drag_runs_ids_and_files():
    runs = ft.drag_runs(ft.DragTestSpec())
    assert len(runs) == (3 + 2) * 12
    assert runs[0].file_name == "force_table/concrete_d1mm_v01mpm.csv"
    assert runs[-1].run_id == "paving_d3mm_v12mpm"
    assert [r.index for r in runs] == list(range(len(runs)))
    repeated = ft.drag_runs(ft.DragTestSpec(repeats=2, speeds_m_min=(1.5,), concrete_displacements_m=(1e-3,),
                                            paving_displacements_m=()))
    assert [r.run_id for r in repeated] == ["concrete_d1mm_v1p5mpm_r1", "concrete_d1mm_v1p5mpm_r2"]


def test_drag_lines_follow_the_scan_strips(lines, spec):
    c, p = lines["concrete"], lines["paving"]
    # Strip length minus the tread length: 250 - 32 mm and 200 - 32 mm.
    assert c.length_m == pytest.approx(0.218) and p.length_m == pytest.approx(0.168)
    for line in (c, p):
        assert line.x_start_m - 0.5 * spec.block_length_m == pytest.approx(line.strip.x0_m)
        assert line.y_m == pytest.approx(line.strip.y0_m + 0.5 * line.strip.width_m)


# ---------------------------------------------------------------------------
# the truth's building blocks
# ---------------------------------------------------------------------------


def test_batched_psd_matches_area_psd_radial():
    rng = np.random.default_rng(0)
    z = rng.standard_normal((64, 40)) * 1e-4
    valid = np.ones(z.shape, dtype=bool)
    valid[20:30, :] = False  # a joint across the footprint
    batched = ft._RadialPSD(64, 40, 0.1e-3, 0.1e-3)
    for mask in (np.ones(z.shape, dtype=bool), valid):
        q, C, _ = area_psd_radial(np.where(mask, z, np.nan), 0.1e-3, 0.1e-3, window="hann", spacing="log",
                                  detrend="mean", max_missing_fraction=0.5)
        np.testing.assert_allclose(batched.q_radpm, q, rtol=1e-12)
        np.testing.assert_allclose(batched(z, mask.astype(float)), C, rtol=1e-9)


def test_friction_table_reproduces_persson(concrete, concrete_d1, spec):
    for i in (0, 100, concrete_d1.x_station_m.size - 1):
        for lv in (-2.7, -1.2):  # between table nodes
            direct = persson_friction(concrete.q_radpm, concrete.C_m4[i], spec.rubber, 10.0 ** lv,
                                      concrete_d1.sigma0_Pa[i], params=spec.persson).mu
            assert concrete_d1.mu(concrete_d1.x_station_m[i], lv) == pytest.approx(direct, rel=1e-4)



def test_a_model_at_another_pressure_is_persson_s_at_that_pressure(concrete, concrete_d1, spec):
    high = concrete_d1.at_pressure(2.0)
    np.testing.assert_allclose(high.sigma0_Pa, 2.0 * concrete_d1.sigma0_Pa)
    np.testing.assert_array_equal(high.fz_N, concrete_d1.fz_N)  # the contact is the same
    i, lv = 50, -2.1
    direct = persson_friction(concrete.q_radpm, concrete.C_m4[i], spec.rubber, 10.0 ** lv,
                              2.0 * concrete_d1.sigma0_Pa[i], params=spec.persson).mu
    assert high.mu(concrete_d1.x_station_m[i], lv) == pytest.approx(direct, rel=1e-4)
    # Persson: the contact share P(q) ~ sigma0 cancels the loss term's 1 / sigma0 only while contact is partial;
    # where long wavelengths come into full contact mu falls with the pressure.
    assert high.mu(concrete_d1.x_station_m[i], lv) < concrete_d1.mu(concrete_d1.x_station_m[i], lv)
    with pytest.raises(ValueError, match="pressure factor"):
        concrete_d1.at_pressure(0.0)


def test_contact_on_flat_concrete_follows_the_imprint_law(concrete_d1, concrete_d3, spec):
    # A nearly level block: the crowned face's contact is A (1 - exp(-d / crown)).
    for loaded, d in ((concrete_d1, 1e-3), (concrete_d3, 3e-3)):
        expected = 1.0 - np.exp(-d / spec.face_crown_m)
        assert np.median(loaded.contact_fraction) == pytest.approx(expected, abs=0.03)
    assert np.all(concrete_d3.fz_N > 3.0 * concrete_d1.fz_N)


# ---------------------------------------------------------------------------
# simulated runs
# ---------------------------------------------------------------------------


def test_run_is_deterministic_by_seed(concrete_d1):
    a, b, c = _run(concrete_d1, 12, seed=5), _run(concrete_d1, 12, seed=5), _run(concrete_d1, 12, seed=6)
    pd.testing.assert_frame_equal(a.log, b.log)
    pd.testing.assert_frame_equal(a.truth, b.truth)
    assert a.T_after_C == b.T_after_C
    assert not np.allclose(a.log["fx_N"], c.log["fx_N"])
    assert list(a.log.columns) == list(pf.LOG_COLUMNS)


@pytest.mark.parametrize("speed", [1, 12])
def test_noise_free_mu_equals_truth_in_steady_sliding(concrete_d1, spec, speed):
    run = _run(concrete_d1, speed, spec=spec.noise_free())
    window = pf.sliding_window(run.log)
    mu = pf.experimental_mu(run.log)[window.mask_slice]
    truth = run.truth["mu_true"].to_numpy()[window.mask_slice]
    np.testing.assert_allclose(mu, truth, rtol=0.01)
    grid = concrete_d1.x_station_m
    binned = pf.mu_on_positions(run.log, grid, window=window)
    expected = pf.mu_on_positions(run.log, grid, mu=run.truth["mu_true"].to_numpy(), window=window)
    ok = np.isfinite(expected)
    assert ok.sum() > 0.5 * grid.size
    np.testing.assert_allclose(binned[ok], expected[ok], rtol=0.01)


def test_static_peak_comes_before_steady_sliding(concrete_d1, lines):
    run = _run(concrete_d1, 2)
    log = run.log
    mu = pf.experimental_mu(log)
    window = pf.sliding_window(log)
    steady_mean = np.nanmean(mu[window.mask_slice])
    # Before the CNC moves the block only presses: mu near zero.
    assert np.nanmax(np.abs(mu[log["time_s"] < 0.9 * ft.DragTestSpec().pre_roll_s])) < 0.05
    first = (log["x_m"] - lines["concrete"].x_start_m <= 0.1 * lines["concrete"].length_m).to_numpy()
    assert np.nanmax(mu[first]) > steady_mean
    assert window.peak_index < window.release_index <= window.start < window.stop
    # The block sticks through the pre-roll and breaks away early in the drag, at a local
    # maximum of mu above the steady level (the static friction).
    stuck = run.truth["stuck"].to_numpy()
    assert stuck[: int(0.9 * ft.DragTestSpec().pre_roll_s * 1000)].all()
    first_slip = int(np.argmax(~stuck))
    assert first[first_slip]
    around = slice(max(0, first_slip - 20), first_slip + 20)
    assert np.nanmax(mu[around]) > steady_mean
    assert first_slip < window.start


def test_stick_slip_shrinks_with_displacement(concrete_d1, concrete_d3):
    std = {}
    for d, loaded in ((1, concrete_d1), (3, concrete_d3)):
        run = _run(loaded, 3)
        window = pf.sliding_window(run.log)
        std[d] = np.nanstd(pf.experimental_mu(run.log)[window.mask_slice])
    print(f"\nstd of mu at 3 m/min: 1 mm {std[1]:.4f}, 3 mm {std[3]:.4f}")
    assert std[1] > 1.5 * std[3]


def test_flash_heating_lowers_mu_more_on_a_fast_run(concrete_d1, spec):
    quiet = spec.noise_free()
    ratio, rise = {}, {}
    for speed in (1, 12):
        hot = _run(concrete_d1, speed, spec=quiet)
        cold = _run(concrete_d1, speed, spec=dataclasses.replace(quiet, flash_heating=False))
        window = pf.sliding_window(hot.log)
        r = pf.experimental_mu(hot.log)[window.mask_slice] / pf.experimental_mu(cold.log)[window.mask_slice]
        tail = r[-max(1, r.size // 5):]
        ratio[speed] = float(np.mean(tail))
        rise[speed] = hot.T_after_C - hot.T_before_C
        assert cold.T_after_C == cold.T_before_C == spec.ambient_C
        # Heating accumulates along the run: mu ends lower than it started (relative to isothermal).
        assert np.mean(tail) < np.mean(r[:max(1, r.size // 5)])
    print(f"\nmu heated / isothermal at the end: 1 m/min {ratio[1]:.4f}, 12 m/min {ratio[12]:.4f}; "
          f"tread dT at the camera {rise[1]:.2f} K, {rise[12]:.2f} K")
    assert ratio[12] < ratio[1] < 1.0
    assert rise[12] > rise[1] > 0


def test_cold_rubber_warms_up_over_the_sliding_distance(concrete, concrete_d1, spec):
    """Effect rubber_warmup: the tread starts deficit_K cold, the deficit decays as exp(-s / L)."""
    quiet = dataclasses.replace(spec.noise_free(), flash_heating=False)
    cold_spec = dataclasses.replace(quiet, warmup_deficit_K=10.0, warmup_length_m=0.02)
    cold_load = dataclasses.replace(concrete, spec=cold_spec).loaded(1e-3)
    warm, cold = _run(concrete_d1, 6, spec=quiet), _run(cold_load, 6)
    assert cold.T_before_C == pytest.approx(spec.ambient_C - 10.0)
    assert warm.T_before_C == pytest.approx(spec.ambient_C)
    # Without flash heating the contact temperature is exactly ambient less the decaying deficit.
    s = cold.truth["x_m"].to_numpy() - concrete.line.x_start_m
    np.testing.assert_allclose(cold.truth["temperature_C"], spec.ambient_C - 10.0 * np.exp(-np.clip(s, 0, None) / 0.02),
                               atol=1e-9)
    assert cold.T_after_C == pytest.approx(spec.ambient_C - 10.0 * np.exp(-concrete.line.length_m / 0.02))
    # mu is the warm rubber's at the same position and reduced speed: check it through the table.
    lv = np.log10(6 / 60) + spec.log10_aT(cold.truth["temperature_C"].to_numpy())
    tr = cold.truth
    x_blk = np.maximum(concrete.line.x_start_m, tr["x_m"] - tr["mu_true"] * tr["fz_true_N"] / cold_load.stiffness_N_m)
    np.testing.assert_allclose(tr["mu_true"], cold_load.mu(x_blk, lv), rtol=1e-4)
    first = s < 0.01
    assert not np.allclose(cold.truth["mu_true"][first], warm.truth["mu_true"][first], rtol=1e-3)
    late = s > 10 * 0.02
    np.testing.assert_allclose(cold.truth["mu_true"][late], warm.truth["mu_true"][late], rtol=1e-3)


def test_adhesion_adds_a_grosch_term_over_the_reduced_speed(concrete_d1, spec):
    quiet = dataclasses.replace(spec.noise_free(), flash_heating=False)
    sticky = dataclasses.replace(quiet, adhesion_mu=0.4, adhesion_log10_peak_m_s=-3.0, adhesion_width_decades=1.5)
    for speed in (1, 12):
        plain, adh = _run(concrete_d1, speed, spec=quiet), _run(concrete_d1, speed, spec=sticky)
        lv = np.log10(speed / 60) + spec.log10_aT(spec.ambient_C)
        expected = 0.4 * np.exp(-0.5 * ((lv + 3.0) / 1.5) ** 2)
        tr = adh.truth
        # The block lags the CNC by mu fz / k: the hysteresis part is the table's at that position.
        x_blk = np.maximum(concrete_d1.line.x_start_m,
                           tr["x_m"] - tr["mu_true"] * tr["fz_true_N"] / concrete_d1.stiffness_N_m)
        np.testing.assert_allclose(tr["mu_true"] - concrete_d1.mu(x_blk, lv), expected, rtol=1e-3)
        assert np.mean(tr["mu_true"] - plain.truth["mu_true"]) == pytest.approx(expected, rel=0.05)
    # Higher feeds leave the adhesion peak (1 mm/s) further behind.
    assert sticky.adhesion(np.log10(12 / 60)) < sticky.adhesion(np.log10(1 / 60))


def test_paving_joint_takes_contact_and_load(site, lines, paving_d2, spec):
    line = lines["paving"]
    x = line.x_station_m
    labels = site[line.section].labels(x, np.full(x.size, line.y_m))
    joint_x = x[labels == JOINT]
    assert joint_x.size > 5
    x_joint = 0.5 * (joint_x[0] + joint_x[-1])
    run = _run(paving_d2, 12, spec=spec.noise_free())
    t = run.truth
    near = np.abs(t["slider_x_m"] - x_joint) < 3e-3
    far = np.abs(t["slider_x_m"] - x_joint) > 0.5 * spec.block_length_m + 0.5 * np.ptp(joint_x)
    assert near.sum() > 10 and far.sum() > 100
    assert t["contact_fraction"][near].mean() < 0.5 * t["contact_fraction"][far].median()
    fz = run.log["fz_N"].to_numpy()
    assert fz[near.to_numpy()].mean() < 0.5 * np.median(fz[far.to_numpy()])


def test_one_run_time(concrete_d1):
    start = time.perf_counter()
    _run(concrete_d1, 1)
    slow = time.perf_counter() - start
    start = time.perf_counter()
    _run(concrete_d1, 12)
    fast = time.perf_counter() - start
    print(f"\none drag run (surface prepared): 1 m/min {slow:.2f} s, 12 m/min {fast:.2f} s")


# ---------------------------------------------------------------------------
# files
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def fast_run(concrete_d1):
    return _run(concrete_d1, 12)


@pytest.fixture
def log_file(tmp_path, fast_run):
    return ft.write_force_log(fast_run.log, tmp_path / "force_table" / "concrete_d1mm_v12mpm.csv")


def test_write_read_round_trip(tmp_path, fast_run, monkeypatch):
    old = os.umask(0o022)
    try:
        path = ft.write_force_log(fast_run.log, tmp_path / "log.csv")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["log.csv"]  # no temporary file left
    assert path.read_text().splitlines()[0] == ",".join(pf.LOG_COLUMNS)
    df = pf.read_force_log(path, sample_rate_Hz=1000.0)
    assert df.attrs["sample_rate_Hz"] == pytest.approx(1000.0)
    for column, tol in (("time_s", 5e-7), ("x_m", 5e-8), ("fx_N", 5e-5), ("mz_N_m", 5e-6)):
        np.testing.assert_allclose(df[column], fast_run.log[column], atol=tol)
    truth = ft.write_drag_truth(fast_run.truth, tmp_path / "truth.csv")
    back = pd.read_csv(truth)
    assert list(back.columns) == list(ft.TRUTH_COLUMNS)
    np.testing.assert_allclose(back["mu_true"], fast_run.truth["mu_true"], rtol=1e-6)


def _rewrite(path, edit):
    lines = path.read_text().splitlines()
    lines = edit(lines)
    path.write_text("\n".join(lines) + "\n")
    return path


def _replace_cell(row, column, value):
    def edit(lines):
        header = lines[0].split(",")
        cells = lines[row + 1].split(",")
        cells[header.index(column)] = value
        lines[row + 1] = ",".join(cells)
        return lines
    return edit


def _drop_column(column):
    def edit(lines):
        j = lines[0].split(",").index(column)
        return [",".join(c for k, c in enumerate(line.split(",")) if k != j) for line in lines]
    return edit


def _swap_times(row):
    def edit(lines):
        a, b = lines[row + 1].split(","), lines[row + 2].split(",")
        a[0], b[0] = b[0], a[0]
        lines[row + 1], lines[row + 2] = ",".join(a), ",".join(b)
        return lines
    return edit


@pytest.mark.parametrize("edit, field, fragment", [
    (_drop_column("fz_N"), "fz_N", "column missing"),
    (lambda lines: _drop_column("mx_N_m")(_drop_column("fy_N")(lines)), "fy_N", "column missing"),
    (_replace_cell(40, "fx_N", "abc"), "fx_N", "data row 41 (line 42)"),
    (_replace_cell(7, "my_N_m", "inf"), "my_N_m", "data row 8"),
    (_replace_cell(3, "x_m", ""), "x_m", "data row 4"),
    (_swap_times(100), "time_s", "data row 102"),
    (lambda lines: lines[:301] + lines[304:], "time_s", "after t = 0.299000 s"),
    (lambda lines: lines[:21], "rows", "20 samples"),
    (lambda lines: [], "file", "empty"),
])
def test_reader_errors_name_file_and_field(log_file, edit, field, fragment):
    _rewrite(log_file, edit)
    with pytest.raises(InputError) as err:
        pf.read_force_log(log_file)
    assert err.value.path == log_file and err.value.field == field
    assert str(log_file) in str(err.value) and fragment in str(err.value)


def test_reader_rate_mismatch_and_missing_file(log_file, tmp_path):
    with pytest.raises(InputError) as err:
        pf.read_force_log(log_file, sample_rate_Hz=500.0)
    assert err.value.field == "time_s" and "500 Hz" in str(err.value) and str(log_file) in str(err.value)
    missing = tmp_path / "nope.csv"
    with pytest.raises(InputError) as err:
        pf.read_force_log(missing)
    assert err.value.path == missing and err.value.field == "file"


# ---------------------------------------------------------------------------
# processing
# ---------------------------------------------------------------------------


def test_experimental_mu_and_position_bins():
    x = np.arange(0, 0.01, 1e-4)
    df = pd.DataFrame({"x_m": x, "fx_N": 30.0 + 1e3 * x, "fz_N": np.where(x < 2e-3, 5.0, 100.0)})
    mu = pf.experimental_mu(df, min_fz_N=10.0)
    assert np.all(np.isnan(mu[x < 2e-3])) and np.allclose(mu[x >= 2e-3], (30.0 + 1e3 * x[x >= 2e-3]) / 100.0)
    grid = np.array([0.5e-3, 3.5e-3, 20e-3])
    binned = pf.mu_on_positions(df, grid, min_fz_N=10.0)
    in_bin = (x >= 3e-3 - 1e-12) & (x < 4e-3 - 1e-12)
    assert np.isnan(binned[0]) and np.isnan(binned[2])
    assert binned[1] == pytest.approx(mu[in_bin].mean())


def test_trend_line_is_the_mean_over_speeds(concrete_d1, fast_run):
    grid = concrete_d1.x_station_m
    curves = [pf.mu_on_positions(fast_run.log, grid), pf.mu_on_positions(_run(concrete_d1, 6).log, grid)]
    trend = pf.trend_line(curves)
    both = np.isfinite(curves[0]) & np.isfinite(curves[1])
    np.testing.assert_allclose(trend[both], 0.5 * (curves[0][both] + curves[1][both]))
    synthetic = [np.array([1.0, np.nan, 3.0, np.nan]), np.array([3.0, 2.0, np.nan, np.nan])]
    np.testing.assert_array_equal(pf.trend_line(synthetic), [2.0, 2.0, 3.0, np.nan])
    with pytest.raises(ValueError):
        pf.trend_line([np.ones(3), np.ones(4)])


# ---------------------------------------------------------------------------
# centre of pressure from the table's moments
# ---------------------------------------------------------------------------


def test_centre_of_pressure_inverts_the_moments_of_a_known_load():
    rng = np.random.default_rng(3)
    n = 400
    x_cp, y_cp = 0.12 + 0.01 * rng.standard_normal(n), -0.004 + 0.002 * rng.standard_normal(n)
    fx, fy, fz = 40 + rng.standard_normal(n), 3 + rng.standard_normal(n), 150 + 5 * rng.standard_normal(n)
    origin = pf.TableOrigin(0.125, 0.001, 0.06, yaw_deg=2.0)
    rx, ry, rz = x_cp - origin.x_m, y_cp - origin.y_m, origin.depth_m
    fz_up = -fz  # on the table, z up
    mx, my = ry * fz_up - rz * fy, rz * fx - rx * fz_up
    c, s = np.cos(np.radians(2.0)), np.sin(np.radians(2.0))
    df = pd.DataFrame({"fx_N": c * fx + s * fy, "fy_N": -s * fx + c * fy, "fz_N": fz,
                       "mx_N_m": c * mx + s * my, "my_N_m": -s * mx + c * my})
    got_x, got_y = pf.centre_of_pressure(df, origin)
    np.testing.assert_allclose(got_x, x_cp, atol=1e-12)
    np.testing.assert_allclose(got_y, y_cp, atol=1e-12)
    df.loc[5, "fz_N"] = 2.0  # an unloaded sample has no centre of pressure
    assert np.isnan(pf.centre_of_pressure(df, origin)[0][5])
    with pytest.raises(ValueError, match="mx_N_m"):
        pf.centre_of_pressure(df.drop(columns="mx_N_m"), origin)


@pytest.mark.parametrize("md, fragment", [
    ({"x_m": 0.1, "y_m": 0.0}, "depth_mm"),
    ({"x_m": 0.1, "y_m": 0.0, "depth_mm": -5}, "depth"),
    ({"x_m": "a", "y_m": 0.0, "depth_mm": 60}, "x_m"),
])
def test_a_bad_table_origin_names_the_field(md, fragment, tmp_path):
    with pytest.raises(InputError, match="table_origin") as err:
        pf.TableOrigin.from_metadata(md, tmp_path / "campaign.yaml")
    assert "campaign.yaml" in str(err.value) and fragment in str(err.value)
    with pytest.raises(ValueError, match="misalignment"):
        pf.TableOrigin(0.0, 0.0, 0.06, yaw_deg=60.0)


def test_the_virtual_table_s_moments_give_the_contact_s_centre_of_pressure(concrete, lines, spec):
    """An aligned and a tilted block: the centre of pressure the processing takes from the log (the
    table's yaw not declared) is the contact's within the load cells' zero offsets (0.5 N on Fx is
    0.2 mm at 1 mm's 150 N through the table's 60 mm depth), and the run summary's offset from the
    CNC's block centre is the tilt's shift plus the block's shear under the friction."""
    from roadtex.friction.experiment import DragLog, run_summary

    line = lines["concrete"]
    origin = pf.TableOrigin(0.5 * (line.x_start_m + line.x_end_m), line.y_m, spec.table_depth_m, 0.0)
    offsets = {}
    for e in (0.0, 2e-3):
        surf = concrete if e == 0 else dataclasses.replace(concrete, spec=dataclasses.replace(spec, edge_drop_m=e))
        loaded = surf.loaded(1e-3) if e else concrete.loaded(1e-3)
        res = _run(loaded, 6.0)
        x_cp, _ = pf.centre_of_pressure(res.log, origin)
        truth = res.truth["slider_x_m"].to_numpy()
        true_cp = truth + loaded.at_stations(loaded.cp_u_m, truth)
        w = pf.sliding_window(res.log)
        err = (x_cp - true_cp)[w.mask_slice]
        assert abs(np.nanmedian(err)) < 0.4e-3, e
        summary = run_summary([DragLog("r", res.log, "concrete", 1.0, 6.0, 1, origin)])
        offsets[e] = float(summary["cop_offset_mm"].iloc[0])
        assert np.isfinite(summary["cop_offset_std_mm"].iloc[0])
    shear_lag_mm = offsets[0.0]
    assert -1.5 < shear_lag_mm < 0.0  # the face lags the CNC by the block's shear
    # the tilt's shift, as the face's Winkler pressure centre has it
    from roadtex.friction.tilted_face import TiltedFace

    d = np.array([1e-3, 2e-3, 3e-3])
    face = TiltedFace(d, -np.expm1(-d / spec.face_crown_m))
    expected_mm = face.pressure_centre(1e-3, 2e-3) * 0.5 * spec.block_length_m * 1e3
    assert offsets[2e-3] - shear_lag_mm == pytest.approx(expected_mm, rel=0.15)
    without = run_summary([DragLog("r", res.log, "concrete", 1.0, 6.0, 1)])
    assert np.isnan(without["cop_offset_mm"].iloc[0])
