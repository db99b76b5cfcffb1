"""Tests for roadtex.surface.psd: normalisation, NaN handling, SurfaceTopography parity."""

import numpy as np
import pytest
from scipy import signal

from roadtex.surface.iso8608 import synthesize_field_2d, synthesize_profile
from roadtex.surface.psd import area_psd_radial, profile_psd

TWO_PI = 2.0 * np.pi


def _rng(seed):
    return np.random.default_rng(seed)


def _random_lanes(seed, n_lanes=10, length=100.0, dx=0.02, band=(0.5, 20.0), gd0=1e-5):
    """ISO-shaped lanes with many cycles of the longest wave per record."""
    rng = _rng(seed)
    return np.column_stack(
        [synthesize_profile(gd0, length, dx, rng, band_cpm=band) for _ in range(n_lanes)]
    )


# ---------------------------------------------------------------------------
# 1-D: Parseval, sinusoid, options
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("window", ["hann", None])
def test_parseval_white_noise(window):
    dx = 0.01
    z = 0.003 * _rng(0).standard_normal((4096, 20))
    n, G, info = profile_psd(z, dx, window=window)
    dn = n[1] - n[0]
    assert dn == pytest.approx(1.0 / (4096 * dx))
    assert n[0] > 0, "n = 0 must be excluded"
    assert np.sum(G) * dn == pytest.approx(np.var(z), rel=0.02)
    assert info["lanes_used"] == 20 and info["segments_used"] == 20
    # white noise: flat at 2 sigma^2 dx (one-sided)
    assert np.median(G) == pytest.approx(2 * 0.003**2 * dx, rel=0.05)


def test_parseval_random_profile_with_segments():
    dx = 0.02
    z = _random_lanes(1, dx=dx)
    z_var = np.mean(np.var(signal.detrend(z, axis=0), axis=0))
    for seg in (None, 20.0):
        n, G, info = profile_psd(z, dx, segment_length=seg)
        dn = n[1] - n[0]
        assert np.sum(G) * dn == pytest.approx(z_var, rel=0.03), seg
        # the windowed identity is exact up to the dropped n = 0 bin
        assert np.sum(G) * dn == pytest.approx(info["windowed_variance_m2"], rel=0.01)
    assert info["nperseg"] == 1000
    assert info["segments_used"] == 10 * 9  # 50 % overlap: 9 segments per 100 m lane


def test_exact_identity_without_window():
    # boxcar + no detrend: sum(G) dn equals the mean square minus the mean^2 (the n = 0 bin)
    z = _random_lanes(2, n_lanes=1)[:, 0] + 0.01
    n, G, _ = profile_psd(z, 0.02, window=None, detrend=False)
    assert np.sum(G) * (n[1] - n[0]) == pytest.approx(np.var(z), rel=1e-10)


@pytest.mark.parametrize("n1", [0.5, 0.537])  # on and off the frequency grid
def test_sinusoid_peak_and_power(n1):
    dx, nx, A = 0.01, 4000, 0.002
    x = np.arange(nx) * dx
    z = A * np.sin(TWO_PI * n1 * x + 0.3)
    n, G, _ = profile_psd(z, dx)
    dn = n[1] - n[0]
    k = np.argmax(G)
    assert abs(n[k] - n1) <= dn / 2 + 1e-12
    near = np.abs(n - n1) <= 6 * dn
    assert np.sum(G[near]) * dn == pytest.approx(A**2 / 2, rel=0.02)


def test_one_d_input_equals_single_column():
    z = _random_lanes(3, n_lanes=1)[:, 0]
    n1, G1, _ = profile_psd(z, 0.02)
    n2, G2, _ = profile_psd(z[:, None], 0.02)
    np.testing.assert_array_equal(n1, n2)
    np.testing.assert_allclose(G1, G2)


def test_segment_too_long_raises():
    with pytest.raises(ValueError, match="exceeds"):
        profile_psd(np.zeros(100), 0.1, segment_length=20.0)


# ---------------------------------------------------------------------------
# 1-D: NaN handling
# ---------------------------------------------------------------------------


def _octave_powers(n, G, lo=0.5, hi=16.0):
    dn = n[1] - n[0]
    edges = lo * 2.0 ** np.arange(int(np.log2(hi / lo)) + 1)
    return np.array([np.sum(G[(n >= a) & (n < b)]) * dn for a, b in zip(edges[:-1], edges[1:])])


def test_short_nan_gaps_barely_change_psd():
    dx = 0.02
    z = _random_lanes(4, n_lanes=4, dx=dx, band=(0.5, 10.0))
    rng = _rng(40)
    holed = z.copy()
    for j in range(z.shape[1]):
        for start in rng.choice(np.arange(10, z.shape[0] - 10), size=8, replace=False):
            holed[start : start + rng.integers(1, 6), j] = np.nan
    holed[:2, 0] = np.nan  # short run at the start: nearest-value fill
    n, G, _ = profile_psd(z, dx)
    nh, Gh, info = profile_psd(holed, dx)
    np.testing.assert_array_equal(n, nh)
    assert info["lanes_used"] == 4
    assert info["samples_filled"] == np.isnan(holed).sum()
    np.testing.assert_allclose(_octave_powers(nh, Gh), _octave_powers(n, G), rtol=0.03)


def test_sparse_lane_dropped_and_long_gap_segments_skipped():
    dx = 0.02
    z = _random_lanes(5, n_lanes=3, dx=dx)
    z[::2, 2] = np.nan  # 50 % valid -> lane dropped
    z[2000:2100, 1] = np.nan  # long gap: > max_gap_samples, stays NaN
    _, _, info = profile_psd(z, dx, segment_length=20.0)
    assert info["lanes_used"] == 2
    assert info["segments_rejected"] >= 1
    assert info["segments_used"] == 2 * 9 - info["segments_rejected"]
    # whole-profile segments: the lane with the long gap cannot be used
    _, _, info_whole = profile_psd(z, dx)
    assert info_whole["lanes_used"] == 1


def test_all_nan_raises():
    with pytest.raises(ValueError, match="NaN"):
        profile_psd(np.full((500, 3), np.nan), 0.01)


def test_no_lane_valid_enough_raises():
    z = _rng(6).standard_normal((500, 2))
    z[::3] = np.nan
    with pytest.raises(ValueError, match="valid samples"):
        profile_psd(z, 0.01)


# ---------------------------------------------------------------------------
# SurfaceTopography parity
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("window", [None, "hann"])
def test_profile_psd_matches_surfacetopography(window):
    """G(n) = 2 * C1D_ST(q = 2 pi n) bin by bin (ST drops the Nyquist bin)."""
    from SurfaceTopography import UniformLineScan

    dx, nx = 0.01, 2000
    rng = _rng(7)
    z = synthesize_profile(1e-5, nx * dx, dx, rng, band_cpm=(0.1, 40.0)) + 1e-4 * rng.standard_normal(nx)
    # ST does not detrend: give it the same linearly detrended profile
    z_d = signal.detrend(z)
    n, G, _ = profile_psd(z, dx, window=window, detrend="linear")
    line = UniformLineScan(z_d, nx * dx, periodic=window is None)
    q, C1 = line.power_spectrum_from_profile(window=window, resampling_method=None, reliable=False)
    assert q[0] == 0 and q.size == nx // 2
    np.testing.assert_allclose(q[1:] / TWO_PI, n[:-1], rtol=1e-12)
    np.testing.assert_allclose(G[:-1], 2.0 * C1[1:], rtol=1e-9)
    # ST's Parseval: h_rms^2 = (1/pi) * integral C1D dq
    assert np.sum(C1[1:]) * (q[1] - q[0]) / np.pi == pytest.approx(np.sum(G[:-1]) * (n[1] - n[0]), rel=1e-9)


def _smooth_surface(seed, shape=(256, 192), d=0.01, band=(1.0, 20.0)):
    return synthesize_field_2d(1e-6, shape, d, d, _rng(seed), band_cpm=band, lateral_correction=False)


def test_area_psd_matches_surfacetopography_binwise():
    """C_ours = C_ST / (2 pi)^2 for identical bins, no window."""
    from SurfaceTopography import Topography

    nx, ny, d = 256, 192, 0.01
    z = _smooth_surface(8, (nx, ny), d)
    nb = 40
    # ST's 'linear' collocation uses edges linspace(min(dqx, dqy), qmax, nb+1), right-closed
    dq = min(TWO_PI / (nx * d), TWO_PI / (ny * d))
    q_max = np.pi / d
    q, C, _ = area_psd_radial(z, d, window=None, detrend=None, q_edges=np.linspace(dq, q_max, nb + 1))
    # periodic=True disables ST's implicit Hann window for non-periodic maps
    topo = Topography(z, (nx * d, ny * d), periodic=True)
    q_st, C_st = topo.power_spectrum_from_area(collocation="linear", nb_points=nb, reliable=False)
    ok = ~np.ma.getmaskarray(C_st)
    assert ok.sum() == q.size == nb
    np.testing.assert_allclose(np.asarray(q_st)[ok], q, rtol=1e-12)
    np.testing.assert_allclose(np.asarray(C_st)[ok] / TWO_PI**2, C, rtol=1e-9)


def test_area_psd_parseval_matches_surfacetopography_with_hann():
    """Different 2-D Hann windows (separable vs radial): compare Parseval integrals."""
    from SurfaceTopography import Topography

    nx, ny, d = 256, 256, 0.01
    z = _smooth_surface(9, (nx, ny), d, band=(4.0, 30.0))
    q, C, _ = area_psd_radial(z, d)
    q_st, C_st = Topography(z, (nx * d, ny * d)).power_spectrum_from_area(
        collocation="linear", nb_points=200, reliable=False
    )
    ours = TWO_PI * np.trapezoid(q * C, q)
    theirs = TWO_PI * np.trapezoid(np.asarray(q_st) * np.asarray(C_st), np.asarray(q_st)) / TWO_PI**2
    assert ours == pytest.approx(theirs, rel=0.05)
    assert ours == pytest.approx(np.var(z), rel=0.05)


# ---------------------------------------------------------------------------
# 2-D: Parseval and holes
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("window", [None, "hann"])
@pytest.mark.parametrize("spacing", ["linear", "log"])
def test_area_parseval(window, spacing):
    z = synthesize_field_2d(1e-6, (512, 384), 0.01, 0.01, _rng(10), band_cpm=(5.0, 40.0))
    tilt = 0.01 * np.arange(512)[:, None] * 0.01 - 0.003 * np.arange(384)[None, :] * 0.01
    q, C, info = area_psd_radial(z + tilt + 0.2, 0.01, window=window, spacing=spacing)
    assert info["h_rms2_m2"] == pytest.approx(np.var(z), rel=1e-3)  # plane removed
    assert q[0] > 0
    rel = 0.02 if spacing == "linear" else 0.05
    assert TWO_PI * np.trapezoid(q * C, q) == pytest.approx(np.var(z), rel=rel + (0.03 if window else 0))


def test_area_pixel_sum_is_window_corrected_variance():
    z = _smooth_surface(11)
    _, _, info = area_psd_radial(z, 0.01, window=None, detrend=None)
    assert info["pixel_sum_m2"] == pytest.approx(np.mean(z**2), rel=1e-10)


def test_area_holes_filled_with_plane():
    z = synthesize_field_2d(1e-6, (512, 512), 0.01, 0.01, _rng(12), band_cpm=(2.0, 50.0))
    holed = z.copy()
    # compact holes totalling ~8 %: without folding the mask into the power
    # correction the level would come out ~8 % low
    holed[100:200, 200:300] = np.nan
    holed[300:400, 50:150] = np.nan
    holed[450:460, 400:410] = np.nan
    q, C, _ = area_psd_radial(z, 0.01)
    qh, Ch, info = area_psd_radial(holed, 0.01)
    assert info["missing_fraction"] == pytest.approx(np.isnan(holed).mean())
    band = (q > 15) & (q < 300)
    assert np.mean(Ch[band] / C[band]) == pytest.approx(1.0, abs=0.03)
    # compare with the hole-free map under the same window: the Hann-weighted
    # variance of one realisation differs from its plain variance by a few %
    assert TWO_PI * np.trapezoid(qh * Ch, qh) == pytest.approx(TWO_PI * np.trapezoid(q * C, q), rel=0.03)


def test_area_too_many_holes_raise():
    z = _smooth_surface(13)
    z[:60] = np.nan
    with pytest.raises(ValueError, match="max_missing_fraction"):
        area_psd_radial(z, 0.01)
    with pytest.raises(ValueError, match="entirely NaN"):
        area_psd_radial(np.full((32, 32), np.nan), 0.01)
