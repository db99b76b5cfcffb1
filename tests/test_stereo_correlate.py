"""Subset correlation and triangulation on synthetic rectified pairs with known disparity.

Both images of a pair are sampled from one continuous speckle surface, so the
right image is an exact warp of the left one (up to noise and 8-bit
quantisation): the surface is Gaussian-filtered white noise on a grid
:data:`OVERSAMPLE` times finer along x (the only direction a rectified warp
moves pixels), read with a cubic spline, which on that fine grid is exact to
about 1e-3 grey levels. The right camera sees the surface with a different
gain and offset, and both images carry 1 % noise.

Measured with these pairs (640 x 480, 5 px speckle, 31 px subsets, step 3 px):

- d = 40 + 3.3 sin(2 pi x / 300) + 0.01 y, quadratic subsets (default): bias
  +0.0008 px, rms 0.016 px; affine subsets: +0.006 px, 0.040 px (they smooth
  the wave);
- constant 40.25 / 40.5 / 40.75 px: bias within 0.001 px, rms 0.017 px;
- SGBM at full resolution on the same pairs: rms 0.13 px;
- predicted disparity noise matched the scatter to within 5 %; valid 99.5 %
  of the textured area, 0 % of a blank patch, 0 % across a 3.3 px step;
- saturated paint edge: 0.018 px rms with clipped pixels left out, 0.096 px
  with them kept;
- plane at 0.5 m (f = 1005 px, b = 60 mm): mean depth within a few
  micrometres, scatter as predicted by ``depth_noise_m``.

A 1296 x 964 pair with a 312 x 326 grid (step 3 px) took 1.0-1.2 s on one
core (quadratic subsets; 0.7 s affine), see :func:`test_timing_full_frame`.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest
from scipy import ndimage

from roadtex.stereo import correlate as corr
from roadtex.stereo import triangulate as tri

SHAPE = (480, 640)
#: Gaussian filter of the white noise, px: speckles of about 5 px.
SPECKLE_SIGMA_PX = 1.5
#: Fine-grid factor along x of the continuous surface.
OVERSAMPLE = 8
SPECKLE_MEAN, SPECKLE_STD = 100.0, 28.0
#: 1 % of the 8-bit full scale.
NOISE_STD = 0.01 * 255
RIGHT_GAIN, RIGHT_OFFSET = 1.1, 5.0
#: Fixed-point passes solving x_left - d(x_left) = x_right (the field's slope is < 0.1).
INVERSE_WARP_PASSES = 20
#: A blank (painted) patch in surface coordinates: x range, y range, grey level, edge taper (px).
FLAT = (400.0, 520.0, 150.0, 330.0, 150.0, 8.0)
SUBSET_PX = 31
HALF = SUBSET_PX // 2


def smooth_field(x, y):
    """The lead's test field: 40 px, a 3.3 px wave of 300 px and a gentle slope in y."""
    return 40.0 + 3.3 * np.sin(2 * np.pi * x / 300.0) + 0.01 * y


def _smooth_box(t, lo, hi, taper):
    """1 inside [lo, hi], 0 outside, with smoothstep edges of width ``taper``."""
    a = np.clip((t - lo) / taper, 0.0, 1.0)
    b = np.clip((hi - t) / taper, 0.0, 1.0)
    return a * a * (3 - 2 * a) * b * b * (3 - 2 * b)


def render_pair(disparity, shape=SHAPE, flat=None, seed=0, noise=NOISE_STD, gain=RIGHT_GAIN, offset=RIGHT_OFFSET):
    """8-bit left and right images of one surface for a disparity field ``disparity(x_left, y)``."""
    h, w = shape
    rng = np.random.default_rng(seed)
    pad = 8
    fine = rng.standard_normal((h, (w + 2 * pad) * OVERSAMPLE)).astype(np.float32)
    fine = cv2.GaussianBlur(fine, (0, 0), sigmaX=SPECKLE_SIGMA_PX * OVERSAMPLE, sigmaY=SPECKLE_SIGMA_PX,
                            borderType=cv2.BORDER_REFLECT).astype(np.float64)
    fine = (fine - fine.mean()) / fine.std() * SPECKLE_STD + SPECKLE_MEAN
    coef = ndimage.spline_filter(fine, order=3, mode="nearest")
    rows = np.broadcast_to(np.arange(h, dtype=np.float64)[:, None], (h, w))

    def surface(u):
        val = ndimage.map_coordinates(coef, [rows, (u + pad) * OVERSAMPLE], order=3, prefilter=False, mode="nearest")
        if flat is not None:
            u0, u1, y0, y1, level, taper = flat
            m = _smooth_box(u, u0, u1, taper) * _smooth_box(rows, y0, y1, taper)
            val = m * level + (1 - m) * val
        return val

    x_right = np.broadcast_to(np.arange(w, dtype=np.float64)[None, :], (h, w))
    x_left = x_right + disparity(x_right, rows)
    for _ in range(INVERSE_WARP_PASSES):
        x_left = x_right + disparity(x_left, rows)
    left = surface(x_right) + rng.normal(0.0, noise, (h, w))
    right = gain * surface(x_left) + offset + rng.normal(0.0, noise, (h, w))
    return tuple(np.clip(np.rint(im), 0, 255).astype(np.uint8) for im in (left, right))


def textured_mask(d: corr.Disparity, truth: np.ndarray, flat=FLAT) -> np.ndarray:
    """Samples whose subset lies on speckle only and whose partner subset lies inside the right image."""
    u0, u1, y0, y1, _, taper = flat
    near_flat = ((d.x_px > u0 - HALF - taper) & (d.x_px < u1 + HALF + taper)
                 & (d.y_px > y0 - HALF - taper) & (d.y_px < y1 + HALF + taper))
    return ~near_flat & (d.x_px - truth > HALF + 2)


def blank_mask(d: corr.Disparity, flat=FLAT) -> np.ndarray:
    """Samples whose subset lies entirely inside the blank patch."""
    u0, u1, y0, y1, _, taper = flat
    return ((d.x_px > u0 + taper + HALF) & (d.x_px < u1 - taper - HALF)
            & (d.y_px > y0 + taper + HALF) & (d.y_px < y1 - taper - HALF))


@pytest.fixture(scope="module")
def smooth_pair():
    return render_pair(smooth_field, flat=FLAT)


@pytest.fixture(scope="module")
def smooth_result(smooth_pair):
    left, right = smooth_pair
    return corr.correlate(left, right, subset_px=SUBSET_PX, step_px=3, d_min=30, d_max=60)


def test_subpixel_accuracy_on_smooth_field(smooth_result):
    d = smooth_result
    truth = smooth_field(d.x_px, d.y_px)
    err = (d.disparity_px - truth)[d.valid]
    # Measured: bias +0.0008 px, rms 0.016 px.
    assert abs(err.mean()) < 0.01
    assert np.sqrt(np.mean(err**2)) < 0.05
    assert np.abs(err).max() < 0.2
    assert d.shape_order == 2 and d.iterations >= 1


def test_textured_area_valid_and_well_correlated(smooth_result):
    d = smooth_result
    tex = textured_mask(d, smooth_field(d.x_px, d.y_px))
    assert tex.sum() > 10_000
    assert d.valid[tex].mean() > 0.95  # measured 0.995
    assert np.median(d.zncc[d.valid]) > 0.98
    assert np.all(d.zncc[d.valid] >= 0.8)
    assert np.all(np.isnan(d.disparity_px[~d.valid]))
    assert np.all(d.reject[d.valid] == 0) and np.all(d.reject[~d.valid] != 0)


def test_blank_patch_is_rejected(smooth_result):
    d = smooth_result
    blank = blank_mask(d)
    assert blank.sum() > 1_000
    assert d.valid[blank].mean() < 0.10  # measured 0
    # The reason is visible: the subsets are texture-less.
    assert np.mean(d.reject[blank] & corr.REJECT_TEXTURE != 0) > 0.9
    assert np.median(d.texture[blank]) < np.median(d.texture[d.valid]) / 5


def test_predicted_noise_matches_scatter(smooth_result):
    d = smooth_result
    err = (d.disparity_px - smooth_field(d.x_px, d.y_px))[d.valid]
    predicted = np.median(d.disparity_std_px[d.valid])
    assert 0.5 < err.std() / predicted < 2.0  # measured 1.0


@pytest.mark.parametrize("fraction", [0.25, 0.5, 0.75])
def test_no_pixel_locking_or_noise_bias(fraction):
    # A constant sub-pixel shift: pixel locking (SGBM) or a bias that depends
    # on the sub-pixel position (interpolated noise when the right image's own
    # gradient drives the fit: 0.016 px at quarter pixels) would show here.
    disparity = 40.0 + fraction
    left, right = render_pair(lambda x, y: np.full_like(x, disparity), seed=3)
    d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=4, d_min=30, d_max=60)
    err = d.disparity_px[d.valid] - disparity
    assert d.valid.mean() > 0.9
    assert abs(err.mean()) < 0.005  # measured < 0.002
    assert err.std() < 0.03


def test_sgbm_alone_is_much_worse():
    disparity = 40.3
    left, right = render_pair(lambda x, y: np.full_like(x, disparity), seed=4)
    sgbm = corr.sgbm_disparity(left, right, 30, 60, scale=1)[HALF:-HALF, 60:-HALF]
    sgbm_err = sgbm[np.isfinite(sgbm)] - disparity
    d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=4, d_min=30, d_max=60)
    dic_rms = np.sqrt(np.mean((d.disparity_px[d.valid] - disparity) ** 2))
    sgbm_rms = np.sqrt(np.mean(sgbm_err**2))
    # Measured: SGBM about 0.13 px, subset correlation about 0.016 px.
    assert sgbm_rms > 4 * dic_rms


def test_quadratic_subsets_follow_curvature_affine_smooth_it():
    wavelength = 60.0
    field = lambda x, y: 40.0 + np.sin(2 * np.pi * x / wavelength)  # noqa: E731
    left, right = render_pair(field, seed=5)
    gains = {}
    for order in (1, 2):
        d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=3, d_min=30, d_max=60, shape_order=order)
        x, y = d.x_px[d.valid], d.disparity_px[d.valid] - 40.0
        basis = np.stack([np.sin(2 * np.pi * x / wavelength), np.cos(2 * np.pi * x / wavelength)], axis=1)
        c, *_ = np.linalg.lstsq(basis, y, rcond=None)
        gains[order] = np.hypot(*c)
    # Measured: 0.61 (affine) and 0.98 (quadratic) of the 1 px amplitude.
    assert gains[2] > 0.95
    assert gains[1] < 0.75


def test_depth_step_is_rejected_by_misfit():
    # A 3.3 px disparity step (a joint wall): no smooth subset model fits the
    # subsets across it, although their ZNCC passes.
    step_at = 320.0
    field = lambda x, y: np.where(x < step_at, 40.3, 43.6)  # noqa: E731
    left, right = render_pair(field, seed=12)
    d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=3, d_min=30, d_max=60)
    across = np.abs(d.x_px - step_at) < HALF
    away = (np.abs(d.x_px - step_at) > HALF + 5) & (d.x_px > 45.0 + HALF + 2)
    assert d.valid[across].mean() < 0.05  # measured 0
    assert np.median(d.misfit[across]) > 3  # measured 6
    assert np.mean(d.reject[across] & corr.REJECT_MISFIT != 0) > 0.9
    assert d.valid[away].mean() > 0.95
    err = (d.disparity_px - field(d.x_px, d.y_px))[d.valid]
    assert np.abs(err).max() < 0.15  # measured 0.07; 2.1 px without the misfit test
    assert 0.8 < np.median(d.misfit[d.valid]) < 1.2


def test_clipped_pixels_are_left_out():
    # White paint that saturates in the brighter right camera only: the edge
    # profile is cut off in one image, which biases subsets on the edge unless
    # the clipped pixels are left out.
    paint = (400.0, 520.0, 150.0, 330.0, 245.0, 8.0)
    left, right = render_pair(smooth_field, flat=paint, seed=9)
    assert np.mean(right == 255) > 0.03
    errors = {}
    for levels in ("auto", None):
        d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=3, d_min=30, d_max=60, clip_levels=levels)
        err = d.disparity_px - smooth_field(d.x_px, d.y_px)
        edge = d.valid & ~textured_mask(d, smooth_field(d.x_px, d.y_px), paint) & ~blank_mask(d, paint)
        errors[levels] = np.sqrt(np.mean(err[edge] ** 2))
    # Measured: 0.018 px with clipped pixels left out, 0.096 px without.
    assert errors["auto"] < 0.03
    assert errors[None] > 2 * errors["auto"]


def test_explicit_points_in_their_order(smooth_pair):
    left, right = smooth_pair
    rng = np.random.default_rng(7)
    px, py = rng.uniform(0, SHAPE[1], 500), rng.uniform(0, SHAPE[0], 500)
    d = corr.correlate(left, right, subset_px=SUBSET_PX, d_min=30, d_max=60, points=(px, py))
    assert d.disparity_px.shape == (500,)
    np.testing.assert_array_equal(d.x_px, px)
    err = d.disparity_px[d.valid] - smooth_field(px, py)[d.valid]
    assert d.valid.mean() > 0.6
    assert np.sqrt(np.mean(err**2)) < 0.05
    # A point too close to the border is rejected for that reason.
    edge = corr.correlate(left, right, subset_px=SUBSET_PX, d_min=30, d_max=60, points=([620.0], [5.0]))
    assert not edge.valid[0] and edge.reject[0] & corr.REJECT_BORDER


def test_left_right_check_keeps_good_points(smooth_pair, smooth_result):
    left, right = smooth_pair
    d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=6, d_min=30, d_max=60, lr_check_px=0.05)
    tex = textured_mask(d, smooth_field(d.x_px, d.y_px))
    assert d.valid[tex].mean() > 0.9
    # A wrong seed outside the capture range leaves the reverse match disagreeing.
    bad = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=6, d_min=30, d_max=60, seed=50.0,
                         iterations=2, lr_check_px=0.05)
    assert bad.valid[tex].mean() < 0.5


def test_input_checks():
    img = np.zeros((100, 120), np.uint8)
    with pytest.raises(ValueError):
        corr.correlate(img, img[:, :-1])
    with pytest.raises(ValueError):
        corr.correlate(img, img, subset_px=30)
    with pytest.raises(ValueError):
        corr.correlate(img, img, d_min=10, d_max=5)
    with pytest.raises(ValueError):
        corr.correlate(img, img, shape_order=3)
    with pytest.raises(ValueError):
        corr.correlate(img, img, iterations=0)
    with pytest.raises(ValueError):
        corr.correlate(img, img, clip_levels=(255, 0))


# --- triangulation -----------------------------------------------------------

F_PX, BASELINE_M, PLANE_Z_M = 1005.0, 0.06, 0.5


def _ideal_rig(rotation_deg=0.0, offset=(0.0, 0.0)):
    """Rectification of a distortion-free rig.

    The right camera's centre is at ``baseline * (1, offset[0], offset[1])``
    in the left camera frame and it is rotated by ``rotation_deg`` (toed in);
    a centre off the x axis makes the left rectification rotation R1 non-trivial.
    """
    h, w = SHAPE
    k = np.array([[F_PX, 0, (w - 1) / 2], [0, F_PX, (h - 1) / 2], [0, 0, 1.0]])
    rot, _ = cv2.Rodrigues(np.array([0.0, np.radians(rotation_deg), np.radians(rotation_deg) / 2]))
    centre = BASELINE_M * np.array([1.0, *offset])
    t = (-rot @ centre).reshape(3, 1)
    r1, r2, p1, p2, q, _, _ = cv2.stereoRectify(k, np.zeros(5), k, np.zeros(5), (w, h), rot, t, alpha=0)
    return k, rot, t, r1, p1, p2, q


def test_depth_noise_formula():
    # 0.5 m, 1600 px, 0.1 m and 0.02 px: 0.25 / 160 * 0.02 = 31 micrometres.
    assert tri.depth_noise_m(0.5, 1600.0, 0.1, 0.02) == pytest.approx(3.125e-5)
    np.testing.assert_allclose(tri.depth_noise_m(np.array([0.25, 1.0]), 1600.0, 0.1, 0.17),
                               [0.0625 / 160 * 0.17, 1 / 160 * 0.17])
    with pytest.raises(ValueError):
        tri.depth_noise_m(0.5, 0.0, 0.1, 0.02)


def test_fronto_parallel_plane_depth_and_noise():
    *_, q = _ideal_rig()
    f_px, b_m = tri.focal_baseline(q)
    assert f_px == pytest.approx(F_PX) and b_m == pytest.approx(BASELINE_M)
    disparity = F_PX * BASELINE_M / PLANE_Z_M  # 120.6 px
    left, right = render_pair(lambda x, y: np.full_like(x, disparity), seed=11)
    d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=4, d_min=110, d_max=130)
    pts, quality = tri.disparity_to_points(d, q)
    assert pts.shape == (int(d.valid.sum()), 3) and quality.shape == (pts.shape[0],)
    np.testing.assert_array_equal(quality, d.zncc[d.valid])
    z = pts[:, 2]
    assert abs(np.mean(z) - PLANE_Z_M) < 1e-4
    # X and Y follow the pinhole model in the rectified frame.
    cx, cy = -q[0, 3], -q[1, 3]
    np.testing.assert_allclose(pts[:, 0], (d.x_px[d.valid] - cx) * z / F_PX, atol=1e-9)
    np.testing.assert_allclose(pts[:, 1], (d.y_px[d.valid] - cy) * z / F_PX, atol=1e-9)
    # Depth scatter against the noise model fed with the predicted disparity noise.
    predicted = tri.depth_noise_m(PLANE_Z_M, f_px, b_m, np.median(d.disparity_std_px[d.valid]))
    assert 0.5 < np.std(z) / predicted < 2.0
    np.testing.assert_allclose(np.median(tri.depth_std_m(d, q)), predicted, rtol=0.05)


def test_back_to_unrectified_left_camera():
    k, rot, t, r1, p1, p2, q = _ideal_rig(rotation_deg=2.0, offset=(0.1, 0.05))
    rng = np.random.default_rng(2)
    x_cam = np.column_stack([rng.uniform(-0.1, 0.1, 50), rng.uniform(-0.08, 0.08, 50), rng.uniform(0.4, 0.6, 50)])
    x_rect = x_cam @ r1.T
    hom = np.column_stack([x_rect, np.ones(50)])
    uv1 = hom @ p1.T
    uv2 = hom @ p2.T
    x1, y1 = uv1[:, 0] / uv1[:, 2], uv1[:, 1] / uv1[:, 2]
    x2 = uv2[:, 0] / uv2[:, 2]
    rect_pts = tri.reproject(x1, y1, x1 - x2, q)
    np.testing.assert_allclose(rect_pts, x_rect, atol=1e-9)
    np.testing.assert_allclose(tri.to_left_camera(rect_pts, r1), x_cam, atol=1e-9)
    # The rotation direction matters: the inverse rotation is far off.
    assert np.abs(rect_pts @ r1.T - x_cam).max() > 1e-3


def test_points_behind_infinity_are_nan():
    *_, q = _ideal_rig()
    pts = tri.reproject([10.0, 10.0, 10.0], [5.0, 5.0, 5.0], [0.0, -3.0, np.nan], q)
    assert np.isnan(pts).all()


@pytest.mark.slow
def test_timing_full_frame(capsys):
    # One 1296 x 964 pair, about 400 x 300 samples, on one core.
    shape = (964, 1296)
    field = lambda x, y: 320.0 + 3.3 * np.sin(2 * np.pi * x / 300.0) + 0.01 * y  # noqa: E731
    left, right = render_pair(field, shape=shape, seed=21)
    threads = cv2.getNumThreads()
    cv2.setNumThreads(1)
    try:
        times = {}
        for order in (1, 2):
            t0 = time.perf_counter()
            d = corr.correlate(left, right, subset_px=SUBSET_PX, step_px=3, d_min=290, d_max=360, shape_order=order)
            times[order] = time.perf_counter() - t0
            err = (d.disparity_px - field(d.x_px, d.y_px))[d.valid]
            with capsys.disabled():
                print(f"\n1296 x 964, grid {d.x_px.shape}, order {order}: {times[order]:.2f} s, "
                      f"rms {np.sqrt(np.mean(err ** 2)):.4f} px, valid {d.valid.mean():.3f}")
    finally:
        cv2.setNumThreads(threads)
    # 35 pairs of a 5 m section must take a few minutes at most.
    assert times[2] < 5.0
