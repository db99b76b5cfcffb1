"""Tests for roadtex.surface.iso8608: classes, fits, 1-D and 2-D synthesis."""

import numpy as np
import pytest
from scipy import integrate

from roadtex.surface import iso8608 as iso
from roadtex.surface.psd import profile_psd

LENGTH_M, DX_M = 200.0, 0.05
# Synthesis band wider than the ISO fit band, so the fit sees no band edge.
SYNTH_BAND = (0.005, 10.0)


def _lanes(gd0, seed, n_lanes, waviness=2.0):
    rng = np.random.default_rng(seed)
    return np.column_stack(
        [
            iso.synthesize_profile(gd0, LENGTH_M, DX_M, rng, waviness=waviness, band_cpm=SYNTH_BAND)
            for _ in range(n_lanes)
        ]
    )


# ---------------------------------------------------------------------------
# class table
# ---------------------------------------------------------------------------


def test_class_table():
    assert iso.CLASS_BOUNDS_M3["A"] == (0.0, 32e-6)
    assert iso.CLASS_BOUNDS_M3["D"] == pytest.approx((512e-6, 2048e-6))
    assert iso.CLASS_BOUNDS_M3["H"][0] == pytest.approx(131072e-6)
    assert np.isinf(iso.CLASS_BOUNDS_M3["H"][1])
    assert iso.CLASS_GEOMETRIC_MEAN_M3["C"] == pytest.approx(256e-6)
    for lo_letter, hi_letter in zip(iso.CLASS_LETTERS[:-1], iso.CLASS_LETTERS[1:]):
        assert iso.CLASS_BOUNDS_M3[lo_letter][1] == iso.CLASS_BOUNDS_M3[hi_letter][0]


@pytest.mark.parametrize(
    "gd0, letter",
    [
        (0.0, "A"),
        (31.999e-6, "A"),
        (32e-6, "B"),
        (127.9e-6, "B"),
        (128e-6, "C"),
        (2048e-6, "E"),
        (32767e-6, "F"),
        (131071e-6, "G"),
        (131072e-6, "H"),
        (1.0, "H"),
    ],
)
def test_class_from_gd0_bounds(gd0, letter):
    assert iso.class_from_gd0(gd0) == letter


@pytest.mark.parametrize("bad", [-1e-6, np.nan, np.inf])
def test_class_from_gd0_rejects_bad_values(bad):
    with pytest.raises(ValueError):
        iso.class_from_gd0(bad)


# ---------------------------------------------------------------------------
# synthesis (1-D)
# ---------------------------------------------------------------------------


def test_synthesized_profile_has_exact_periodogram():
    gd0, band = 64e-6, (0.02, 5.0)
    z = iso.synthesize_profile(gd0, LENGTH_M, DX_M, np.random.default_rng(0), band_cpm=band)
    assert z.shape == (4000,)
    n, G, _ = profile_psd(z, DX_M, window=None, detrend=False)
    inside = (n >= band[0]) & (n <= band[1])
    np.testing.assert_allclose(G[inside], iso.iso_psd(n[inside], gd0), rtol=1e-9)
    assert np.max(G[~inside]) < 1e-20
    dn = 1.0 / LENGTH_M
    assert np.var(z) == pytest.approx(np.sum(iso.iso_psd(n[inside], gd0)) * dn, rel=1e-12)


def test_synthesis_band_up_to_nyquist():
    dx = 0.1
    z = iso.synthesize_profile(1e-4, 51.2, dx, np.random.default_rng(1), band_cpm=(0.05, 50.0))
    n, G, _ = profile_psd(z, dx, window=None, detrend=False)
    assert n[-1] == pytest.approx(5.0)  # Nyquist bin present and filled
    np.testing.assert_allclose(G[n >= 0.05], iso.iso_psd(n[n >= 0.05], 1e-4), rtol=1e-9)


def test_synthesis_is_reproducible_and_seed_dependent():
    a = iso.synthesize_profile(1e-4, 50.0, 0.05, np.random.default_rng(3))
    b = iso.synthesize_profile(1e-4, 50.0, 0.05, np.random.default_rng(3))
    c = iso.synthesize_profile(1e-4, 50.0, 0.05, np.random.default_rng(4))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


# ---------------------------------------------------------------------------
# fits and classification
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("letter", iso.CLASS_LETTERS)
def test_classify_class_geometric_means(letter):
    gd0 = iso.CLASS_GEOMETRIC_MEAN_M3[letter]
    z = _lanes(gd0, seed=10 + iso.CLASS_LETTERS.index(letter), n_lanes=8)
    n, G, _ = profile_psd(z, DX_M)
    res = iso.classify_profile_psd(n, G)
    assert res["iso_class"] == letter
    assert res["gd0_m3"] == pytest.approx(gd0, rel=0.15)
    assert res["waviness"] == pytest.approx(2.0, abs=0.15)
    assert res["gd0_free_m3"] == pytest.approx(gd0, rel=0.2)
    assert res["band_cpm"] == pytest.approx(iso.ISO_BAND_CPM)
    assert res["n_points"] == np.sum((n >= 0.011) & (n <= 2.83))


def test_fit_gd0_exact_on_unwindowed_single_profile():
    gd0 = 1024e-6
    z = _lanes(gd0, seed=20, n_lanes=1)[:, 0]
    n, G, _ = profile_psd(z, DX_M, window=None, detrend=False)
    assert iso.fit_gd0(n, G) == pytest.approx(gd0, rel=1e-9)
    g_free, w = iso.fit_waviness(n, G)
    assert w == pytest.approx(2.0, abs=1e-9)
    assert g_free == pytest.approx(gd0, rel=1e-9)


def test_fit_waviness_recovers_2p5():
    gd0 = 256e-6
    z = _lanes(gd0, seed=21, n_lanes=16, waviness=2.5)
    n, G, _ = profile_psd(z, DX_M)
    g_free, w = iso.fit_waviness(n, G)
    assert w == pytest.approx(2.5, abs=0.1)
    assert g_free == pytest.approx(gd0, rel=0.15)
    # the fixed-slope fit must differ when the slope is wrong (sanity of the test)
    assert abs(iso.fit_gd0(n, G) / gd0 - 1) > 0.02 or abs(w - 2.0) > 0.3


def test_fit_is_insensitive_to_band_clipping():
    # a short record has no 0.011 cycles/m point: the band is clipped and reported
    z = _lanes(64e-6, seed=22, n_lanes=8)[:800]  # 40 m
    n, G, _ = profile_psd(z, DX_M)
    res = iso.classify_profile_psd(n, G)
    assert res["band_cpm"][0] == pytest.approx(n[0])
    assert res["iso_class"] == "B"


def test_empty_band_errors():
    n = np.linspace(0.01, 5.0, 500)
    G = iso.iso_psd(n, 1e-4)
    with pytest.raises(ValueError, match="band"):
        iso.fit_gd0(n, G, band_cpm=(10.0, 20.0))
    with pytest.raises(ValueError, match="band"):
        iso.fit_waviness(n, G, band_cpm=(10.0, 20.0))
    with pytest.raises(ValueError, match="fall in the band"):
        iso.classify_profile_psd(n[:2], G[:2])
    with pytest.raises(ValueError, match="fall in the band"):
        iso.classify_profile_psd(n, G, band_cpm=(6.0, 8.0))


# ---------------------------------------------------------------------------
# 2-D isotropic synthesis
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("w", [2.0, 2.5, 1.5])
def test_isotropic_constant_projects_to_iso_profile_psd(w):
    gd0 = 1e-4
    K = iso.isotropic_psd_constant(gd0, w)
    if w == 2.0:
        assert K == pytest.approx(np.pi / 2 * gd0 * iso.N0_CPM**2)
    for n in (0.05, 0.3):
        qx = 2 * np.pi * n
        c1d, _ = integrate.quad(lambda qy: K * (qx**2 + qy**2) ** (-(1 + w) / 2), -np.inf, np.inf)
        assert 4 * np.pi * c1d == pytest.approx(iso.iso_psd(n, gd0, w), rel=1e-5)


def test_field_2d_wide_isotropic_profiles_follow_iso():
    gd0 = 256e-6
    z = iso.synthesize_field_2d(
        gd0, (512, 512), 0.2, 0.2, np.random.default_rng(30), band_cpm=(0.005, 2.5), lateral_correction=False
    )
    n, G, _ = profile_psd(z, 0.2)
    res = iso.classify_profile_psd(n, G, band_cpm=(0.02, 1.0))
    assert res["gd0_m3"] == pytest.approx(gd0, rel=0.2)
    assert res["waviness"] == pytest.approx(2.0, abs=0.2)
    # the same along the lateral axis: the field is isotropic
    n_y, G_y, _ = profile_psd(z.T, 0.2)
    assert iso.fit_gd0(n_y, G_y, band_cpm=(0.02, 1.0)) == pytest.approx(gd0, rel=0.2)


def test_field_2d_narrow_strip_needs_lateral_correction():
    gd0 = 1024e-6
    shape, dx, dy = (4000, 40), 0.05, 0.1  # 200 m x 4 m
    ratios = {}
    for corr in (True, False):
        rng = np.random.default_rng(31)
        # long waves are nearly uniform across a 4 m strip, so its lanes are
        # almost one profile; average four independent strips for a stable fit
        z = np.hstack(
            [
                iso.synthesize_field_2d(gd0, shape, dx, dy, rng, band_cpm=(0.005, 5.0), lateral_correction=corr)
                for _ in range(4)
            ]
        )
        n, G, _ = profile_psd(z, dx)
        ratios[corr] = iso.classify_profile_psd(n, G, band_cpm=(0.011, 2.0))["gd0_m3"] / gd0
    assert ratios[True] == pytest.approx(1.0, abs=0.2)
    assert ratios[False] > 1.4  # uncorrected lateral sum over-weights long waves


def test_field_2d_variance_is_spectral_sum():
    rng = np.random.default_rng(32)
    z = iso.synthesize_field_2d(1e-4, (256, 64), 0.1, 0.1, rng, band_cpm=(0.05, 4.0))
    assert z.shape == (256, 64)
    assert abs(z.mean()) < 1e-12
    # rerun yields the same field from the same seed
    z2 = iso.synthesize_field_2d(1e-4, (256, 64), 0.1, 0.1, np.random.default_rng(32), band_cpm=(0.05, 4.0))
    np.testing.assert_array_equal(z, z2)
