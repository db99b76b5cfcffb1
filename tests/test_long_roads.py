"""Long roads: the block-wise lane computations give what the whole-grid ones give, the tiled
radial PSD keeps Persson's normalisation, and the road figure draws a long grid from block
means. (Memory and time against road length: bench/long_road_bench.py.)"""

import json

import numpy as np
import pandas as pd
import pytest

from roadtex.report.road_figure import block_mean_map, plot_road
from roadtex.surface import chunks, iri
from roadtex.surface.grid import RoadGrid
from roadtex.surface.iso8608 import synthesize_field_2d
from roadtex.surface.metrics import detrended_rms, road_metrics
from roadtex.surface.psd import area_psd_radial, profile_psd

TWO_PI = 2.0 * np.pi


def _field(seed, shape, d, band=(2.0, 40.0)):
    return synthesize_field_2d(1e-6, shape, d, d, np.random.default_rng(seed), band_cpm=band)


@pytest.fixture
def tiny_blocks(monkeypatch):
    """Blocks of 2000 cells, so a test grid splits into many."""
    monkeypatch.setattr(chunks, "CHUNK_CELLS", 2000)


def test_column_blocks_cover_every_column_once_within_the_budget():
    blocks = chunks.column_blocks(300, 23, max_cells=1000)
    cols = np.concatenate([np.arange(23)[b] for b in blocks])
    assert np.array_equal(cols, np.arange(23))
    assert all((b.stop - b.start) * 300 <= 1000 for b in blocks)
    # a column longer than the budget still forms a block
    assert chunks.column_blocks(5000, 3, max_cells=1000) == [slice(0, 1), slice(1, 2), slice(2, 3)]
    with pytest.raises(ValueError, match="max_cells"):
        chunks.column_blocks(10, 10, max_cells=0)


def test_iri_lanes_in_blocks_equal_the_whole_grid(tiny_blocks):
    z = _field(1, (1500, 9), 0.01, band=(0.05, 20.0))
    z[700:703, 2] = np.nan  # bridged
    z[100:200, 5] = np.nan  # too long: NaN lane
    whole = iri.iri_lanes(z, 0.01)  # 1500 rows: one lane per block with the tiny budget
    chunks.CHUNK_CELLS = 10**9
    reference = iri.iri_lanes(z, 0.01)
    assert np.isnan(whole[5]) and np.isnan(reference[5])
    np.testing.assert_allclose(whole, reference, rtol=1e-13)


def test_profile_psd_in_blocks_equals_the_whole_grid(tiny_blocks):
    z = _field(2, (800, 12), 0.005)
    z[300:302, 4] = np.nan
    n, g, info = profile_psd(z, 0.005, segment_length=1.0)
    chunks.CHUNK_CELLS = 10**9
    n_ref, g_ref, info_ref = profile_psd(z, 0.005, segment_length=1.0)
    np.testing.assert_array_equal(n, n_ref)
    np.testing.assert_allclose(g, g_ref, rtol=1e-12)
    for key in ("segments_used", "lanes_used", "samples_filled", "segments_rejected"):
        assert info[key] == info_ref[key]
    for key in ("segment_variance_m2", "windowed_variance_m2"):
        assert info[key] == pytest.approx(info_ref[key], rel=1e-12)


def test_detrended_rms_in_blocks_matches_a_least_squares_plane(tiny_blocks):
    rng = np.random.default_rng(3)
    nx, ny, dx, dy = 400, 7, 0.002, 0.003
    ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    noise = rng.normal(0.0, 1e-4, (nx, ny))
    z = 0.5 + 0.02 * ix * dx - 0.01 * iy * dy + noise
    z[50:60, 3] = np.nan
    ok = np.isfinite(z)
    a = np.column_stack([np.ones(ok.sum()), ix[ok] * dx, iy[ok] * dy])
    coef = np.linalg.lstsq(a, z[ok], rcond=None)[0]
    expected = np.sqrt(np.mean((z[ok] - a @ coef) ** 2))
    assert detrended_rms(z, dx, dy) == pytest.approx(expected, rel=1e-9)
    # one lane: no lateral slope to fit, still the rms about the along-track line
    lane = z[:, :1].copy()
    lane[50:60] = 0.5 + 0.02 * np.arange(50, 60)[:, None] * dx
    ref = lane[:, 0] - np.polyval(np.polyfit(np.arange(nx) * dx, lane[:, 0], 1), np.arange(nx) * dx)
    assert detrended_rms(lane, dx, dy) == pytest.approx(np.sqrt(np.mean(ref**2)), rel=1e-9)


def test_one_tile_is_the_whole_map():
    z = _field(4, (256, 128), 0.01)
    q, c, info = area_psd_radial(z, 0.01, spacing="log", nbins=30)
    qt, ct, info_t = area_psd_radial(z, 0.01, spacing="log", nbins=30, tile_length=2.56)
    assert info_t["tiles"] == 1 and info_t["tile_nx"] == 256
    np.testing.assert_array_equal(q, qt)
    np.testing.assert_array_equal(c, ct)


@pytest.mark.parametrize("window", [None, "hann"])
def test_tiled_radial_psd_keeps_parseval_and_the_level(window):
    d = 0.01
    z = _field(5, (2000, 100), d, band=(4.0, 40.0))
    q, c, info = area_psd_radial(z, d, window=window, spacing="linear", tile_length=3.0)
    assert info["tiles"] == 7 and info["tile_nx"] == 301  # 19.99 m in tiles of 3 m
    # Parseval per tile: the pixel sum is each tile's window-corrected variance
    assert info["pixel_sum_m2"] == pytest.approx(info["h_rms2_m2"], rel=0.06 if window else 1e-9)
    assert TWO_PI * np.trapezoid(q * c, q) == pytest.approx(info["h_rms2_m2"], rel=0.08)
    # same level as one transform of the whole map where both resolve the spectrum
    qw, cw, _ = area_psd_radial(z, d, window=window, spacing="log", nbins=25)
    qt, ct, _ = area_psd_radial(z, d, window=window, spacing="log", nbins=25, tile_length=3.0)
    band_w = (qw > 40) & (qw < 200)
    band_t = (qt > 40) & (qt < 200)
    ratio = np.interp(np.log(qw[band_w]), np.log(qt[band_t]), ct[band_t]) / cw[band_w]
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.1)


def test_tiled_radial_psd_rejects_bad_tiles():
    z = _field(6, (600, 40), 0.01)
    z[0:60] = np.nan  # 10 % of the map, all of it in the first tile
    with pytest.raises(ValueError, match="tile at rows 0..100"):
        area_psd_radial(z, 0.01, tile_length=1.0, max_missing_fraction=0.2)
    with pytest.raises(ValueError, match="tile_length must be positive"):
        area_psd_radial(_field(6, (600, 40), 0.01), 0.01, tile_length=-1.0)
    with pytest.raises(ValueError, match="too short"):
        area_psd_radial(_field(6, (600, 40), 0.01), 0.01, tile_length=0.03)


def test_road_metrics_report_the_tiles():
    d = 0.005
    grid = RoadGrid(_field(7, (1400, 60), d), d, d, meta={"section": "long", "source": "test"})
    cfg = {"segment_length_m": 1.0, "window": "hann", "iso_band_cpm": [0.011, 2.83], "radial_bins": 30}
    _, psd2d, m = road_metrics(grid, {**cfg, "radial_tile_length_m": 2.0}, {"speed_kmh": 80.0, "max_gap_mm": 20})
    assert m["psd2d_tiles"] == 4 and m["psd2d_tile_length_m"] == pytest.approx(2.0)
    _, _, m_whole = road_metrics(grid, {**cfg, "radial_tile_length_m": None}, {"speed_kmh": 80.0, "max_gap_mm": 20})
    assert m_whole["psd2d_tiles"] == 1 and m_whole["psd2d_tile_length_m"] == pytest.approx(grid.length)
    # a road exactly two tiles long is cut into two (lengths are spans of nodes)
    exact = RoadGrid(_field(7, (801, 60), d), d, d, meta={"section": "long", "source": "test"})
    _, _, m2 = road_metrics(exact, {**cfg, "radial_tile_length_m": 2.0}, {"speed_kmh": 80.0, "max_gap_mm": 20})
    assert m2["psd2d_tiles"] == 2
    _, _, m1 = road_metrics(exact, {**cfg, "radial_tile_length_m": 4.0}, {"speed_kmh": 80.0, "max_gap_mm": 20})
    assert m1["psd2d_tiles"] == 1
    assert len(psd2d) > 10


def test_block_mean_map_is_the_mean_of_each_block():
    z = np.arange(7 * 5, dtype=float).reshape(7, 5)
    z[0, 0] = np.nan
    out, kx, ky = block_mean_map(z, max_cells=(3, 2))
    assert (kx, ky) == (3, 3)
    assert out.shape == (2, 1)
    assert out[0, 0] == pytest.approx(np.nanmean(z[0:3, 0:3]))
    assert out[1, 0] == pytest.approx(np.mean(z[3:6, 0:3]))
    small, kx, ky = block_mean_map(z, max_cells=(10, 10))
    assert (kx, ky) == (1, 1) and np.array_equal(small, z, equal_nan=True)
    holes = np.full((6, 4), np.nan)
    assert np.isnan(block_mean_map(holes, max_cells=(2, 2))[0]).all()


def test_plot_road_draws_a_long_grid_from_block_means(tmp_path, tiny_blocks):
    d = 0.01
    grid = RoadGrid(_field(8, (6000, 50), d), d, d, meta={"section": "long", "source": "test"})
    psd = pd.DataFrame({"n_cpm": np.geomspace(0.1, 40, 50), "gd_m3": 1e-6 * np.geomspace(0.1, 40, 50) ** -2})
    metrics = {"section": "long", "dx_mm": 10.0, "subsample_method": "none", "missing_fraction": 0.0,
               "gd0_m3": None, "iso_band_cpm": [None, None], "iso_class": None}
    out = tmp_path / "long.png"
    drawn = plot_road(grid, psd, json.loads(json.dumps(metrics)), out)
    assert drawn == {"map_block_cells": (3, 1), "map_stretched": True}
    from PIL import Image

    with Image.open(out) as im:
        assert im.size[0] >= 1000 and im.size[1] >= 700


@pytest.mark.parametrize("shape, block", [((1001, 7), 12), ((1000, 7), 10), ((5, 3), 12), ((37,), 4)])
def test_block_maxima_slab_by_slab_are_the_whole_grid_s(tiny_blocks, shape, block):
    from roadtex.vehicle.road_surface import _block_max_axis0

    z = np.random.default_rng(9).normal(size=shape)
    n = shape[0]
    nb = max(1, -(-(n - 1) // block))
    expected = np.array([z[b * block: min(n, (b + 1) * block + 1)].max(axis=0) for b in range(nb)])
    np.testing.assert_array_equal(_block_max_axis0(z, block), expected)


def _box_average_whole(z, step, length):
    """The box average on the whole array at once (the definition)."""
    half = 0.5 * length / step
    n = z.shape[0]
    pad = int(np.ceil(half)) + 2
    zp = np.concatenate([np.repeat(z[:1], pad, axis=0), z, np.repeat(z[-1:], pad, axis=0)], axis=0)
    cum = np.zeros_like(zp)
    cum[1:] = np.cumsum(0.5 * (zp[:-1] + zp[1:]), axis=0)

    def integral(off):
        k = int(np.floor(off))
        t = off - k
        idx = pad + np.arange(n) + k
        return cum[idx] + zp[idx] * t + 0.5 * (zp[idx + 1] - zp[idx]) * t * t

    return (integral(half) - integral(-half)) / (2.0 * half)


@pytest.mark.parametrize("shape", [(300, 17), (40, 3), (25,)])
def test_box_averages_in_blocks_are_the_whole_array_s(tiny_blocks, shape):
    from roadtex.vehicle.road_surface import RoadSurface, _box_average_axis0

    z = np.random.default_rng(11).normal(size=shape)
    np.testing.assert_array_equal(_box_average_axis0(z, 0.002, 0.0132), _box_average_whole(z, 0.002, 0.0132))
    if len(shape) == 2:
        # the road's box average: along x, then in place along y
        road = RoadSurface(RoadGrid(z, 0.002, 0.003))
        expected = _box_average_whole(_box_average_whole(z, 0.002, 0.02).T, 0.003, 0.015).T
        np.testing.assert_array_equal(road.box_averaged(0.02, 0.015)._z, expected)


def test_iri_gap_bridging_all_runs_at_once_is_np_interp_run_by_run():
    from roadtex.surface.iri import _fill_short_gaps

    rng = np.random.default_rng(12)
    col = np.cumsum(rng.normal(size=5000))
    col[rng.random(col.size) < 0.05] = np.nan  # scattered dropouts
    col[1000:1030] = np.nan  # a long run stays
    col[:3] = np.nan  # runs at the ends stay
    col[-2:] = np.nan
    bad = np.isnan(col)
    good = np.flatnonzero(~bad)
    expected = col.copy()
    edges = np.diff(np.concatenate([[0], bad.astype(np.int8), [0]]))
    for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
        if start > 0 and stop < col.size and stop - start <= 5:
            expected[start:stop] = np.interp(np.arange(start, stop), good, col[good])
    got = _fill_short_gaps(col, 5)
    np.testing.assert_array_equal(got, expected)
    assert np.isnan(got[1000:1030]).all() and np.isnan(got[:3]).all() and np.isnan(got[-2:]).all()
