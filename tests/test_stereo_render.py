"""The virtual stereo rig: camera model against OpenCV, calibration images OpenCV can use,
road images with texture where the thesis had it (stones) and none where it had none (ramps)."""

import json

import cv2
import numpy as np
import pytest
import yaml
from scipy import ndimage

from roadtex.site.albedo import AlbedoParams, SurfaceAlbedo, value_noise, value_noise_grid
from roadtex.site.instruments.stereo_camera import (
    Camera, CameraSpec, StereoRig, rig_pose_over_road, true_stereo_extrinsics)
from roadtex.site.instruments.stereo_render import (
    CircleGridBoard, RenderParams, calibration_board_poses, field_length_m, odometry, render_calibration_view,
    render_road_pair, render_road_view, road_pair_poses)
from roadtex.site.sections import JOINT, RAMP, STONE, build_site
from tests.conftest import REPO

CFG = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
SITE = CFG["campaign"]
N_CAL_VIEWS = 12
# Local contrast is judged on 31 x 31 windows, the largest subset the thesis used.
WINDOW_PX = 31


@pytest.fixture(scope="module")
def site():
    return build_site(SITE, CFG["seed"])


@pytest.fixture(scope="module")
def rig():
    return StereoRig.create(np.random.default_rng(11))


@pytest.fixture(scope="module")
def calibration(rig):
    board = CircleGridBoard()
    rng = np.random.default_rng(12)
    poses = calibration_board_poses(rig, N_CAL_VIEWS, rng, board)
    images = {side: [render_calibration_view(cam, pose, board, rng) for pose in poses]
              for side, cam in (("left", rig.left), ("right", rig.right))}
    return board, poses, images


def _local_std(img: np.ndarray, size: int = WINDOW_PX) -> np.ndarray:
    f = img.astype(np.float64)
    m = ndimage.uniform_filter(f, size)
    return np.sqrt(np.maximum(ndimage.uniform_filter(f * f, size) - m * m, 0.0))


def _ramp_pose(section, rig):
    x = 0.5 * (section.x_on + section.x_block)
    z = float(section.heights(np.array([x]), np.array([0.0]), 1e-3)[0])
    return rig_pose_over_road(x, 0.0, z + rig.mount_height_m)


@pytest.fixture(scope="module")
def paving_view(site, rig):
    track = site["qc_track"]
    left, _ = rig.cameras_at(rig_pose_over_road(2.0, 0.01, 0.5, 0.01, 0.005, -0.004))
    img, truth = render_road_view(left, track, np.random.default_rng(3), return_truth=True)
    return left, img, truth


@pytest.fixture(scope="module")
def ramp_view(site, rig):
    block = site["trailer_block"]
    left, _ = rig.cameras_at(_ramp_pose(block, rig))
    img, truth = render_road_view(left, block, np.random.default_rng(4), return_truth=True)
    return left, img, truth


# --------------------------------------------------------------------------- camera model


def test_projection_matches_opencv(rig):
    rng = np.random.default_rng(0)
    pose = rig_pose_over_road(1.3, -0.02, 0.52, 0.02, -0.01, 0.015)
    X = np.column_stack([rng.uniform(1.1, 1.5, 2000), rng.uniform(-0.2, 0.2, 2000), rng.uniform(-0.03, 0.06, 2000)])
    for cam in rig.cameras_at(pose):
        u, v = cam.project(X)
        rvec, _ = cv2.Rodrigues(cam.R_cw)
        ref, _ = cv2.projectPoints(X.reshape(-1, 1, 3), rvec, cam.t_cw, cam.K, cam.dist)
        ref = ref.reshape(-1, 2)
        assert np.max(np.abs(ref[:, 0] - u)) < 1e-6
        assert np.max(np.abs(ref[:, 1] - v)) < 1e-6


def test_pixel_rays_invert_projection(rig):
    cam = rig.cameras_at(rig_pose_over_road(0.7, 0.0, 0.5, 0.01, 0.02, 0.0))[1]
    u, v = np.meshgrid(np.linspace(0, cam.width - 1, 41), np.linspace(0, cam.height - 1, 31))
    o, d = cam.pixel_rays(u, v)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(o, np.broadcast_to(cam.t_wc, o.shape))
    for s in (0.3, 0.5, 2.0):
        pu, pv = cam.project(o + s * d)
        assert np.max(np.hypot(pu - u, pv - v)) < 1e-3


def test_manufactured_cameras_scatter_within_tolerances():
    spec = CameraSpec()
    rng = np.random.default_rng(5)
    cams = [Camera.manufactured(rng, spec) for _ in range(50)]
    K0 = spec.nominal_K()
    f = np.array([c.K[0, 0] for c in cams])
    pp = np.array([c.K[:2, 2] for c in cams])
    k1 = np.array([c.dist[0] for c in cams])
    assert K0[0, 0] == pytest.approx(1600.0)
    assert np.all(np.abs(f / K0[0, 0] - 1) <= spec.focal_tolerance)
    assert np.all(np.abs(pp - K0[:2, 2]) <= spec.principal_tolerance_px)
    assert np.all(np.abs(k1 / spec.dist[0] - 1) <= spec.distortion_tolerance)
    # Calibration must have something to find: the cameras really differ.
    assert f.std() > 3.0 and pp.std(axis=0).min() > 2.0


def test_stereo_extrinsics_follow_opencv_convention(rig):
    R, T = true_stereo_extrinsics(rig)
    L, Rc = rig.cameras_at(rig_pose_over_road(2.0, 0.0, 0.5))
    X = np.random.default_rng(1).uniform([1.8, -0.2, -0.02], [2.2, 0.2, 0.02], (100, 3))
    np.testing.assert_allclose(L.to_camera(X) @ R.T + T, Rc.to_camera(X), atol=1e-12)
    assert np.linalg.norm(T) == pytest.approx(rig.baseline_m)
    assert T[0] < 0  # the right camera sits on the left camera's +x side
    # The optical axes cross at the mounting height below the rig origin.
    for cam in (rig.left, rig.right):
        axis = cam.R_wc[:, 2]
        s = rig.mount_height_m / axis[2]
        np.testing.assert_allclose(cam.t_wc + s * axis, [0.0, 0.0, rig.mount_height_m], atol=1e-12)
    d = json.loads(rig.to_json())
    np.testing.assert_allclose(d["R"], R)
    np.testing.assert_allclose(d["left"]["K"], rig.left.K)
    assert d["baseline_m"] == pytest.approx(0.12)


def test_rig_looks_down_with_image_x_across_track():
    rig = StereoRig.create()
    left, right = rig.cameras_at(rig_pose_over_road(1.0, 0.0, 0.5))
    for cam in (left, right):
        u0, v0 = cam.project(np.array([1.0, 0.0, 0.0]))
        assert abs(u0 - cam.K[0, 2]) < 5 and abs(v0 - cam.K[1, 2]) < 5
        u_right, _ = cam.project(np.array([1.0, -0.1, 0.0]))  # road right (y < 0): image right
        _, v_ahead = cam.project(np.array([1.1, 0.0, 0.0]))  # ahead (x > 0): image top
        assert u_right > u0 + 250 and v_ahead < v0 - 250
    # The long side of the field spans about 405 mm of road width (a little more: toe-in
    # and barrel distortion widen it).
    o, d = left.pixel_rays(np.array([0.0, left.width - 1.0]), np.array([481.5, 481.5]))
    y = o[:, 1] + (0.0 - o[:, 2]) / d[:, 2] * d[:, 1]
    assert abs(y[0] - y[1]) == pytest.approx(0.405, abs=0.02)


# --------------------------------------------------------------------------- calibration images


def test_board_object_points_follow_opencv_layout():
    board = CircleGridBoard()
    obj = board.object_points()
    assert board.pattern_size == (4, 11) and obj.shape == (44, 3)
    s = board.spacing_m
    for i, j in [(0, 0), (0, 1), (1, 0), (2, 3), (10, 3)]:
        idx = i * 4 + j
        np.testing.assert_allclose(obj[idx], [(2 * j + i % 2) * s, i * s, 0.0])
    assert board.classify(np.array([0.0, s]), np.array([0.0, 0.0])).tolist() == [2, 1]


def test_circle_grid_found_in_every_view_in_object_point_order(rig, calibration):
    board, poses, images = calibration
    assert len(poses) >= 12
    tilts = [np.degrees(np.arccos(abs(R[2, 2]))) for R, _ in poses]
    assert max(tilts) > 25  # varied views, not all fronto-parallel
    obj = board.object_points()
    errors = []
    for side, cam in (("left", rig.left), ("right", rig.right)):
        for (R, t), img in zip(poses, images[side]):
            found, centres = cv2.findCirclesGrid(img, board.pattern_size, flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
            assert found, f"{side} view not detected"
            u, v = cam.project(obj @ R.T + t)
            c = centres.reshape(-1, 2)
            errors.append(np.hypot(c[:, 0] - u, c[:, 1] - v))
    errors = np.concatenate(errors)
    assert np.median(errors) < 0.1
    assert errors.max() < 0.25


def test_calibrate_camera_recovers_true_intrinsics(rig, calibration):
    board, poses, images = calibration
    cam = rig.left
    obj = board.object_points().astype(np.float32)
    pts = []
    for img in images["left"]:
        found, c = cv2.findCirclesGrid(img, board.pattern_size, flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
        assert found
        pts.append(c.reshape(-1, 1, 2).astype(np.float32))
    rms, K, dist, _, _ = cv2.calibrateCamera([obj] * len(pts), pts, cam.size, None, None)
    assert rms < 0.3
    assert K[0, 0] / cam.K[0, 0] == pytest.approx(1.0, abs=0.005)
    assert K[1, 1] / cam.K[1, 1] == pytest.approx(1.0, abs=0.005)
    assert np.hypot(*(K[:2, 2] - cam.K[:2, 2])) < 2.0
    assert dist.ravel()[0] == pytest.approx(cam.dist[0], abs=0.02)


# --------------------------------------------------------------------------- road images


def test_paving_view_has_speckle_on_stones(paving_view):
    _, img, truth = paving_view
    stone = truth.labels == STONE
    assert stone.mean() > 0.5 and (truth.labels == JOINT).any()
    sd = _local_std(img)
    assert np.mean(sd[stone] > 12.0) > 0.9
    # Exposure sits inside the 8-bit range: texture is not clipped away.
    assert np.mean(img == 255) < 0.001 and np.mean(img == 0) < 0.001


def test_ramp_plate_view_has_no_texture(ramp_view):
    _, img, truth = ramp_view
    ramp = truth.labels == RAMP
    assert ramp.mean() > 0.95
    sd = _local_std(img)
    # What is left is sensor noise (about 1 % of full scale, ~3 grey levels).
    assert np.mean(sd[ramp] < 4.5) > 0.9
    assert img[ramp].mean() > 100  # not dark: lit, just featureless


def test_road_view_hits_lie_on_the_surface_and_reproject(site, paving_view):
    cam, _, truth = paving_view
    track = site["qc_track"]
    ok = (truth.labels == STONE) & (truth.residual < 1e-6)
    assert ok.mean() > 0.5
    rows, cols = np.nonzero(ok)
    pick = np.random.default_rng(0).choice(rows.size, 3000, replace=False)
    r, c = rows[pick], cols[pick]
    x, y, z = truth.x[r, c], truth.y[r, c], truth.z[r, c]
    dz = z - track.heights(x, y, RenderParams().grid_step_m)
    assert np.median(np.abs(dz)) < 3e-5 and np.percentile(np.abs(dz), 95) < 1.5e-4
    u, v = cam.project(np.column_stack([x, y, z]))
    assert np.median(np.hypot(u - c, v - r)) < 0.02


def test_renders_are_deterministic(site, rig, ramp_view, calibration):
    cam, img, _ = ramp_view
    block = site["trailer_block"]
    again = render_road_view(cam, block, np.random.default_rng(4))
    np.testing.assert_array_equal(again, img)
    other = render_road_view(cam, block, np.random.default_rng(5))
    assert np.any(other != img)
    board, poses, _ = calibration
    a = render_calibration_view(rig.right, poses[0], board, np.random.default_rng(9))
    b = render_calibration_view(rig.right, poses[0], board, np.random.default_rng(9))
    np.testing.assert_array_equal(a, b)
    first = calibration_board_poses(rig, 2, np.random.default_rng(13), board)
    again = calibration_board_poses(rig, 2, np.random.default_rng(13), board)
    for (Ra, ta), (Rb, tb) in zip(again, first):
        np.testing.assert_array_equal(Ra, Rb)
        np.testing.assert_array_equal(ta, tb)


# --------------------------------------------------------------------------- albedo


def test_albedo_grid_equals_points_and_materials_differ():
    albedo = SurfaceAlbedo(AlbedoParams(), seed=7)
    x1d = 1.0 + np.arange(400) * 0.25e-3
    y1d = -0.05 + np.arange(300) * 0.25e-3
    xx, yy = np.meshgrid(x1d, y1d, indexing="ij")
    np.testing.assert_array_equal(value_noise_grid(x1d, y1d, 0.7e-3, 3), value_noise(xx, yy, 0.7e-3, 3))
    labels = np.where(xx < 1.05, STONE, np.where(yy < 0.0, JOINT, RAMP))
    sett = np.where(labels == STONE, (yy > -0.01).astype(int) + 10, -1)
    grid = albedo.reflectance_grid(x1d, y1d, labels, sett)
    np.testing.assert_array_equal(grid, albedo.reflectance(xx, yy, labels, sett))
    assert grid.min() >= 0 and grid.max() <= 1
    stone, joint, ramp = grid[labels == STONE], grid[labels == JOINT], grid[labels == RAMP]
    assert stone.std() > 0.08  # strong granular speckle
    assert joint.mean() < stone.mean()
    assert (ramp.max() - ramp.min()) / ramp.mean() < 0.01  # painted plate: under 1 % variation
    lo, hi = AlbedoParams().sett_base_range
    base = albedo.sett_base(np.arange(1000))
    assert base.min() >= lo and base.max() <= hi and base.std() > 0.05
    assert np.any(SurfaceAlbedo(seed=8).reflectance_grid(x1d, y1d, labels, sett) != grid)


# --------------------------------------------------------------------------- acquisition


def test_road_pair_poses_overlap_and_odometry(site, rig):
    track = site["qc_track"]
    field = field_length_m(rig)
    assert field == pytest.approx(0.30, abs=0.01)
    poses = road_pair_poses(track, rig, overlap=0.5, rng=np.random.default_rng(2))
    x = np.array([p.x_along_m for p in poses])
    steps = np.diff(x)
    assert np.all(np.abs(steps - 0.5 * field) < 0.03)
    assert x[0] - 0.5 * field > -0.03 and x[-1] + 0.5 * field < track.length_m + 0.03
    assert len(poses) == pytest.approx((track.length_m - field) / (0.5 * field) + 1, abs=1)
    heights = np.array([p.height_m for p in poses])
    assert np.all(np.abs(heights - rig.mount_height_m) < 0.03)
    assert np.std([p.yaw_rad for p in poses]) > 0  # the trailer bounces
    exact = odometry(poses, np.random.default_rng(0), scale_error_sd=0.0, noise_sd_m=0.0)
    np.testing.assert_allclose(exact, x - x[0], atol=1e-12)
    rep = odometry(poses, np.random.default_rng(0))
    assert rep[0] == 0.0 and np.all(np.diff(rep) > 0)
    assert abs(rep[-1] / (x[-1] - x[0]) - 1) < 0.05 and np.any(rep != exact)
    # Over the trailer block the rig rides up with the surface.
    block = site["trailer_block"]
    up = road_pair_poses(block, rig, rng=None)
    on_block = [p for p in up if block.x_block + 0.15 < p.x_along_m < block.x_off - 0.15]
    assert on_block and all(p.height_m > block.block_height_m + 0.45 for p in on_block)


def test_pair_shares_one_surface(site, rig):
    # One surface evaluation serves both cameras; the pair sees the same place.
    block = site["trailer_block"]
    pose = _ramp_pose(block, rig)
    left, right, tl, tr = render_road_pair(rig, pose, block, np.random.default_rng(1),
                                           RenderParams(supersample=1), return_truth=True)
    assert left.shape == right.shape == (964, 1296)
    # The centre of both images looks at nearly the same road point (axes converge at 0.5 m).
    assert abs(tl.x[482, 648] - tr.x[482, 648]) < 0.01 and abs(tl.y[482, 648] - tr.y[482, 648]) < 0.01
