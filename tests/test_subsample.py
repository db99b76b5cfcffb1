import numpy as np
import pytest

from roadtex.surface.grid import RoadGrid
from roadtex.surface.subsample import subsample, subsample_factor


def _plane(nx=100, ny=50, dx=0.001):
    x = np.arange(nx) * dx
    y = np.arange(ny) * dx
    z = 0.3 * x[:, None] - 0.2 * y[None, :] + 0.01
    return RoadGrid(z, dx, dx, 0.0, 0.0)


def test_factor():
    assert subsample_factor(0.001, 0.005) == 5
    assert subsample_factor(0.01, 0.03) == 3
    with pytest.raises(ValueError, match="integer multiple"):
        subsample_factor(0.001, 0.0025)
    with pytest.raises(ValueError):
        subsample_factor(0.01, 0.005)


@pytest.mark.parametrize("method", ["decimate", "block_average"])
def test_plane_is_reproduced_exactly(method):
    # A plane is preserved by both methods at their own node positions.
    g = _plane()
    s = subsample(g, 0.005, method)
    assert s.dx == pytest.approx(0.005)
    expected = 0.3 * s.x[:, None] - 0.2 * s.y[None, :] + 0.01
    np.testing.assert_allclose(s.z, expected, atol=1e-12)
    assert s.meta["subsample_method"] == method


def test_block_average_centres_and_shape():
    g = _plane(103, 52)
    s = subsample(g, 0.005, "block_average")
    assert s.shape == (20, 10)
    assert s.x0 == pytest.approx(0.002)
    d = subsample(g, 0.005, "decimate")
    assert d.shape == (21, 11) and d.x0 == 0.0


def test_block_average_low_passes_where_decimation_aliases():
    # A 1 mm-grid sinusoid of wavelength 5.5 mm, far above the 10 mm grid's Nyquist limit:
    # decimation folds it into a long false wave of full amplitude; block averaging damps it.
    dx = 0.001
    x = np.arange(2000) * dx
    z = np.tile(1e-3 * np.sin(2 * np.pi * x / 0.0055)[:, None], (1, 20))
    g = RoadGrid(z, dx, dx)
    dec = subsample(g, 0.010, "decimate")
    avg = subsample(g, 0.010, "block_average")
    assert np.std(dec.z) > 0.6e-3
    assert np.std(avg.z) < 0.1e-3


def test_holes():
    g = _plane()
    g.z[0:5, 0:3] = np.nan  # 15 of 25 cells of the first block
    g.z[10:12, 10:15] = np.nan  # 10 of 25 cells of another block
    s = subsample(g, 0.005, "block_average", min_valid_fraction=0.5)
    assert np.isnan(s.z[0, 0])
    assert np.isfinite(s.z[2, 2])
    assert np.isnan(subsample(g, 0.005, "decimate").z[0, 0])


def test_modelled_mask_follows_majority():
    g = _plane()
    g.modelled[:, :] = False
    g.modelled[:60, :] = True
    s = subsample(g, 0.010, "block_average")
    assert s.modelled[:6].all() and not s.modelled[6:].any()


def test_bad_method():
    with pytest.raises(ValueError, match="unknown subsampling method"):
        subsample(_plane(), 0.005, "nearest")
