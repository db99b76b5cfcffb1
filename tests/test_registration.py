"""Rigid registration, chaining and the road frame; IDW interpolation; the ramp model."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from roadtex.stereo.interpolate import grid_from_points, idw_grid
from roadtex.stereo.registration import apply, chain, kabsch, orthonormalise, ransac_rigid, road_frame
from roadtex.surface.grid import RoadGrid
from roadtex.surface.ramp_model import RampModel, complete_ramps


def _transform(rotvec, t):
    out = np.eye(4)
    out[:3, :3] = Rotation.from_rotvec(rotvec).as_matrix()
    out[:3, 3] = t
    return out


def test_kabsch_recovers_a_known_transform_on_a_nearly_flat_cloud():
    rng = np.random.default_rng(0)
    src = np.column_stack([rng.uniform(-0.2, 0.2, 200), rng.uniform(-0.15, 0.15, 200), rng.normal(0, 0.005, 200)])
    t = _transform([0.01, -0.02, 0.3], [0.2, 0.01, -0.003])
    dst = apply(t, src)
    np.testing.assert_allclose(kabsch(src, dst), t, atol=1e-10)
    assert np.linalg.det(kabsch(src, dst)[:3, :3]) == pytest.approx(1.0)


def test_ransac_rejects_mismatches():
    rng = np.random.default_rng(1)
    src = np.column_stack([rng.uniform(-0.2, 0.2, 300), rng.uniform(-0.15, 0.15, 300), rng.normal(0, 0.01, 300)])
    t = _transform([0.0, 0.01, -0.05], [0.0, 0.2, 0.001])
    dst = apply(t, src) + rng.normal(0, 0.0001, src.shape)
    bad = rng.choice(300, 120, replace=False)
    dst[bad] += rng.uniform(-0.05, 0.05, (120, 3))
    fit = ransac_rigid(src, dst, threshold_m=0.001, rng=rng)
    assert fit.n_inliers >= 170
    assert not fit.inliers[bad][np.linalg.norm(dst[bad] - apply(t, src[bad]), axis=1) > 0.002].any()
    np.testing.assert_allclose(fit.transform[:3, 3], t[:3, 3], atol=5e-5)
    with pytest.raises(ValueError, match="correspondences"):
        ransac_rigid(src[:5], dst[:5], 0.001, rng)


def test_chain_and_orthonormalise():
    step = _transform([0.0, 0.0, 0.001], [0.0, 0.2, 0.0])
    poses = chain([step] * 10)
    assert len(poses) == 11
    np.testing.assert_allclose(poses[-1], np.linalg.matrix_power(step, 10), atol=1e-12)
    noisy = step.copy()
    noisy[:3, :3] *= 1.001
    r = orthonormalise(noisy)[:3, :3]
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-12)


def test_road_frame_levels_and_orients():
    rng = np.random.default_rng(2)
    # Road points in a camera frame looking down (z forward = down), travel along -y of the camera.
    road = np.column_stack([rng.uniform(-0.2, 0.2, 500), rng.uniform(-0.15, 0.15, 500), np.full(500, 0.5)])
    centres = np.array([[0.0, -0.2 * i, 0.0] for i in range(5)])
    t = road_frame(road, centres, x0_m=1.0)
    r = apply(t, road)
    np.testing.assert_allclose(r[:, 2], 0.0, atol=1e-12)
    c = apply(t, centres)
    np.testing.assert_allclose(c[:, 0], 1.0 + 0.2 * np.arange(5), atol=1e-12)
    np.testing.assert_allclose(c[:, 1], 0.0, atol=1e-12)
    assert (c[:, 2] > 0.4).all()  # cameras above the road


def test_idw_exact_on_planes_and_holes_stay_nan():
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0, 0.1, 20000), rng.uniform(0, 0.05, 20000), np.zeros(20000)])
    pts[:, 2] = 0.1 * pts[:, 0] - 0.05 * pts[:, 1] + 0.02
    hole = (pts[:, 0] > 0.04) & (pts[:, 0] < 0.06) & (pts[:, 1] > 0.02) & (pts[:, 1] < 0.03)
    g = grid_from_points(pts[~hole], 0.0, 0.1, 0.0, 0.05, 0.001, radius_m=0.0015)
    xx, yy = np.meshgrid(g.x, g.y, indexing="ij")
    ok = np.isfinite(g.z)
    # IDW of a plane is not exact in general; within the capped radius the error is tiny.
    assert np.abs(g.z[ok] - (0.1 * xx - 0.05 * yy + 0.02)[ok]).max() < 2e-4
    inner = (xx > 0.043) & (xx < 0.057) & (yy > 0.023) & (yy < 0.027)
    assert np.isnan(g.z[inner]).all()
    z, count = idw_grid(np.zeros((0, 3)), g.x, g.y, 0.001)
    assert np.isnan(z).all() and (count == 0).all()


def test_ramp_model_bridges_unmeasured_ramp_and_flags_it():
    dx = 0.001
    x = np.arange(0, 1.0, dx)
    y = np.arange(0, 0.05, dx)
    true = np.interp(x, [0, 0.3, 0.6, 1.0], [0.0, 0.0, 0.04, 0.04])
    z = np.tile(true[:, None], (1, y.size))
    z[(x >= 0.3) & (x < 0.6)] = np.nan  # correlation failed on the ramp
    g = RoadGrid(z, dx, dx)
    segments = [{"name": "approach", "x_start_m": 0.0, "x_end_m": 0.3, "surface": "floor"},
                {"name": "on_ramp", "x_start_m": 0.3, "x_end_m": 0.6, "surface": "ramp_plate"},
                {"name": "block", "x_start_m": 0.6, "x_end_m": 1.0, "surface": "granite_paving_replica"}]
    out, report = complete_ramps(g, segments, RampModel())
    ramp = (x >= 0.3) & (x < 0.6)
    assert out.modelled[ramp].all() and not out.modelled[~ramp].any()
    np.testing.assert_allclose(out.z[ramp], np.tile(true[ramp, None], (1, y.size)), atol=2e-4)
    assert report[0]["modelled_entirely"] and report[0]["measured_fraction"] == 0.0


def test_ramp_model_keeps_a_well_measured_ramp():
    dx = 0.001
    x = np.arange(0, 0.4, dx)
    z = np.tile(np.linspace(0, 0.02, x.size)[:, None], (1, 10))
    z[150:152, 3] = np.nan
    g = RoadGrid(z, dx, dx)
    out, report = complete_ramps(g, [{"name": "r", "x_start_m": 0.1, "x_end_m": 0.3, "surface": "ramp_plate"}])
    assert not report[0]["modelled_entirely"]
    assert out.modelled.sum() == 2 and np.isfinite(out.z).all()


def test_dense_refinement_fixes_height_and_tilt_of_a_link():
    rng = np.random.default_rng(4)
    xy = rng.uniform(-0.1, 0.1, (30000, 2))
    z = 0.003 * np.sin(40 * xy[:, 0]) * np.cos(30 * xy[:, 1])
    dst = np.column_stack([xy, z])
    t_true = _transform([0.0, 0.0, 0.2], [0.01, 0.0, 0.0])
    src = apply(np.linalg.inv(t_true), dst[rng.permutation(dst.shape[0])[:20000]])
    # features got the in-plane part right but height and tilt wrong
    t_bad = t_true @ _transform([0.002, -0.0015, 0.0], [0.0, 0.0, 0.0005])
    from roadtex.stereo.registration import refine_out_of_plane
    t_fix, info = refine_out_of_plane(src, dst, t_bad, max_distance_m=0.002)
    err_before = np.abs(apply(t_bad, src) - apply(t_true, src))[:, 2].max()
    err_after = np.abs(apply(t_fix, src) - apply(t_true, src))[:, 2].max()
    assert err_before > 1e-4 and err_after < 0.1 * err_before
    assert info["rms_after_mm"] < info["rms_before_mm"]


def test_dense_refinement_on_level_points_ignores_view_dependent_flank_errors():
    """Two views disagree on steep relief only: the level-point refinement is not pitched by it.

    A surface of level tops and 45 degree flanks; the source cloud reads every
    flank point 0.3 mm high on the far half and 0.3 mm low on the near half
    (a view-dependent bias that reverses with position, as a forward- and a
    backward-looking view give). Fitted on all points that bias pitches the
    link; on points within 5 degrees of level it does not.
    """
    from roadtex.stereo.registration import refine_out_of_plane

    rng = np.random.default_rng(8)
    xy = rng.uniform(-0.1, 0.1, (60000, 2))
    # Sawtooth of 20 mm period: level tops, 45-degree flanks, 3 mm deep.
    ph = np.mod(xy[:, 0], 0.02)
    z = np.clip(np.minimum(ph, 0.02 - ph) - 0.004, 0.0, 0.003)
    dst = np.column_stack([xy, z])
    src_true = dst[rng.permutation(dst.shape[0])[:30000]]
    steep = (src_true[:, 2] > 1e-5) & (src_true[:, 2] < 0.003 - 1e-5)
    src_true = src_true.copy()
    src_true[steep, 2] += 3e-4 * np.sign(src_true[steep, 0])
    t_true = np.eye(4)
    t_start = _transform([0.0, 0.0, 0.0], [0.0, 0.0, 0.0003])

    def pitch_after(slope):
        t, _ = refine_out_of_plane(src_true, dst, t_start, max_distance_m=0.002, max_slope_deg=slope,
                                   rng=np.random.default_rng(0))
        return abs(t[2, 0] - t_true[2, 0])

    assert pitch_after(None) > 5 * pitch_after(5.0)
    assert pitch_after(5.0) < 2e-5


def _crowned_edge_ramp():
    """A floor, an unmeasured ramp and a block whose edge crowns rise across the road.

    The block's edge levels are a level 40 mm plane plus one sett's crown of 6 mm
    over y 0.05-0.15 (half the road's width): a stiff plate rests on a straight
    line across them, not on each lane's own level. The floor falls 10 mm/m
    across, so each edge has its own line.
    """
    dx = 0.001
    x = np.arange(0, 1.0, dx)
    y = np.arange(-0.2, 0.2, dx)
    z = np.tile(np.interp(x, [0, 0.3, 0.6, 1.0], [0.0, 0.0, 0.04, 0.04])[:, None], (1, y.size))
    crown = 0.006 * np.clip(1 - np.abs(y - 0.1) / 0.05, 0, 1)
    z[x >= 0.6] += crown[None, :]
    z[x < 0.3] -= 0.01 * y[None, :]
    z[(x >= 0.3) & (x < 0.6)] = np.nan
    segments = [{"name": "approach", "x_start_m": 0.0, "x_end_m": 0.3, "surface": "floor"},
                {"name": "on_ramp", "x_start_m": 0.3, "x_end_m": 0.6, "surface": "ramp_plate"},
                {"name": "block", "x_start_m": 0.6, "x_end_m": 1.0, "surface": "granite_paving_replica"}]
    return RoadGrid(z, dx, dx, 0.0, -0.2), segments, x, y, crown


def test_ruled_ramp_plate_is_straight_across_where_lanes_copy_the_edge_crowns():
    g, segments, x, y, crown = _crowned_edge_ramp()
    ruled, rep = complete_ramps(g, segments, RampModel(plate="ruled"))
    lanes, _ = complete_ramps(g, segments, RampModel(plate="lanes"))
    top = np.searchsorted(x, 0.6) - 1  # the plate's last row, at the block's edge
    # Each lane's plate ends at its own edge level: the crown runs down the whole plate.
    np.testing.assert_allclose(lanes.z[top], 0.04 + crown, atol=3e-4)
    # The ruled plate's top edge is the least-squares line through the edge levels.
    slope, offset = np.polyfit(y, 0.04 + crown, 1)
    np.testing.assert_allclose(ruled.z[top], offset + slope * y, atol=3e-4)
    assert np.ptp(np.diff(ruled.z[top])) < 1e-9  # straight across
    bottom = np.searchsorted(x, 0.3)  # the plate's first row, at the floor's edge
    np.testing.assert_allclose(ruled.z[bottom], -0.01 * y, atol=2e-4)
    floor_slope, block_slope = rep[0]["edge_cross_slope_mm_per_m"]
    assert floor_slope == pytest.approx(-10.0, rel=1e-3) and block_slope == pytest.approx(slope * 1e3, rel=1e-3)
    assert rep[0]["plate"] == "ruled"
    with pytest.raises(ValueError, match="plate"):
        RampModel(plate="bent")


def test_ruled_ramp_plate_stays_within_the_measured_lanes_and_falls_back_to_lanes():
    g, segments, x, y, crown = _crowned_edge_ramp()
    z = g.z.copy()
    z[:, y > 0.15] = np.nan  # the rig saw the road's left part only
    ruled, rep = complete_ramps(RoadGrid(z, g.dx, g.dy, g.x0, g.y0), segments, RampModel(plate="ruled"))
    ramp = (x >= 0.3) & (x < 0.6)
    assert np.isnan(ruled.z[np.ix_(ramp, y > 0.15)]).all()  # no plate drawn where neither edge was seen
    assert np.isfinite(ruled.z[np.ix_(ramp, y <= 0.15)]).all()
    # An edge seen over 50 mm only: its cross slope would be a few lanes' guess, so lane by lane.
    z[:, y > -0.15] = np.nan
    lanes, rep = complete_ramps(RoadGrid(z, g.dx, g.dy, g.x0, g.y0), segments, RampModel(plate="ruled"))
    assert rep[0]["plate"] == "lanes" and rep[0]["edge_cross_slope_mm_per_m"] == [None, None]
    seen = y <= -0.15
    np.testing.assert_allclose(lanes.z[np.searchsorted(x, 0.3), seen], -0.01 * y[seen], atol=2e-4)


def test_a_stated_lean_is_the_plates_and_it_meets_a_leaning_edge_with_a_step():
    """The layout says the plate is level (a spirit level on it): both edge lines are level, at the
    lanes' mean edge heights, though the block's edge crowns lean them."""
    g, segments, x, y, crown = _crowned_edge_ramp()
    stated = [dict(s, cross_slope_m_per_m=0.0) if s["surface"] == "ramp_plate" else s for s in segments]
    out, rep = complete_ramps(g, stated, RampModel(plate="ruled"))
    top, bottom = np.searchsorted(x, 0.6) - 1, np.searchsorted(x, 0.3)
    np.testing.assert_allclose(out.z[top], np.mean(0.04 + crown), atol=3e-4)
    np.testing.assert_allclose(out.z[bottom], np.mean(-0.01 * y), atol=2e-4)
    assert rep[0]["cross_slope_stated"] and rep[0]["edge_cross_slope_mm_per_m"] == [0.0, 0.0]
    leaning = [dict(s, cross_slope_m_per_m=0.02) if s["surface"] == "ramp_plate" else s for s in segments]
    out, rep = complete_ramps(g, leaning, RampModel(plate="ruled"))
    assert np.allclose(np.diff(out.z[top]) / g.dy, 0.02) and rep[0]["edge_cross_slope_mm_per_m"] == [20.0, 20.0]
    _, rep = complete_ramps(g, segments, RampModel(plate="ruled"))
    assert not rep[0]["cross_slope_stated"]
