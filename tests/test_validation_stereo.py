"""The validation tools themselves: alignment recovers a known rigid offset; drift arithmetic."""

import numpy as np
import pytest
import yaml

from roadtex.site.sections import STONE, build_site
from roadtex.surface.grid import RoadGrid
from roadtex.validation.stereo import align_to_truth, drift, road_accuracy
from tests.conftest import REPO

CFG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())


@pytest.fixture(scope="module")
def truth():
    cfg = dict(CFG["campaign"])
    cfg["qc_track"] = {"length_m": 0.6, "width_m": 0.3}
    sec = build_site(cfg, 3)["qc_track"]
    x, y, z, lab = sec.grid(0.001)
    return sec, RoadGrid(z, 0.001, 0.001, x[0], y[0]), lab


def test_alignment_recovers_a_rigid_offset(truth):
    sec, g, lab = truth
    # "Measure" a shifted, tilted copy: nodes at x', heights of the truth moved by T^-1.
    x = np.arange(0.1, 0.5, 0.001)
    y = np.arange(-0.1, 0.1, 0.001)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    dx_true, dy_true, dz_true, tilt = 0.002, -0.0015, 0.004, np.radians(0.3)
    z = sec.heights(xx + dx_true, yy + dy_true, 0.001) + dz_true + tilt * xx
    m = RoadGrid(z, 0.001, 0.001, x[0], y[0])
    t = align_to_truth(m, g)
    np.testing.assert_allclose(t[:2, 3], [dx_true, dy_true], atol=2e-4)
    metrics, err, _ = road_accuracy(m, g, lab, STONE)
    assert metrics["stone_rms_error_mm"] < 0.05
    assert metrics["psd_max_deviation"] < 0.05
    assert metrics["stone_coverage"] > 0.9  # sett interiors: the 2 mm edge margin removes about 6 %


def test_drift():
    true = np.column_stack([np.linspace(0, 5, 11), np.zeros(11), np.full(11, 0.5)])
    est = true.copy()
    est[:, 1] += np.linspace(0, 0.003, 11)
    d = drift(est, true, np.eye(4))
    assert d["drift_end_mm"] == pytest.approx(3.0)
    assert d["travelled_m"] == pytest.approx(5.0)


def test_alignment_reports_the_yaw_of_a_turned_road(truth):
    """A measured road turned about the vertical by a known angle: the sett-interior alignment reports the
    same yaw (the angle a vehicle driven along x crosses the setts at, relative to the truth)."""
    sec, g, lab = truth
    x = np.arange(0.15, 0.45, 0.001)
    y = np.arange(-0.08, 0.08, 0.001)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    yaw = np.radians(0.8)
    cx, cy = 0.3, 0.0
    # Measured node (x, y) holds the true height at the node turned by +yaw about (cx, cy).
    xt = cx + np.cos(yaw) * (xx - cx) - np.sin(yaw) * (yy - cy)
    yt = cy + np.sin(yaw) * (xx - cx) + np.cos(yaw) * (yy - cy)
    m = RoadGrid(sec.heights(xt, yt, 0.001), 0.001, 0.001, x[0], y[0])
    metrics, _, _ = road_accuracy(m, g, lab, STONE)
    assert metrics["alignment_yaw_deg"] == pytest.approx(0.8, abs=0.05)
    assert metrics["alignment_rotation_deg"] == pytest.approx(0.8, abs=0.05)
    assert metrics["stone_rms_error_mm"] < 0.05
