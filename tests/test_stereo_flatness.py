"""The rig's disparity bias from a flat reference plate (roadtex.stereo.flatness)."""

import json

import cv2
import numpy as np
import pytest

from roadtex.errors import InputError
from roadtex.stereo.correlate import Disparity
from roadtex.stereo.flatness import DisparityBias, bias_exponents, fit_disparity_bias

W, H = 640, 480
F_PX, BASELINE_M = 800.0, 0.12


@pytest.fixture(scope="module")
def rect():
    """A rectified rig: both cameras at f = 800 px, the right one 0.12 m along +x."""
    P1 = np.array([[F_PX, 0, 320.0, 0], [0, F_PX, 240.0, 0], [0, 0, 1, 0]])
    P2 = P1.copy()
    P2[0, 3] = -F_PX * BASELINE_M
    Q = np.array([[1, 0, 0, -320.0], [0, 1, 0, -240.0], [0, 0, 0, F_PX], [0, 0, 1 / BASELINE_M, 0]])
    return {"P1": P1, "P2": P2, "Q": Q, "image_size": (W, H)}


def plane_disparity(x, y, normal, distance_m):
    """Exact disparity of the plane n . X = c seen by the rig of ``rect``.

    A rectified pixel's ray is ((x - cx) / f, (y - cy) / f, 1) Z, so the plane is
    hit at Z = c / (n . ray) and d = f b / Z.
    """
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    ray = np.stack([(x - 320.0) / F_PX, (y - 240.0) / F_PX, np.ones_like(x)], axis=-1)
    z = distance_m / (ray @ n)
    return F_PX * BASELINE_M / z


def make_view(d, x, y, valid=None):
    valid = np.isfinite(d) if valid is None else valid
    zeros = np.zeros_like(d)
    return Disparity(x, y, np.where(valid, d, np.nan), zeros + 0.99, zeros + 20, zeros + 0.02, zeros + 1, valid,
                     np.zeros(d.shape, np.uint16), 17, 2, 5, 1.0)


def grid(step=4):
    return np.meshgrid(np.arange(10, W - 10, step, dtype=float), np.arange(10, H - 10, step, dtype=float))


def true_bias(x, y):
    u, v = (x - 319.5) / 319.5, (y - 239.5) / 239.5
    return 0.02 * u * u - 0.015 * v * v + 0.01 * u * v + 0.008 * u**3 * v


PLANES = [((0.0, 0.0, 1.0), 0.50), ((0.02, -0.01, 1.0), 0.49), ((-0.015, 0.02, 1.0), 0.51)]


def test_plane_disparity_is_affine_in_pixels():
    # The model's basis: a plane's disparity on a rectified pair has no curvature.
    x, y = grid(8)
    for n, c in PLANES:
        d = plane_disparity(x, y, n, c)
        a = np.column_stack([x.ravel(), y.ravel(), np.ones(x.size)])
        coef, *_ = np.linalg.lstsq(a, d.ravel(), rcond=None)
        assert np.abs(a @ coef - d.ravel()).max() < 1e-9


def test_exponents_of_the_bias():
    assert bias_exponents(2) == [(2, 0), (1, 1), (0, 2)]
    assert len(bias_exponents(4)) == 3 + 4 + 5
    with pytest.raises(ValueError, match="at least 2"):
        bias_exponents(1)


def test_recovers_a_known_bias_exactly(rect):
    x, y = grid()
    views = [make_view(plane_disparity(x, y, n, c) + true_bias(x, y), x, y) for n, c in PLANES]
    bias = fit_disparity_bias(views, (W, H), rect, degree=4)
    gx, gy = grid(16)
    np.testing.assert_allclose(bias(gx, gy), true_bias(gx, gy), atol=1e-9)
    # The corrected views are planes again.
    for view, (n, c) in zip(views, PLANES):
        np.testing.assert_allclose(bias.correct(view).disparity_px, plane_disparity(x, y, n, c), atol=1e-9)
    assert bias.report["plate_depth_m"] == pytest.approx(0.5, abs=0.02)
    assert bias.report["points_rejected"] == 0


def test_constant_and_linear_errors_are_left_to_the_planes(rect):
    # They are indistinguishable from the plate's pose and harmless to a chained road.
    x, y = grid()
    views = [make_view(plane_disparity(x, y, n, c) + 0.3 + 1e-4 * x - 2e-4 * y, x, y) for n, c in PLANES]
    bias = fit_disparity_bias(views, (W, H), rect, degree=3)
    assert np.abs(bias.coefficients_px).max() < 1e-9


def test_noise_and_outliers(rect):
    rng = np.random.default_rng(3)
    x, y = grid()
    views = []
    for n, c in PLANES:
        d = plane_disparity(x, y, n, c) + true_bias(x, y) + rng.normal(0, 0.02, x.shape)
        bad = rng.random(x.shape) < 0.01
        d[bad] += rng.choice([-2.0, 2.0], bad.sum())
        views.append(make_view(d, x, y))
    bias = fit_disparity_bias(views, (W, H), rect, degree=4)
    gx, gy = grid(16)
    # About 57,000 points of 0.02 px noise: the bias is found to about 1e-3 px everywhere.
    assert np.abs(bias(gx, gy) - true_bias(gx, gy)).max() < 2e-3
    assert bias.report["points_rejected"] >= 0.9 * 0.01 * x.size * 3
    for v in bias.report["views"]:
        assert v["rms_with_bias_px"] == pytest.approx(0.02, rel=0.1)
        assert v["rms_plane_only_px"] > v["rms_with_bias_px"]


def test_flatness_limit_in_pixels(rect):
    x, y = grid()
    views = [make_view(plane_disparity(x, y, n, c), x, y) for n, c in PLANES]
    bias = fit_disparity_bias(views, (W, H), rect, degree=2, flatness_m=3e-6)
    # d = f b / Z, so a depth change dZ is f b dZ / Z**2 of disparity.
    z = bias.report["plate_depth_m"]
    assert bias.report["flatness_limit_px"] == pytest.approx(F_PX * BASELINE_M * 3e-6 / z**2, rel=1e-9)
    assert not bias.report["resolved"]


def test_too_few_points_names_the_view(rect):
    x, y = grid(40)
    view = make_view(plane_disparity(x, y, *PLANES[0]), x, y)
    with pytest.raises(InputError, match="flat_000_left.png.*valid correlated points"):
        fit_disparity_bias([view], (W, H), rect, sources=["flat_000_left.png"])


def test_json_round_trip_and_checks(rect, tmp_path):
    x, y = grid()
    views = [make_view(plane_disparity(x, y, n, c) + true_bias(x, y), x, y) for n, c in PLANES]
    bias = fit_disparity_bias(views, (W, H), rect, degree=4)
    path = tmp_path / "bias.json"
    bias.to_json(path)
    back = DisparityBias.from_json(path)
    np.testing.assert_array_equal(back.coefficients_px, bias.coefficients_px)
    back.check_rectification(rect, path)
    other = dict(rect, P1=rect["P1"] * np.array([[1.001], [1], [1]]))
    with pytest.raises(InputError, match="rectification.P1"):
        back.check_rectification(other, path)
    doc = json.loads(path.read_text())
    doc["terms"] = doc["terms"][:-1]
    path.write_text(json.dumps(doc))
    with pytest.raises(InputError, match="terms"):
        DisparityBias.from_json(path)
    path.write_text("{}")
    with pytest.raises(InputError, match="format"):
        DisparityBias.from_json(path)
    with pytest.raises(InputError, match="not found"):
        DisparityBias.from_json(tmp_path / "missing.json")


def test_bias_of_a_miscalibrated_rig_is_found(rect):
    """End to end in geometry: a rig rectified with a wrong lens distortion sees a plate curved.

    The left camera really has k1 = -0.10; processing believes k1 = -0.1005.
    Where the rectification puts a point follows the believed lens, so the
    measured disparity of a plane carries a smooth error. The fit must model
    it: correcting leaves a plane to well below the error.
    """
    K = np.array([[F_PX, 0, 320.0], [0, F_PX, 240.0], [0, 0, 1]])
    d_true = np.array([-0.10, 0.03, 0, 0, 0])
    d_believed = np.array([-0.1005, 0.03, 0, 0, 0])
    x, y = grid()
    views = []
    for n, c in PLANES:
        d_plane = plane_disparity(x, y, n, c)
        # Rectified left pixel -> the raw pixel the true lens produced -> where the believed lens puts it.
        raw, _ = cv2.projectPoints(np.column_stack([(x.ravel() - 320) / F_PX, (y.ravel() - 240) / F_PX,
                                                    np.ones(x.size)]), np.zeros(3), np.zeros(3), K, d_true)
        und = cv2.undistortPoints(raw, K, d_believed, P=K).reshape(-1, 2)
        # Only the left camera is wrong, so the disparity changes by the x shift of the left point.
        err = (und[:, 0] - x.ravel()).reshape(x.shape)
        views.append(make_view(d_plane + err, x, y))
    bias = fit_disparity_bias(views, (W, H), rect, degree=4)
    before = max(np.ptp(v.disparity_px - plane_disparity(x, y, n, c)) for v, (n, c) in zip(views, PLANES))
    assert before > 0.05
    for v in bias.report["views"]:
        assert v["rms_with_bias_px"] < 0.1 * v["rms_plane_only_px"]


# --------------------------------------------------------------------------- rendered plate


def _calibration_of(rig, toe_error_rad=0.0):
    """A StereoCalibration holding the virtual rig's true parameters, optionally with a wrong
    toe-in (the right camera believed turned by ``toe_error_rad`` about its vertical axis)."""
    from roadtex.site.instruments.stereo_camera import rot_y, true_stereo_extrinsics
    from roadtex.stereo.calibration import StereoCalibration

    R, T = true_stereo_extrinsics(rig)
    R = rot_y(toe_error_rad) @ R
    K1, K2 = rig.left.K.copy(), rig.right.K.copy()
    tx = np.array([[0, -T[2], T[1]], [T[2], 0, -T[0]], [-T[1], T[0], 0]])
    E = tx @ R
    F = np.linalg.inv(K2).T @ E @ np.linalg.inv(K1)
    return StereoCalibration(K1=K1, D1=np.asarray(rig.left.dist, float), K2=K2, D2=np.asarray(rig.right.dist, float),
                             R=R, T=T, E=E, F=F, image_size=(rig.left.width, rig.left.height), rms_left_px=0.0,
                             rms_right_px=0.0, rms_stereo_px=0.0, used_views=(), per_view_rms_left_px=np.zeros(0),
                             per_view_rms_right_px=np.zeros(0))


def _systematic_rms(disp, d, cells=(12, 9)):
    """RMS over image cells of the cell-mean residual from the best plane: the smooth part of the
    error, with the correlation noise averaged away (about 200 points a cell)."""
    ok = disp.valid & np.isfinite(d)
    x, y, dd = disp.x_px[ok], disp.y_px[ok], d[ok]
    a = np.column_stack([x, y, np.ones(x.size)])
    coef, *_ = np.linalg.lstsq(a, dd, rcond=None)
    r = dd - a @ coef
    ix = np.minimum((x / (x.max() + 1) * cells[0]).astype(int), cells[0] - 1)
    iy = np.minimum((y / (y.max() + 1) * cells[1]).astype(int), cells[1] - 1)
    k = ix * cells[1] + iy
    n = np.bincount(k, minlength=cells[0] * cells[1])
    mean = np.bincount(k, r, minlength=n.size)[n > 50] / n[n > 50]
    return float(np.sqrt(np.mean(mean**2)))


@pytest.fixture(scope="module")
def plate_run(tmp_path_factory):
    import yaml

    from roadtex.site.instruments import stereo_acquisition as sa
    from tests.conftest import REPO

    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    st = dict(cfg["campaign"]["stereo_rig"], sensor_scale=0.5)
    st["flatness"] = dict(st["flatness"], views=4)
    out = tmp_path_factory.mktemp("plate")
    sa.write_flatness(st, cfg["seed"], out)
    truth = json.loads((out / "truth/stereo/flatness_plate.json").read_text())
    return sa.build_rig(st, cfg["seed"]), out / sa.FLATNESS_DIR / "pairs.csv", truth, cfg["stereo"]["correlation"]


def test_plate_views_are_speckled_and_unsaturated(plate_run):
    from roadtex.stereo.images import load_gray, read_pairs_csv

    _, pairs_csv, truth, _ = plate_run
    assert abs(truth["bow_m"]) <= 3e-6
    for p in read_pairs_csv(pairs_csv):
        img = load_gray(p.left)
        assert img.std() > 30 and np.mean(img >= 255) < 0.001 and np.mean(img <= 0) < 0.001


def test_wrong_toe_in_is_corrected_on_a_plate_view_left_out_of_the_fit(plate_run):
    """A toe-in believed 0.4 mrad off bends a plane's disparity (the shift of a turned camera
    grows with the square of the image position); the bias fitted on three plate views takes
    that bend out of the fourth, to the level of the true calibration."""
    from roadtex.stereo.calibration import rectify
    from roadtex.stereo.reconstruct import correlate_pair
    from roadtex.stereo.images import read_pairs_csv

    rig, pairs_csv, _, corr = plate_run
    pairs = read_pairs_csv(pairs_csv)
    figures = {}
    for label, err in (("true", 0.0), ("wrong", 4e-4)):
        calib = _calibration_of(rig, err)
        rect = rectify(calib, 0.0, zero_disparity=False)
        views = [correlate_pair(p.left, p.right, calib, rect, corr) for p in pairs]
        bias = fit_disparity_bias(views[:3], rect["image_size"], rect, degree=4)
        held = views[3]
        figures[label] = (_systematic_rms(held, held.disparity_px), _systematic_rms(held, bias.correct(held).disparity_px))
    raw_true, corrected_true = figures["true"]
    raw_wrong, corrected_wrong = figures["wrong"]
    assert raw_wrong > 2 * raw_true
    # Measured: 0.0051 px (true), 0.0127 px (wrong), 0.0053 px (wrong, corrected).
    assert corrected_wrong < 1.3 * raw_true
