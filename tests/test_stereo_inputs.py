"""Bad stereo inputs fail with messages naming the file and the field."""

import numpy as np
import pytest

from roadtex.errors import InputError
from roadtex.stereo.reconstruct import PairCloud, load_clouds, read_odometry, save_clouds


def _csv(tmp_path, text):
    p = tmp_path / "pairs.csv"
    p.write_text(text)
    return p


def test_odometry_must_exist_be_finite_and_increase(tmp_path):
    ok = _csv(tmp_path, "pair_id,left,right,odometry_m\na,l,r,0.1\nb,l,r,0.25\n")
    np.testing.assert_allclose(read_odometry(ok, 2), [0.1, 0.25])
    with pytest.raises(InputError, match="odometry_m") as err:
        read_odometry(_csv(tmp_path, "pair_id,left,right\na,l,r\n"), 1)
    assert "pairs.csv" in str(err.value)
    with pytest.raises(InputError, match="finite"):
        read_odometry(_csv(tmp_path, "pair_id,left,right,odometry_m\na,l,r,0.1\nb,l,r,oops\n"), 2)
    with pytest.raises(InputError, match="increase"):
        read_odometry(_csv(tmp_path, "pair_id,left,right,odometry_m\na,l,r,0.3\nb,l,r,0.2\n"), 2)


def test_cloud_file_round_trip_and_damage(tmp_path):
    rng = np.random.default_rng(0)
    clouds = [PairCloud(f"p{i}", rng.normal(size=(50, 3)), rng.random(50), rng.random((50, 2)) * 100, 0.8)
              for i in range(3)]
    save_clouds(clouds, tmp_path / "c.npz")
    back = load_clouds(tmp_path / "c.npz")
    assert [c.pair_id for c in back] == ["p0", "p1", "p2"]
    np.testing.assert_allclose(back[1].points, clouds[1].points, rtol=1e-6)
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(InputError, match="bad.npz"):
        load_clouds(tmp_path / "bad.npz")
