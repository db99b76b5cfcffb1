"""OpenCRG import/export: round trips through pyopencrg and the ASAM C library (pycrg)."""

import numpy as np
import pytest

from roadtex.errors import InputError
from roadtex.surface.crg import read_crg, write_crg
from roadtex.surface.grid import RoadGrid


def _grid(nan=False):
    x = np.arange(301) * 0.001
    y = -0.1 + np.arange(101) * 0.001
    z = 0.01 * np.sin(2 * np.pi * x[:, None] / 0.13) + 0.003 * np.cos(2 * np.pi * y[None, :] / 0.07)
    if nan:
        z[100:103, 40:45] = np.nan
    return RoadGrid(z, 0.001, 0.001, 0.0, -0.1, None, {"section": "t"})


def test_round_trip_pyopencrg(tmp_path):
    g = _grid()
    write_crg(g, tmp_path / "r.crg")
    h = read_crg(tmp_path / "r.crg")
    assert h.shape == g.shape
    assert h.dx == pytest.approx(g.dx) and h.dy == pytest.approx(g.dy, rel=1e-9)
    assert h.x0 == pytest.approx(g.x0) and h.y0 == pytest.approx(g.y0)
    # KRBI stores float32: heights of order 1e-2 m keep ~1e-9 m.
    np.testing.assert_allclose(h.z, g.z, atol=1e-8)
    assert h.meta["reference_line_straight"] is True


@pytest.mark.parametrize("apply_modifiers", [False, True])
def test_asam_library_reads_the_same_road(tmp_path, apply_modifiers):
    pycrg = pytest.importorskip("pycrg")
    g = _grid(nan=True)
    write_crg(g, tmp_path / "r.crg", fill_holes=False)
    # The explicit empty modifier block makes the C library see the stored grid even when
    # it applies modifiers (without it, border NaNs would be replaced and the origin moved).
    ds = pycrg.DataSet.open(str(tmp_path / "r.crg"), apply_modifiers=apply_modifiers)
    cp = ds.create_contact_point()
    rng = np.random.default_rng(1)
    for _ in range(50):
        i, j = rng.integers(0, 300), rng.integers(0, 100)
        if np.isnan(g.z[i, j]):
            continue
        assert cp.uv_to_z(g.x[i], g.y[j]) == pytest.approx(g.z[i, j], abs=1e-7)
    assert np.isnan(cp.uv_to_z(g.x[101], g.y[42]))


def test_export_fills_holes_and_is_deterministic(tmp_path):
    g = _grid(nan=True)
    info = write_crg(g, tmp_path / "a.crg", fill_holes=True)
    assert info["filled_cells"] == 15
    assert not np.isnan(read_crg(tmp_path / "a.crg").z).any()
    write_crg(g, tmp_path / "b.crg", fill_holes=True)
    assert (tmp_path / "a.crg").read_bytes() == (tmp_path / "b.crg").read_bytes()


def test_damaged_crg_fails_clearly(tmp_path):
    write_crg(_grid(), tmp_path / "r.crg")
    data = (tmp_path / "r.crg").read_bytes()
    (tmp_path / "trunc.crg").write_bytes(data[: int(len(data) * 0.6)])
    with pytest.raises(InputError, match="trunc.crg"):
        read_crg(tmp_path / "trunc.crg")
    (tmp_path / "long.crg").write_bytes(data + b"\0" * 1000)
    with pytest.raises(InputError, match="long.crg"):
        read_crg(tmp_path / "long.crg")
    (tmp_path / "text.crg").write_text("this is not a road\n")
    with pytest.raises(InputError, match="text.crg"):
        read_crg(tmp_path / "text.crg")
    with pytest.raises(InputError, match="does not exist"):
        read_crg(tmp_path / "none.crg")


def test_real_belgian_block_matches_asam_library(real_crg):
    pycrg = pytest.importorskip("pycrg")
    g = read_crg(real_crg)
    assert g.shape == (1001, 341)
    assert g.dx == pytest.approx(0.01) and g.dy == pytest.approx(0.01)
    assert g.missing_fraction == pytest.approx(0.065, abs=0.002)
    assert g.meta["reference_line_straight"] is False
    assert 20 < g.meta["reference_line_min_radius_m"] < 30
    ds = pycrg.DataSet.open(str(real_crg), apply_modifiers=False)
    cp = ds.create_contact_point()
    for i, j in [(100, 170), (500, 100), (900, 250)]:
        assert cp.uv_to_z(g.x[i], g.y[j]) == pytest.approx(g.z[i, j], abs=1e-6)


def test_real_belgian_block_rejects_damaged_copy(real_crg, tmp_path):
    data = real_crg.read_bytes()
    bad = tmp_path / "belgian_block_truncated.crg"
    bad.write_bytes(data[: len(data) - 4096])
    with pytest.raises(InputError, match="belgian_block_truncated.crg"):
        read_crg(bad)
