"""The virtual test site: ISO class, texture statistics, geometry and determinism."""

import copy
import dataclasses

import numpy as np
import pytest
import yaml

from roadtex.site.sections import JOINT, RAMP, STONE, build_site
from roadtex.site.texture import SelfAffineTexture, TextureSpec
from roadtex.surface import iso8608
from roadtex.surface.psd import area_psd_radial, profile_psd
from tests.conftest import REPO

CFG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
SITE = CFG["campaign"]


@pytest.fixture(scope="module")
def site():
    return build_site(SITE, CFG["seed"])


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_default_paving_is_iso_class_d(seed):
    # The thesis's paving is class D; ours must come out D by measurement, not by decree.
    track = build_site(SITE, seed)["qc_track"]
    x, y, z, _ = track.grid(0.004)
    n, g, _ = profile_psd(z, 0.004, segment_length=2.5)
    cls = iso8608.classify_profile_psd(n, g)
    assert cls["iso_class"] == "D", cls


def test_unevenness_class_is_a_parameter():
    cfg = copy.deepcopy(SITE)
    cfg["unevenness"]["gd0_m3"] = None
    cfg["unevenness"]["iso_class"] = "F"
    x, y, z, _ = build_site(cfg, 1)["qc_track"].grid(0.004)
    n, g, _ = profile_psd(z, 0.004, segment_length=2.5)
    assert iso8608.classify_profile_psd(n, g)["iso_class"] == "F"


def test_grid_and_point_evaluation_agree(site):
    # The fast grid path (one matrix product per texture) must equal point evaluation.
    track = site["qc_track"]
    x = np.arange(200) * 0.001 + 1.0
    y = np.arange(60) * 0.001 - 0.03
    xx, yy = np.meshgrid(x, y, indexing="ij")
    from roadtex.site.sections import GridSampler
    z_grid, _ = track.evaluate(xx, yy, 0.001, sampler=GridSampler(x, y))
    z_pts = track.heights(xx, yy, 0.001)
    np.testing.assert_allclose(z_grid, z_pts, atol=1e-12)


def test_fine_patch_adds_only_the_short_wave_band(site):
    # A 0.12 mm laser patch and the 1 mm map see the same surface: they differ on sett
    # tops by exactly the texture band between 0.24 mm and 2 mm wavelength.
    track = site["qc_track"]
    rng = np.random.default_rng(5)
    x, y = rng.uniform(0.2, 4.8, 20000), rng.uniform(-0.2, 0.2, 20000)
    on_stone = track.labels(x, y) == STONE
    fine = track.heights(x, y, 0.00012)
    coarse = track.heights(x, y, 0.001)
    d = (fine - coarse)[on_stone]
    tex = track.surface.stone_texture
    expected = np.sqrt(tex.band_rms(0.00024) ** 2 - tex.band_rms(0.002) ** 2)
    assert np.std(d) == pytest.approx(expected, rel=0.1)


def test_texture_rms_and_hurst_exponent():
    spec = TextureSpec(rms_m=2e-4, hurst=0.7, rolloff_wavelength_m=0.01, cutoff_wavelength_m=2e-4)
    tex = SelfAffineTexture(spec, np.random.default_rng(3))
    dx = 1e-4
    x = np.arange(1024) * dx
    z = tex.heights_grid(x, x)
    assert tex.band_rms() == pytest.approx(2e-4, rel=1e-6)
    assert np.std(z) == pytest.approx(2e-4, rel=0.25)
    q, c, _ = area_psd_radial(z, dx, window="hann", nbins=40, spacing="log")
    band = (q > 2 * np.pi / 0.004) & (q < 2 * np.pi / 0.0008)
    slope = np.polyfit(np.log(q[band]), np.log(c[band]), 1)[0]
    assert slope == pytest.approx(-2 * (1 + spec.hurst), abs=0.25)


def test_paving_geometry(site):
    track = site["qc_track"]
    x = np.arange(0.0, 5.0, 0.0005)
    fractions, runs = [], []
    for yl in np.linspace(-0.2, 0.2, 9):
        lab = track.labels(x, np.full_like(x, yl))
        fractions.append(np.mean(lab == JOINT))
        edges = np.flatnonzero(np.diff(np.r_[0, (lab == JOINT).astype(int), 0]))
        lengths = (edges[1::2] - edges[::2]) * 0.0005
        runs += list(lengths[lengths < 0.06])  # across-track joints only
    # joints 10-25 mm between setts of about 130 mm cover 1 - (130 / 147.5)^2 = 22 % of the area
    assert 0.17 < np.mean(fractions) < 0.28
    assert 0.008 < np.median(runs) < 0.027
    # the tyre bridges the joints: they are much narrower than the ~0.2 m contact length
    assert np.percentile(runs, 99) < 0.035


def test_trailer_block_ramps_are_under_ten_degrees(site):
    tb = site["trailer_block"]
    x, y, z, lab = tb.grid(0.002)
    for seg in ("on_ramp", "off_ramp"):
        s = next(s for s in tb.segments if s.name == seg)
        sel = (x > s.x_start_m + 0.01) & (x < s.x_end_m - 0.01)
        slope = np.abs(np.polyfit(x[sel], z[sel].mean(axis=1), 1)[0])
        assert np.degrees(np.arctan(slope)) == pytest.approx(SITE["trailer_block"]["ramp_angle_deg"], abs=0.3)
        assert np.degrees(np.arctan(slope)) < 10
        assert (lab[sel] == RAMP).all()
        # Laid level across (a lean is the measured world's effect ramp_cross_slope).
        across = np.polyfit(y, z[sel].mean(axis=0) - z[sel].mean(), 1)[0]
        assert abs(across) < 1e-3
    assert s.x_end_m < tb.length_m
    # A lean the segment states goes into the layout (the generated one states none).
    assert "cross_slope_m_per_m" not in tb.describe()["segments"][1]
    stated = copy.copy(tb)
    stated.segments = [dataclasses.replace(g, cross_slope_m_per_m=0.0) if g.rise_m is not None else g
                       for g in tb.segments]
    layout = stated.describe()["segments"]
    assert layout[3]["cross_slope_m_per_m"] == 0.0 and "cross_slope_m_per_m" not in layout[2]


def test_concrete_block_is_flat_and_finely_textured(site):
    cb = site["concrete_block"]
    x = np.arange(0, 0.05, 0.0001)
    z = cb.texture.heights_grid(x, x, 0.0002)
    assert 0.05e-3 < np.std(z) < 0.2e-3


def test_site_is_deterministic():
    a = build_site(SITE, 7)["qc_track"].heights(np.array([1.0, 2.0]), np.array([0.0, 0.1]), 0.001)
    b = build_site(SITE, 7)["qc_track"].heights(np.array([1.0, 2.0]), np.array([0.0, 0.1]), 0.001)
    c = build_site(SITE, 8)["qc_track"].heights(np.array([1.0, 2.0]), np.array([0.0, 0.1]), 0.001)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)


def test_grid_layout_evaluation_equals_point_evaluation(site):
    layout = site["qc_track"].surface.layout
    x = np.arange(0.5, 0.9, 0.0007)
    y = np.arange(-0.2, 0.2, 0.0009)
    top_g, idx_g = layout.evaluate_grid(x, y)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    top_p, idx_p = layout.evaluate(xx, yy)
    np.testing.assert_array_equal(idx_g, idx_p)
    np.testing.assert_allclose(top_g, top_p, equal_nan=True, atol=1e-15)


def test_flatness_plate_bows_within_its_tolerance():
    from roadtex.site.instruments.stereo_acquisition import flatness_plate
    from roadtex.site.sections import PLATE

    st = SITE["stereo_rig"]
    plate = flatness_plate(st, CFG["seed"])
    assert abs(plate.bow_m) <= st["flatness"]["flatness_um"] * 1e-6
    x = np.linspace(0, plate.length_m, 41)
    y = np.linspace(-0.5 * plate.width_m, 0.5 * plate.width_m, 63)
    z, lab = plate.evaluate(*np.meshgrid(x, y, indexing="ij"), 1e-3)
    assert (lab == PLATE).all()
    # Peak to valley over the plate is the bow: centre to corners.
    assert np.ptp(z) == pytest.approx(abs(plate.bow_m), rel=1e-9)
    assert z[20, 31] == pytest.approx(plate.bow_m) and z[0, 0] == pytest.approx(0.0, abs=1e-15)
    assert flatness_plate(st, CFG["seed"]).bow_m == plate.bow_m


def test_locked_wheel_runs_have_their_own_draws_and_leave_the_free_ones_alone():
    """A locked run's streams differ from the free run's of the same number, and a free run's are the ones
    it always had (the key without a brake); its manifest entry says nothing of a brake."""
    from roadtex.site.instruments import trailer_runs

    free, default, locked = trailer_runs._streams(7, 2, "free"), trailer_runs._streams(7, 2), \
        trailer_runs._streams(7, 2, "locked")
    old = np.random.default_rng(np.random.SeedSequence([7, 7, 2]).spawn(5)[0])
    assert free["track"].standard_normal() == default["track"].standard_normal() == old.standard_normal()
    assert locked["track"].standard_normal() != trailer_runs._streams(7, 2)["track"].standard_normal()
    cfg = {"seed": 7, "wft": {"speed_kmh": 5.0, "repeats": 4, "locked_repeats": 2, "start_x_m": -1.0,
                              "start_mark_sd_mm": 20, "sensor": {"sample_rate_Hz": 2000}}}
    entry = trailer_runs.manifest_entry(cfg, 2)
    assert entry["id"] == "wft_trailer_5kmh_r2" and "brake" not in entry["metadata"]
    skid = trailer_runs.manifest_entry(cfg, 2, "locked")
    assert skid["id"] == "wft_trailer_5kmh_locked_r2" and skid["metadata"]["brake"] == "locked"
    assert skid["metadata"]["x_start_m"] != entry["metadata"]["x_start_m"]
    assert trailer_runs.repeats(cfg, "locked") == [1, 2] and trailer_runs.repeats(cfg) == [1, 2, 3, 4]
    with pytest.raises(ValueError, match="brake must be one of free, locked"):
        trailer_runs.run_id(cfg, 1, "braked")
