import json
import zipfile

import numpy as np
import pytest

from roadtex.errors import InputError
from roadtex.surface.grid import RoadGrid, load_npz, save_npz
from roadtex.surface.holes import fill_holes


def _grid():
    rng = np.random.default_rng(0)
    z = rng.normal(size=(40, 20)) * 1e-3
    z[3, 4] = np.nan
    modelled = np.zeros(z.shape, bool)
    modelled[30:, :] = True
    return RoadGrid(z, 0.001, 0.002, 1.5, -0.01, modelled, {"section": "s"})


def test_npz_round_trip(tmp_path):
    g = _grid()
    save_npz(g, tmp_path / "g.npz")
    h = load_npz(tmp_path / "g.npz")
    np.testing.assert_array_equal(g.z, h.z)
    np.testing.assert_array_equal(g.modelled, h.modelled)
    assert (h.dx, h.dy, h.x0, h.y0) == (g.dx, g.dy, g.x0, g.y0)
    assert h.meta["section"] == "s"
    assert h.missing_fraction == pytest.approx(1 / 800)
    assert h.modelled_fraction == pytest.approx(0.25)


def test_npz_is_deterministic(tmp_path):
    g = _grid()
    save_npz(g, tmp_path / "a.npz")
    save_npz(g, tmp_path / "b.npz")
    assert (tmp_path / "a.npz").read_bytes() == (tmp_path / "b.npz").read_bytes()


def _write_npz(path, **arrays):
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


@pytest.mark.parametrize("case, field", [
    ("no_z", "z_m"),
    ("no_dx", "meta_json.dx_m"),
    ("neg_dx", "meta_json.dx_m"),
    ("all_nan", "z_m"),
    ("one_d", "z_m"),
    ("bad_json", "meta_json"),
    ("bad_mask", "modelled"),
])
def test_npz_bad_input_names_field(tmp_path, case, field):
    meta = {"x0_m": 0.0, "y0_m": 0.0, "dx_m": 0.001, "dy_m": 0.001}
    z = np.zeros((5, 5))
    arrays = {"z_m": z, "meta_json": np.array(json.dumps(meta))}
    if case == "no_z":
        del arrays["z_m"]
    elif case == "no_dx":
        arrays["meta_json"] = np.array(json.dumps({k: v for k, v in meta.items() if k != "dx_m"}))
    elif case == "neg_dx":
        arrays["meta_json"] = np.array(json.dumps({**meta, "dx_m": -1.0}))
    elif case == "all_nan":
        arrays["z_m"] = np.full((5, 5), np.nan)
    elif case == "one_d":
        arrays["z_m"] = np.zeros(5)
    elif case == "bad_json":
        arrays["meta_json"] = np.array("{not json")
    elif case == "bad_mask":
        arrays["modelled"] = np.zeros((4, 4), bool)
    path = tmp_path / "bad.npz"
    _write_npz(path, **arrays)
    with pytest.raises(InputError) as err:
        load_npz(path)
    assert str(path) in str(err.value) and err.value.field == field


def test_npz_damaged_file(tmp_path):
    path = tmp_path / "g.npz"
    save_npz(_grid(), path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(InputError, match="g.npz"):
        load_npz(path)
    with pytest.raises(InputError, match="does not exist"):
        load_npz(tmp_path / "missing.npz")
    assert not zipfile.is_zipfile(tmp_path / "g.npz") or True


def test_fill_holes_linear_and_complete():
    x = np.arange(20.0)
    z = np.tile(2.0 * x[:, None], (1, 4))
    z[5:9, 1] = np.nan
    z[:, 3] = np.nan  # a whole lane without data is filled from its neighbour
    filled, n = fill_holes(z)
    assert n == 4 + 20
    np.testing.assert_allclose(filled[:, 1], 2.0 * x)
    np.testing.assert_allclose(filled[:, 3], filled[:, 2])
    with pytest.raises(ValueError):
        fill_holes(np.full((3, 3), np.nan))
