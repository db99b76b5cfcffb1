"""Stereo calibration: real OpenCV chessboard pairs, a rendered circle-grid rig, and bad input."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest

from roadtex.errors import InputError
from roadtex.stereo.calibration import (StereoCalibration, _right_handed, calibrate_stereo, detect_pattern,
                                        object_points, rectify, rectify_pair)
from roadtex.stereo.images import load_gray, load_pair, read_pairs_csv

REAL_STEREO = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "opencv_stereo"
REAL_IDS = [f"{n:02d}" for n in range(1, 15) if n != 10]
CHESSBOARD = {"type": "chessboard", "rows": 6, "cols": 9, "square_mm": 1.0}
# Plain OpenCV on the real pairs, from the project's stereo note.
NOTE_MONO_RMS_PX = (0.41, 0.46)

# Synthetic rig: a machine-vision pair looking at a 4 x 11 asymmetric circle board.
SYN_SIZE = (1296, 964)
SYN_F_PX = 1600.0
SYN_BASELINE_M = 0.12
CIRCLES = {"type": "asymmetric_circles", "rows": 4, "cols": 11, "spacing_mm": 25.0}
CIRCLE_RADIUS_FRACTION = 0.3      # circle radius / spacing
BOARD_MARGIN_FRACTION = 1.0       # white border around the outer circle centres / spacing
GREY_BACKGROUND, GREY_BOARD, GREY_INK = 110.0, 220.0, 30.0
NOISE_GREY = 1.0
SYN_VIEWS = 14
BOARD_TILT_RAD, BOARD_SPIN_RAD = 0.6, 0.35            # largest tilt about x/y and turn about the normal
BOARD_SPREAD_M = (0.17, 0.13)                         # board centre range about the rig's mid-line
BOARD_DEPTH_M = (0.65, 0.9)
IMAGE_MARGIN_PX = 40                                  # circle centres stay this far inside both images


# --------------------------------------------------------------------------- helpers


def _write_pairs(tmp_path: Path, rows: list[tuple[str, Path | str, Path | str]], name="pairs.csv") -> Path:
    csv_path = tmp_path / name
    csv_path.write_text("pair_id,left,right\n" + "".join(f"{i},{a},{b}\n" for i, a, b in rows))
    return csv_path


@pytest.fixture(scope="module")
def real_dir() -> Path:
    if not all((REAL_STEREO / f"{side}{n}.jpg").is_file() for n in REAL_IDS for side in ("left", "right")):
        pytest.skip(f"OpenCV stereo sample pairs not found in {REAL_STEREO} "
                    "(the project's shared/ folder must sit beside the clone)")
    return REAL_STEREO


@pytest.fixture(scope="module")
def real_calib(real_dir, tmp_path_factory) -> tuple[StereoCalibration, Path]:
    tmp = tmp_path_factory.mktemp("real")
    csv_path = _write_pairs(tmp, [(n, real_dir / f"left{n}.jpg", real_dir / f"right{n}.jpg") for n in REAL_IDS])
    return calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD), csv_path


def _plain_opencv(real_dir: Path):
    """Tutorial OpenCV: 11 x 11 half-window corners, calibrateCamera each, stereoCalibrate defaults."""
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)
    obj = np.zeros((54, 3), np.float32)
    obj[:, :2] = np.mgrid[0:9, 0:6].T.reshape(-1, 2)
    pts = {"left": [], "right": []}
    for n in REAL_IDS:
        for side in pts:
            gray = cv2.imread(str(real_dir / f"{side}{n}.jpg"), cv2.IMREAD_GRAYSCALE)
            found, corners = cv2.findChessboardCorners(gray, (9, 6))
            assert found
            pts[side].append(cv2.cornerSubPix(gray, corners, (11, 11), (-1, -1), crit))
    objs = [obj] * len(REAL_IDS)
    rms1, K1, D1, _, _ = cv2.calibrateCamera(objs, pts["left"], (640, 480), None, None)
    rms2, K2, D2, _, _ = cv2.calibrateCamera(objs, pts["right"], (640, 480), None, None)
    rms, *_, T, _, _ = cv2.stereoCalibrate(objs, pts["left"], pts["right"], K1, D1, K2, D2, (640, 480))
    return rms1, rms2, rms, K1, K2, float(np.linalg.norm(T))


# --------------------------------------------------------------------------- real data


def test_real_chessboard_is_9_by_6_inner_corners_in_object_point_order(real_dir):
    gray = load_gray(real_dir / "left01.jpg")
    pts = detect_pattern(gray, CHESSBOARD)
    assert pts is not None and pts.shape == (54, 2) and pts.dtype == np.float32
    obj = object_points(CHESSBOARD)
    np.testing.assert_allclose(obj[:10, :2] * 1000, [[j, 0] for j in range(9)] + [[0, 1]])
    # Neighbours along a detected row are one square apart, as object points say.
    H, _ = cv2.findHomography(obj[:, :2], pts)
    mapped = cv2.perspectiveTransform(obj[None, :, :2], H)[0]
    assert np.sqrt(np.mean(np.sum((mapped - pts) ** 2, axis=1))) < 1.5
    assert detect_pattern(gray, {**CHESSBOARD, "rows": 7}) is None


def test_real_pairs_match_plain_opencv(real_dir, real_calib):
    calib, _ = real_calib
    rms1, rms2, rms, K1, K2, baseline = _plain_opencv(real_dir)
    # The data and the plain pipeline reproduce the note's reference figures.
    assert rms1 == pytest.approx(NOTE_MONO_RMS_PX[0], abs=0.1)
    assert rms2 == pytest.approx(NOTE_MONO_RMS_PX[1], abs=0.1)
    assert calib.used_views == tuple(REAL_IDS) and calib.skipped_views == ()
    assert calib.image_size == (640, 480)
    # Ours caps the corner window at the corner spacing, which plain OpenCV's
    # 23 x 23 window overruns on the distant boards (0.41 -> 0.18 px here).
    assert calib.rms_left_px < 0.75 * rms1 and calib.rms_right_px < 0.75 * rms2
    assert 0.1 < calib.rms_left_px < NOTE_MONO_RMS_PX[0] + 0.1
    assert 0.1 < calib.rms_right_px < NOTE_MONO_RMS_PX[1] + 0.1
    assert calib.rms_stereo_px < 0.6
    # square_mm = 1 puts lengths in millimetres per square unit.
    assert calib.baseline_m * 1000 == pytest.approx(baseline, rel=0.02)
    assert calib.K1[0, 0] == pytest.approx(K1[0, 0], rel=0.02)
    assert calib.K2[0, 0] == pytest.approx(K2[0, 0], rel=0.02)
    # The right camera sits to the right: X_right = R X_left + T gives T_x < 0.
    assert calib.T[0] < 0 and abs(calib.T[0]) > 0.99 * calib.baseline_m


def test_per_view_errors_recombine_to_the_stereo_rms(real_calib):
    calib, _ = real_calib
    per_view = np.r_[calib.per_view_rms_left_px, calib.per_view_rms_right_px]
    assert per_view.shape == (2 * len(REAL_IDS),)
    # Every view has the same point count, so the per-view RMS values combine
    # to OpenCV's overall figure only if they were computed from the same model.
    assert np.sqrt(np.mean(per_view ** 2)) == pytest.approx(calib.rms_stereo_px, rel=1e-3)
    assert calib.rms_stereo_px <= calib.rms_stereo_fixed_px + 1e-9


def test_rectified_real_pair_has_row_aligned_corners(real_dir, real_calib):
    calib, _ = real_calib
    rect = rectify(calib)
    assert rect["map1x"].dtype == np.float32 and rect["map1x"].shape == (480, 640)
    left, right = load_pair(real_dir / "left03.jpg", real_dir / "right03.jpg")
    rl, rr = rectify_pair(left, right, rect)
    assert rl.dtype == np.float32
    # Rectified corners from the undistorted detections, mapped by R1/P1 and R2/P2.
    pl = cv2.undistortPoints(detect_pattern(left, CHESSBOARD)[:, None], calib.K1, calib.D1, R=rect["R1"], P=rect["P1"])
    pr = cv2.undistortPoints(detect_pattern(right, CHESSBOARD)[:, None], calib.K2, calib.D2, R=rect["R2"], P=rect["P2"])
    dy = (pl - pr)[:, 0, 1]
    assert np.sqrt(np.mean(dy ** 2)) < 0.5
    # The resampled images show the same corners where the maps put them.
    found, corners = cv2.findChessboardCorners(np.nan_to_num(rl).clip(0, 255).astype(np.uint8), (9, 6))
    assert found
    assert np.abs(np.sort(corners.reshape(-1, 2)[:, 1]) - np.sort(pl[:, 0, 1])).max() < 1.5
    # Q turns disparity into depth: Z = f b / d with b in the calibration's units.
    f = rect["P1"][0, 0]
    assert -rect["P2"][0, 3] / f == pytest.approx(calib.baseline_m, rel=1e-6)


# --------------------------------------------------------------------------- synthetic circle grid


def _rig():
    w, h = SYN_SIZE
    K1 = np.array([[SYN_F_PX, 0, w / 2 - 3.5], [0, SYN_F_PX, h / 2 + 2.5], [0, 0, 1]])
    K2 = np.array([[SYN_F_PX * 1.002, 0, w / 2 + 4.0], [0, SYN_F_PX * 1.002, h / 2 - 3.0], [0, 0, 1]])
    D1 = np.array([-0.08, 0.05, 0.0, 0.0, 0.0])
    D2 = np.array([-0.07, 0.04, 0.0, 0.0, 0.0])
    R = cv2.Rodrigues(np.array([0.002, -0.03, 0.001]))[0]        # slight toe-in
    T = -R @ np.array([SYN_BASELINE_M, 0.0, 0.0])                # right centre at +b along x
    return (K1, D1), (K2, D2), R, T


def _rays(K, D):
    """Undistorted normalised image coordinates of every pixel centre."""
    w, h = SYN_SIZE
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
    pts = cv2.undistortPoints(np.stack([u.ravel(), v.ravel()], 1)[:, None], K, D, criteria=criteria)
    return pts.reshape(h, w, 2)


def _render(rays, K, D, rot, t, rng):
    """Board image by inverse mapping: each pixel's ray meets the board plane.

    Edges get an analytic one-pixel ramp (signed distance to the circle over
    the pixel footprint on the board), which keeps blob centroids unbiased.
    """
    s = CIRCLES["spacing_mm"] / 1000
    per_row, n_rows = CIRCLES["rows"], CIRCLES["cols"]
    margin = BOARD_MARGIN_FRACTION * s
    x0, x1, y0, y1 = -margin, (2 * per_row - 1) * s + margin, -margin, (n_rows - 1) * s + margin
    corners = np.array([[x0, y0, 0], [x1, y0, 0], [x1, y1, 0], [x0, y1, 0]])
    proj, _ = cv2.projectPoints(corners, cv2.Rodrigues(rot)[0], t, K, D)
    w, h = SYN_SIZE
    (ua, va), (ub, vb) = np.floor(proj[:, 0].min(0)).astype(int) - 3, np.ceil(proj[:, 0].max(0)).astype(int) + 3
    ua, va, ub, vb = max(ua, 0), max(va, 0), min(ub, w), min(vb, h)
    img = np.full((h, w), GREY_BACKGROUND)
    x, y = rays[va:vb, ua:ub, 0], rays[va:vb, ua:ub, 1]
    hinv = np.linalg.inv(np.column_stack([rot[:, 0], rot[:, 1], t]))
    den = hinv[2, 0] * x + hinv[2, 1] * y + hinv[2, 2]
    bx = (hinv[0, 0] * x + hinv[0, 1] * y + hinv[0, 2]) / den
    by = (hinv[1, 0] * x + hinv[1, 1] * y + hinv[1, 2]) / den
    gx, gy = np.gradient(bx), np.gradient(by)
    footprint = np.sqrt(np.abs(gx[1] * gy[0] - gx[0] * gy[1]))
    # Circle centres (a s, b s) have a = b mod 2: a square lattice on the
    # diagonals, so rounding in that basis finds the nearest centre.
    a, b = bx / s, by / s
    m, n = np.rint((a + b) / 2), np.rint((a - b) / 2)
    ca, cb = m + n, m - n
    i, j = cb, (ca - np.mod(cb, 2)) / 2
    inside_grid = (i >= 0) & (i < n_rows) & (j >= 0) & (j < per_row)
    dist = np.hypot(a - ca, b - cb) * s
    paper = np.clip(0.5 + (dist - CIRCLE_RADIUS_FRACTION * s) / footprint, 0.0, 1.0)
    paper = np.where(inside_grid, paper, 1.0)
    board = GREY_INK + (GREY_BOARD - GREY_INK) * paper
    on_board = (bx > x0) & (bx < x1) & (by > y0) & (by < y1) & (den > 0)
    img[va:vb, ua:ub] = np.where(on_board, board, GREY_BACKGROUND)
    img += rng.normal(0.0, NOISE_GREY, img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


def _board_poses(rig, rng, n):
    (K1, D1), (K2, D2), R, T = rig
    s = CIRCLES["spacing_mm"] / 1000
    obj = object_points(CIRCLES).astype(np.float64)
    centre = np.array([3.5 * s, 5 * s, 0.0])
    poses = []
    while len(poses) < n:
        angles = rng.uniform(-1, 1, 3) * [BOARD_TILT_RAD, BOARD_TILT_RAD, BOARD_SPIN_RAD]
        rot = cv2.Rodrigues(angles)[0]
        spread = rng.uniform(-1, 1, 2) * BOARD_SPREAD_M
        pos = np.array([SYN_BASELINE_M / 2 + spread[0], spread[1], rng.uniform(*BOARD_DEPTH_M)])
        t = pos - rot @ centre
        ok = True
        for K, D, rc, tc in ((K1, D1, rot, t), (K2, D2, R @ rot, R @ t + T)):
            proj, _ = cv2.projectPoints(obj, cv2.Rodrigues(rc)[0], tc, K, D)
            lo, hi = proj[:, 0].min(0), proj[:, 0].max(0)
            ok &= bool(np.all(lo > IMAGE_MARGIN_PX) and np.all(hi < np.array(SYN_SIZE) - IMAGE_MARGIN_PX))
        if ok:
            poses.append((rot, t))
    return poses


@pytest.fixture(scope="module")
def synthetic_views(tmp_path_factory):
    rng = np.random.default_rng(20240611)
    rig = _rig()
    (K1, D1), (K2, D2), R, T = rig
    rays1, rays2 = _rays(K1, D1), _rays(K2, D2)
    tmp = tmp_path_factory.mktemp("synthetic")
    rows, truth = [], []
    for k, (rot, t) in enumerate(_board_poses(rig, rng, SYN_VIEWS)):
        left, right = tmp / f"L{k:02d}.png", tmp / f"R{k:02d}.png"
        cv2.imwrite(str(left), _render(rays1, K1, D1, rot, t, rng))
        cv2.imwrite(str(right), _render(rays2, K2, D2, R @ rot, R @ t + T, rng))
        rows.append((f"v{k:02d}", left.name, right.name))
        truth.append((rot, t))
    return _write_pairs(tmp, rows), rig, truth


def test_circle_detection_order_matches_object_points(synthetic_views):
    csv_path, rig, poses = synthetic_views
    (K1, D1), _, _, _ = rig
    obj = object_points(CIRCLES).astype(np.float64)
    s = CIRCLES["spacing_mm"] / 1000
    # Spacing is half the in-row pitch: neighbours in a row are 2 s apart.
    np.testing.assert_allclose(obj[1] - obj[0], [2 * s, 0, 0], atol=1e-9)
    np.testing.assert_allclose(obj[CIRCLES["rows"]] - obj[0], [s, s, 0], atol=1e-9)
    errors = []
    for (pair_id, left, _), (rot, t) in zip(read_pairs_csv(csv_path), poses):
        found = detect_pattern(load_gray(left), CIRCLES)
        assert found is not None, pair_id
        proj, _ = cv2.projectPoints(obj, cv2.Rodrigues(rot)[0], t, K1, D1)
        errors.append(np.abs(found - proj[:, 0]).max())
    assert max(errors) < 0.3


def test_circle_detector_scales_with_image_size(synthetic_views):
    csv_path, _, _ = synthetic_views
    gray = load_gray(read_pairs_csv(csv_path)[0].left)
    found = detect_pattern(gray, CIRCLES)
    (u0, v0), (u1, v1) = found.min(0).astype(int) - 60, found.max(0).astype(int) + 60
    # A close-up: circles of about 200 px radius, 4 times those of the view.
    big = cv2.resize(gray[v0:v1, u0:u1], None, fx=4.0, fy=4.0, interpolation=cv2.INTER_CUBIC)
    # OpenCV's default blob detector drops blobs above 5000 px; ours keeps them.
    assert not cv2.findCirclesGrid(big, (4, 11), flags=cv2.CALIB_CB_ASYMMETRIC_GRID)[0]
    close = detect_pattern(big, CIRCLES)
    assert close is not None
    # Same circles in the same order (pixel centres scale about -0.5 px).
    np.testing.assert_allclose((close + 0.5) / 4.0 - 0.5 + [u0, v0], found, atol=0.25)


def test_mirror_image_is_renumbered_right_handed(synthetic_views, real_dir):
    # A mirror image shows the board as if from behind, where the natural
    # numbering turns the other way; it must come back right-handed, i.e.
    # with the grid rows in reverse order, as in a camera beside the first.
    csv_path, _, _ = synthetic_views
    cases = [(load_gray(read_pairs_csv(csv_path)[0].left), CIRCLES, (CIRCLES["cols"], CIRCLES["rows"])),
             (load_gray(real_dir / "left05.jpg"), CHESSBOARD, (CHESSBOARD["rows"], CHESSBOARD["cols"]))]
    for gray, pattern, grid_shape in cases:
        found = detect_pattern(gray, pattern)
        mirrored = detect_pattern(cv2.flip(gray, 0), pattern)
        expected = (found * [1, -1] + [0, gray.shape[0] - 1]).reshape(*grid_shape, 2)[::-1].reshape(-1, 2)
        np.testing.assert_allclose(mirrored, expected, atol=0.3, err_msg=pattern["type"])
        # OpenCV 5.0 already numbers both that way; the guard must restore it
        # for a detector that returns the rows reversed.
        reversed_rows = found.reshape(*grid_shape, 2)[::-1].reshape(-1, 2)
        np.testing.assert_array_equal(_right_handed(reversed_rows, grid_shape[1], grid_shape[0]), found)


def test_synthetic_rig_recovers_focal_length_and_baseline(synthetic_views):
    csv_path, rig, _ = synthetic_views
    (K1, _), (K2, _), R, T = rig
    calib = calibrate_stereo(read_pairs_csv(csv_path), CIRCLES, max_rms_px=0.3)
    assert len(calib.used_views) == SYN_VIEWS
    assert calib.rms_stereo_px < 0.3
    assert calib.baseline_m == pytest.approx(SYN_BASELINE_M, rel=0.005)
    assert calib.K1[0, 0] == pytest.approx(K1[0, 0], rel=0.005)
    assert calib.K2[1, 1] == pytest.approx(K2[1, 1], rel=0.005)
    np.testing.assert_allclose(calib.T, T, atol=0.002)
    assert np.degrees(np.linalg.norm(cv2.Rodrigues(calib.R @ R.T)[0])) < 0.1


# --------------------------------------------------------------------------- bad input


def _blank(path: Path, size=(320, 240), value=128):
    cv2.imwrite(str(path), np.full((size[1], size[0]), value, np.uint8))
    return path


def test_pairs_csv_missing_column_and_missing_image(tmp_path):
    _blank(tmp_path / "a.png")
    bad = tmp_path / "nocol.csv"
    bad.write_text("pair_id,left\n1,a.png\n")
    with pytest.raises(InputError, match="right") as err:
        read_pairs_csv(bad)
    assert err.value.path == bad and err.value.field == "header"
    short = tmp_path / "short.csv"
    short.write_text("pair_id,left,right\n1,a.png,a.png\n2,a.png\n")
    with pytest.raises(InputError, match="line 3: right"):
        read_pairs_csv(short)
    gone = _write_pairs(tmp_path, [("1", "a.png", "missing.png")], "gone.csv")
    with pytest.raises(InputError, match="missing.png") as err:
        read_pairs_csv(gone)
    assert err.value.path == gone and "right" in err.value.field
    dup = _write_pairs(tmp_path, [("1", "a.png", "a.png"), ("1", "a.png", "a.png")], "dup.csv")
    with pytest.raises(InputError, match="duplicate pair_id"):
        read_pairs_csv(dup)
    with pytest.raises(InputError, match="not found"):
        read_pairs_csv(tmp_path / "absent.csv")
    # Absolute and relative paths both resolve.
    both = _write_pairs(tmp_path, [("1", tmp_path / "a.png", "a.png")], "both.csv")
    (pair,) = read_pairs_csv(both)
    assert pair.left == pair.right == tmp_path / "a.png"


def test_unreadable_image_and_size_mismatch(tmp_path):
    garbage = tmp_path / "garbage.png"
    garbage.write_bytes(b"\x00not an image\xff" * 20)
    with pytest.raises(InputError, match="unreadable") as err:
        load_gray(garbage)
    assert err.value.path == garbage and err.value.field == "image"
    small, large = _blank(tmp_path / "small.png", (320, 240)), _blank(tmp_path / "large.png", (640, 480))
    with pytest.raises(InputError, match="small.png.*large.png"):
        load_pair(small, large)
    csv_path = _write_pairs(tmp_path, [("p1", "small.png", "large.png")])
    with pytest.raises(InputError, match="320x240.*640x480"):
        calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD)


def test_pattern_never_found_names_the_files(tmp_path):
    rows = [(f"b{k}", _blank(tmp_path / f"l{k}.png").name, _blank(tmp_path / f"r{k}.png").name) for k in range(3)]
    csv_path = _write_pairs(tmp_path, rows)
    with pytest.raises(InputError, match="pattern never found") as err:
        calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD)
    assert err.value.path == csv_path
    assert all(f"l{k}.png" in err.value.problem and f"r{k}.png" in err.value.problem for k in range(3))


def test_too_few_views_lists_the_skipped_ones(real_dir, tmp_path):
    rows = [(n, real_dir / f"left{n}.jpg", real_dir / f"right{n}.jpg") for n in REAL_IDS[:5]]
    blank = _blank(tmp_path / "blank.png", (640, 480))
    rows.append(("blankleft", blank, real_dir / "right01.jpg"))
    csv_path = _write_pairs(tmp_path, rows)
    with pytest.raises(InputError, match="only 5 of 6 pairs") as err:
        calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD, min_views=8)
    assert "blankleft" in err.value.problem and "left image" in err.value.problem
    # The same views pass when fewer are asked for, and the skip is recorded.
    calib = calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD, min_views=5)
    assert calib.used_views == tuple(REAL_IDS[:5])
    assert calib.skipped_views[0][0] == "blankleft"


def test_rms_limit_reports_the_figure(real_calib):
    _, csv_path = real_calib
    with pytest.raises(InputError, match=r"exceeds max_rms_px = 0\.01 px") as err:
        calibrate_stereo(read_pairs_csv(csv_path), CHESSBOARD, max_rms_px=0.01)
    assert err.value.field == "rms" and "stereo 0." in err.value.problem


def test_bad_pattern_dicts():
    with pytest.raises(InputError, match="pattern.type"):
        object_points({"type": "charuco", "rows": 4, "cols": 11})
    with pytest.raises(InputError, match="spacing_mm"):
        object_points({"type": "asymmetric_circles", "rows": 4, "cols": 11})
    with pytest.raises(InputError, match="odd"):
        object_points({"type": "asymmetric_circles", "rows": 4, "cols": 10, "spacing_mm": 20})


def test_json_round_trip_and_malformed_fields(real_calib, tmp_path):
    calib, _ = real_calib
    path = tmp_path / "calib.json"
    calib.to_json(path)
    doc = json.loads(path.read_text())
    assert {"K1_px", "T_m", "baseline_m", "rms_stereo_px", "image_size_px"} <= set(doc)
    back = StereoCalibration.from_json(path)
    for name in ("K1", "D1", "K2", "D2", "R", "T", "E", "F", "per_view_rms_left_px"):
        np.testing.assert_allclose(getattr(back, name), getattr(calib, name), rtol=1e-12, err_msg=name)
    assert back.baseline_m == pytest.approx(calib.baseline_m, rel=1e-12)
    assert back.used_views == calib.used_views and back.image_size == calib.image_size
    # Rectifying from the file gives the same maps.
    np.testing.assert_allclose(rectify(back)["map2x"], rectify(calib)["map2x"], atol=1e-3)

    def broken(change, name):
        bad = dict(doc)
        change(bad)
        target = tmp_path / name
        target.write_text(json.dumps(bad))
        return target

    with pytest.raises(InputError, match=r"K1_px.*shape"):
        StereoCalibration.from_json(broken(lambda d: d.update(K1_px=[[1, 0], [0, 1]]), "k.json"))
    with pytest.raises(InputError, match="T_m: missing"):
        StereoCalibration.from_json(broken(lambda d: d.pop("T_m"), "t.json"))
    with pytest.raises(InputError, match="baseline_m"):
        StereoCalibration.from_json(broken(lambda d: d.update(baseline_m=2 * d["baseline_m"]), "b.json"))
    with pytest.raises(InputError, match="rotation"):
        StereoCalibration.from_json(broken(lambda d: d.update(R=(2 * np.eye(3)).tolist()), "r.json"))
    with pytest.raises(InputError, match="image_size_px"):
        StereoCalibration.from_json(broken(lambda d: d.update(image_size_px=[640]), "s.json"))
    (tmp_path / "nojson.json").write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        StereoCalibration.from_json(tmp_path / "nojson.json")


def test_opencv_runs_on_one_thread_for_deterministic_calibration():
    """roadtex.stereo pins OpenCV to one thread: its threaded reductions made the calibration
    depend on the machine's load (-j1 and -j2 differed in the 12th digit)."""
    import cv2

    import roadtex.stereo  # noqa: F401

    assert cv2.getNumThreads() == 1
