"""Dense sub-pixel disparity of a rectified stereo pair by subset correlation.

On a rectified pair the epipolar lines are image rows, so a surface point seen
at ``(x, y)`` in the left image appears at ``(x - d, y)`` in the right image;
the disparity ``d = x_left - x_right`` is positive.

Why not SGBM alone
    Semi-global matching works on integer disparities and fits a parabola to
    the cost curve. On speckle texture that leaves about 0.17 px of noise and a
    0.2 px "pixel-locking" bias towards integer values, which at road-rig
    geometry is 0.3 mm of depth error. It is used here only as a seed.

Algorithm (vectorised over the whole image; no Python loop over points)
    1. *Seed*: SGBM on a pair downscaled by :data:`SEED_SCALE` (faster, and
       the blur makes it more robust), holes filled from their nearest valid
       neighbour, median filtered and smoothed; the seed only has to be within
       the capture range of step 2 (about a speckle radius).
    2. *Refinement*: every sample point owns a square subset of ``subset_px``
       pixels. The right image is warped by the current disparity field,
       ``R_w(x, y) = R(x - d(x, y), y)``, by 1-D cubic B-spline interpolation
       along the rows (exact positions; OpenCV's ``remap`` quantises them to
       1/32 px). Within a subset the disparity is a polynomial in the pixel
       offset (``shape_order`` 2, quadratic, by default; 1, affine) and the
       intensities follow ``L = a R + b`` (the cameras differ in gain and
       offset). Linearising ``R(x - m(x))`` about the warped image gives a
       linear least-squares problem per subset whose sums (moments of the
       gradient, the images and the pixel offsets) are box filters of full
       images (``cv2.boxFilter``). The gain ``a`` is the zero-normalised
       (ZNSSD) ratio of the subset standard deviations; the offset ``b`` is
       solved with the shape. The gradient is the *left* image's (see
       :class:`_Refiner`: this removes a noise-induced bias), so the normal
       matrices are fixed and factorised once. Each subset's solution is
       relative to the field it was warped with, so the fixed point is the
       subset estimate itself (no deconvolution of the field, hence no noise
       amplification between iterations), and because positions are
       continuous there is no pixel locking. Where a subset cannot be fitted
       the field is continued from its neighbours. Iterate until the update
       is below ``tol_px``.
    3. *Quality*: the zero-normalised cross-correlation (ZNCC) of each subset
       at the converged warp, the subset's intensity standard deviation
       (texture), the disparity standard deviation predicted from the
       residual and the normal matrix after removing the gradient energy of
       the image noise (estimated from the residuals), and the misfit (the
       residual relative to the noise). Points are rejected for low ZNCC, low
       texture, texture on one side only, a large predicted noise, a large
       misfit (depth steps, occlusions), a disparity outside the search
       range, an incomplete subset or too many clipped pixels (bits
       ``REJECT_*`` in :attr:`Disparity.reject`); a left-right consistency
       check is optional. Clipped (saturated or black) pixels are left out of
       all sums.

Subset size and shape function
    A subset must hold enough speckles to be unique and to average the noise:
    about three speckle diameters across (DIC good practice), e.g. 31 px for
    5 px speckles. Noise falls roughly as 1 / subset side, but the subset is
    also the spatial resolution: a disparity field that curves within the
    subset is smoothed, and an affine subset returns about its mean. Road
    relief curves at the scale of a subset (a 15 mm stone is about 50 px at
    0.3 mm/px), so the default is the quadratic shape function, which keeps
    such detail at about twice the noise of the affine one. A step of a
    quarter subset already samples the field; the default 3 px gives the
    dense grid the reconstruction wants.

Measured (synthetic 640 x 480 pairs from one continuous speckle surface,
5 px speckle, 1 % noise, right camera gain 1.1 and offset 5, 31 px subsets,
step 3 px; ``tests/test_stereo_correlate.py``)
    - d = 40 + 3.3 sin(2 pi x / 300) + 0.01 y: quadratic bias +0.0008 px,
      rms 0.016 px (equal to the predicted noise); affine bias +0.006 px,
      rms 0.040 px, dominated by the smoothed wave.
    - Amplitude kept of a 1 px sine of wavelength 40 / 60 / 100 / 150 /
      300 px: affine 0.26 / 0.61 / 0.85 / 0.93 / 0.98, quadratic 0.90 /
      0.98 / 0.995 / 1.000 / 1.000.
    - Constant shifts of 40.25 / 40.5 / 40.75 px: bias within 0.001 px
      (0.016 px with the right image's own gradient); noise 0.009 px affine,
      0.017 px quadratic. SGBM at full resolution on the same pairs: 0.13 px
      rms.
    - Valid: 99.5 % of the samples on texture, none inside a blank patch,
      none across a 3.3 px disparity step (misfit 6).
    - Rendered paving pair of the virtual site (1296 x 964, f = 2377 px,
      b = 0.12 m, Z = 0.5 m): subsets wholly on stone 0.12 mm rms depth
      error against the true disparity of their centre pixel (predicted noise
      0.02 mm; the rest is the subset's smoothing of the stone's relief),
      all accepted points 0.41 mm (subsets over joints); 1.9 s.
    - Time, one core, 1296 x 964 synthetic pair, 70 px disparity range:
      step 3 px (312 x 326 samples) 1.0-1.2 s quadratic, 0.7 s affine; step
      2 px (467 x 488 samples) 1.6-2.3 s quadratic, 0.9-1.3 s affine
      (ranges: a shared machine).
"""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
from scipy import ndimage

#: Default subset side, px (about three speckles of 5 px).
DEFAULT_SUBSET_PX = 31
#: Default spacing of the sample grid, px (about 400 x 300 samples on a
#: 1296 x 964 image).
DEFAULT_STEP_PX = 3
#: Default maximum number of Gauss-Newton iterations.
DEFAULT_ITERATIONS = 20
#: Convergence: a point has settled when its update is below this, px, or
#: below :data:`CONVERGED_NOISE_FRACTION` of its own predicted noise (a step
#: of a tenth of the noise changes the total error by half a percent).
DEFAULT_TOL_PX = 1e-3
CONVERGED_NOISE_FRACTION = 0.1
#: Fraction of the fitted points that must have settled to stop (weakly
#: textured subsets converge slowly and must not keep the loop going).
CONVERGED_QUANTILE = 0.95
#: Default lowest accepted zero-normalised cross-correlation.
DEFAULT_MIN_ZNCC = 0.8
#: Default largest accepted predicted disparity standard deviation, px. Good
#: speckle gives about 0.02 px; an intensity ramp without texture gives a
#: singular fit and a large prediction.
DEFAULT_MAX_STD_PX = 0.25
#: Default texture threshold as a fraction of the left image's robust
#: intensity range (percentiles :data:`TEXTURE_RANGE_PERCENTILES`): a subset
#: whose standard deviation is below it is rejected as texture-less.
DEFAULT_TEXTURE_FRACTION = 0.02
TEXTURE_RANGE_PERCENTILES = (1.0, 99.0)
#: ... and, once the image noise is known, a subset must also vary by at least
#: this many noise standard deviations: 2 % of a typical 8-bit range is about
#: the 1 % noise of a blank patch, so the range test alone passes some.
DEFAULT_TEXTURE_SNR = 2.0
#: Largest Gauss-Newton step, px: the linearisation holds within about a
#: speckle radius, so larger steps are clipped rather than trusted.
DEFAULT_MAX_STEP_PX = 1.0
#: Default search range when none is given: 0 to this fraction of the width.
DEFAULT_D_MAX_FRACTION = 0.5

#: Downscaling of the pair for the SGBM seed (a power of two, via pyrDown).
SEED_SCALE = 2
#: SGBM block size on the downscaled pair, px.
SGBM_BLOCK_PX = 5
#: SGBM smoothness penalties as multiples of block area (OpenCV's recommendation).
SGBM_P1_PER_AREA = 8
SGBM_P2_PER_AREA = 32
SGBM_UNIQUENESS_PERCENT = 10
SGBM_SPECKLE_WINDOW_PX = 100
SGBM_SPECKLE_RANGE = 2
SGBM_DISP12_MAX_DIFF = 1
#: SGBM returns disparities in fixed point with this many steps per pixel.
SGBM_SUBPIXEL_STEPS = 16
#: SGBM needs numDisparities to be a multiple of this.
SGBM_DISPARITY_QUANTUM = 16
#: Median filter of the seed (on the downscaled grid), px.
SEED_MEDIAN_PX = 5
#: Gaussian smoothing of the seed, as a fraction of the subset side: it only
#: removes SGBM's block noise; the refinement restores the detail.
SEED_SMOOTH_FRACTION = 0.25

#: Reasons for rejection, combined as bits in :attr:`Disparity.reject`.
REJECT_BORDER = 1     # subset (or its warp) leaves an image
REJECT_TEXTURE = 2    # subset standard deviation below the texture threshold
REJECT_SOLVE = 4      # fit did not give a finite solution
REJECT_ZNCC = 8       # correlation below min_zncc
REJECT_NOISE = 16     # predicted disparity noise above max_std_px
REJECT_RANGE = 32     # disparity outside [d_min, d_max]
REJECT_LR = 64        # left-right consistency check failed
REJECT_UNEVEN = 128   # the subset's texture lies to one side of the point
REJECT_CLIPPED = 256  # too many clipped (saturated or black) pixels in the subset
REJECT_MISFIT = 512   # residual well above the image noise: the subset model does not fit

#: Largest accepted misfit: the subset's residual variance relative to what
#: the image noise alone leaves. Subsets across a depth step (a joint wall),
#: an occlusion or a specular highlight cannot be matched by one smooth
#: disparity and keep a large residual although their ZNCC may pass. On a
#: rendered paving pair, subsets wholly on stone had misfits of 0.86 / 1.0 /
#: 1.2 / 2.3 (10 / 50 / 90 / 99 %); with this limit the rms depth error of
#: the accepted points fell from 1.3 mm to 0.41 mm (0.12 mm for those wholly
#: on stone, of which 99 % were kept).
DEFAULT_MAX_MISFIT = 2.0

#: Largest fraction of a subset that may be left out as clipped (saturated or
#: black, in either image). Clipped pixels break the linear intensity model
#: and are excluded from the sums; the texture of the rest is then judged
#: like any other. On a natural image with 13 % of the right image saturated
#: (a camera 10 % brighter), keeping clipped pixels gave errors three times
#: the predicted noise; excluding them, subsets up to half clipped matched
#: their predicted noise (0.98-1.05) and 41 % of the samples survived
#: against 29 % when subsets with over 1 % clipped pixels were dropped.
DEFAULT_MAX_CLIPPED_FRACTION = 0.5
#: Margin of the right image's clipped-pixel mask, px (see :class:`_Refiner`).
CLIP_MASK_MARGIN_PX = 2

#: Largest accepted variance inflation of the centre disparity by uneven
#: texture (the predicted variance relative to the same gradient energy
#: spread evenly over the subset). A subset that only has texture along one
#: edge (straddling a blank area) extrapolates its disparity to the centre,
#: and the blank part couples it weakly to its neighbours, so it drifts: on
#: the synthetic pairs such points sat at 1.6-2.4 and were off by up to
#: 0.3 px while their noise was predicted at 0.04 px; with this limit the
#: worst remaining point was 0.09-0.12 px off. Evenly textured subsets sit at
#: 1.0-1.1 (affine) and 1.0-1.3 (quadratic), 90 % of them.
DEFAULT_MAX_INFLATION = 1.5
#: Share of the match residual's variance attributed to the left image's
#: noise (both cameras assumed equally noisy).
LEFT_NOISE_SHARE = 0.5
#: Fixed-point passes turning the left disparity field into the right one
#: (left-right check); the field's slope is small, so three are plenty.
REVERSE_SEED_PASSES = 3

_UINT8_MAX = 255
#: Fourth-order central first derivative (1, -8, 0, 8, -1) / 12. Its zero
#: centre tap keeps a pixel's noise out of its own gradient; its accuracy
#: (3 % low at 1 rad/px, against 16 % for the two-tap difference) makes each
#: Gauss-Newton step nearly complete.
_DERIVATIVE_KERNEL = np.array([[1.0, -8.0, 0.0, 8.0, -1.0]]) / 12.0
#: Taps of the cubic B-spline interpolation.
_SPLINE_TAPS = 4
#: Variance of the derivative of white noise of unit variance (sum of squared taps).
_DERIVATIVE_NOISE_GAIN = float(np.sum(_DERIVATIVE_KERNEL**2))


@dataclasses.dataclass
class Disparity:
    """Disparities at sample points of the left image.

    All arrays have the shape of the sample set: ``(ny, nx)`` for a regular
    grid (``x_px`` varies along axis 1), ``(n,)`` for explicit points.

    Attributes
    ----------
    x_px, y_px : ndarray
        Sample positions in the rectified left image, px (origin at the centre
        of the top-left pixel).
    disparity_px : ndarray
        ``x_left - x_right``, px; NaN where rejected.
    zncc : ndarray
        Zero-normalised cross-correlation of the subset at the converged
        disparity, in [-1, 1].
    texture : ndarray
        Standard deviation of the left subset's intensities (image units).
    disparity_std_px : ndarray
        Disparity standard deviation predicted from the fit's residual and
        normal matrix, px.
    misfit : ndarray
        Residual variance of the intensity match relative to what the image
        noise alone leaves (about 1 where the subset model fits).
    valid : ndarray of bool
    reject : ndarray of uint16
        Bit set of ``REJECT_*`` reasons (0 for valid points).
    subset_px, shape_order, iterations : int
        Subset side, shape-function order and iterations actually run.
    noise_std : float
        Standard deviation of the left image's noise used for the quality
        measures (estimated from the residuals unless given), image units.
    """

    x_px: np.ndarray
    y_px: np.ndarray
    disparity_px: np.ndarray
    zncc: np.ndarray
    texture: np.ndarray
    disparity_std_px: np.ndarray
    misfit: np.ndarray
    valid: np.ndarray
    reject: np.ndarray
    subset_px: int
    shape_order: int
    iterations: int
    noise_std: float

    @property
    def valid_fraction(self) -> float:
        """Fraction of sample points that were accepted."""
        return float(np.mean(self.valid)) if self.valid.size else 0.0


# ---------------------------------------------------------------------------
# Seed


def _to_uint8(image: np.ndarray) -> np.ndarray:
    """Stretch an image to 8 bits between robust percentiles (SGBM takes 8-bit input only)."""
    img = np.asarray(image, dtype=np.float32)
    lo, hi = np.percentile(img, TEXTURE_RANGE_PERCENTILES)
    scale = _UINT8_MAX / max(float(hi - lo), np.finfo(np.float32).eps)
    return np.clip((img - lo) * scale, 0, _UINT8_MAX).astype(np.uint8)


def _levels(scale: int) -> int:
    """Number of pyrDown halvings for a power-of-two scale."""
    levels = int(round(math.log2(scale)))
    if scale < 1 or 2**levels != scale:
        raise ValueError(f"seed scale must be a power of two, got {scale}")
    return levels


def sgbm_disparity(left: np.ndarray, right: np.ndarray, d_min: float, d_max: float, *,
                   scale: int = SEED_SCALE, block_px: int = SGBM_BLOCK_PX) -> np.ndarray:
    """Disparity of a rectified pair by OpenCV's semi-global matching.

    Parameters
    ----------
    left, right : ndarray, shape (H, W)
        Rectified grey images (any numeric type; stretched to 8 bits).
    d_min, d_max : float
        Disparity search range at full resolution, px.
    scale : int
        Power-of-two downscaling before matching.
    block_px : int
        SGBM block size on the downscaled images, px.

    Returns
    -------
    ndarray, shape (H, W), float32
        Disparity at full resolution, px (SGBM's fixed point divided by
        :data:`SGBM_SUBPIXEL_STEPS`, times ``scale``); NaN where SGBM found no
        match. Its precision is SGBM's (0.13 px rms at ``scale=1`` on the
        synthetic speckle pairs of the tests), coarser when downscaled.
    """
    l8, r8 = _to_uint8(left), _to_uint8(right)
    for _ in range(_levels(scale)):
        l8, r8 = cv2.pyrDown(l8), cv2.pyrDown(r8)
    lo = int(math.floor(d_min / scale))
    span = int(math.ceil(d_max / scale)) - lo + 1
    num = SGBM_DISPARITY_QUANTUM * max(1, math.ceil(span / SGBM_DISPARITY_QUANTUM))
    area = block_px * block_px
    matcher = cv2.StereoSGBM_create(minDisparity=lo, numDisparities=num, blockSize=block_px,
                                    P1=SGBM_P1_PER_AREA * area, P2=SGBM_P2_PER_AREA * area,
                                    disp12MaxDiff=SGBM_DISP12_MAX_DIFF,
                                    uniquenessRatio=SGBM_UNIQUENESS_PERCENT,
                                    speckleWindowSize=SGBM_SPECKLE_WINDOW_PX,
                                    speckleRange=SGBM_SPECKLE_RANGE)
    raw = matcher.compute(l8, r8).astype(np.float32) / SGBM_SUBPIXEL_STEPS
    # SGBM marks failures with minDisparity - 1.
    raw[raw < lo] = np.nan
    h, w = np.asarray(left).shape[:2]
    # Nearest-neighbour upsampling keeps NaN holes local; values are in
    # downscaled pixels, hence the factor.
    return cv2.resize(raw, (w, h), interpolation=cv2.INTER_NEAREST) * scale


def _fill_nearest(values: np.ndarray, fallback: float) -> np.ndarray:
    """Replace NaN by the nearest finite value (``fallback`` if there is none)."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return values
    if bad.all():
        return np.full_like(values, fallback)
    idx = ndimage.distance_transform_edt(bad, return_distances=False, return_indices=True)
    return values[tuple(idx)]


def _seed_field(left, right, seed, d_min, d_max, subset_px) -> np.ndarray:
    """Smooth full-resolution starting disparity field (float64, no NaN)."""
    h, w = left.shape
    mid = 0.5 * (d_min + d_max)
    if isinstance(seed, str):
        if seed != "sgbm":
            raise ValueError(f"unknown seed {seed!r}: use 'sgbm', a number or an (H, W) array")
        raw = sgbm_disparity(left, right, d_min, d_max)
        # Work on the downscaled grid: SGBM's information is there, and
        # filtering is SEED_SCALE**2 times cheaper.
        small = raw[::SEED_SCALE, ::SEED_SCALE]
        small = _fill_nearest(small, mid)
        small = ndimage.median_filter(small, size=SEED_MEDIAN_PX, mode="nearest")
        sigma = SEED_SMOOTH_FRACTION * subset_px / SEED_SCALE
        small = cv2.GaussianBlur(small.astype(np.float32), (0, 0), sigma, borderType=cv2.BORDER_REPLICATE)
        field = cv2.resize(small, (w, h), interpolation=cv2.INTER_LINEAR).astype(np.float64)
    else:
        arr = np.asarray(seed, dtype=np.float64)
        if arr.ndim == 0:
            field = np.full((h, w), float(arr))
        elif arr.shape == (h, w):
            field = _fill_nearest(arr.copy(), mid)
        else:
            raise ValueError(f"seed array has shape {arr.shape}, expected {(h, w)}")
    return np.clip(field, d_min, d_max)


# ---------------------------------------------------------------------------
# Refinement


class _RowSpline:
    """Cubic B-spline interpolation along the rows of an image.

    The warp only moves pixels along rows (rectified pair), so a 1-D spline
    along x is exact and four taps suffice.
    """

    def __init__(self, image: np.ndarray, clipped: np.ndarray | None = None):
        self.h, self.w = image.shape
        # float32 is ample for intensities and halves the memory traffic of the gathers.
        self.coef = ndimage.spline_filter1d(image.astype(np.float64), order=3, axis=1,
                                            mode="mirror").astype(np.float32).ravel()
        self.row_start = (np.arange(self.h) * self.w)[:, None]
        self.clipped_taps = self.clipped_near = None
        if clipped is not None and clipped.any():
            # Tap window i-1 .. i+2 of an interpolation at base index i, and the
            # same widened by the margin the warp may move before a rebuild.
            c = clipped.astype(np.uint8)
            self.clipped_taps = ndimage.maximum_filter1d(c, size=_SPLINE_TAPS, axis=1, origin=-1,
                                                         mode="nearest").astype(bool).ravel()
            self.clipped_near = ndimage.maximum_filter1d(c, size=_SPLINE_TAPS + 2 * CLIP_MASK_MARGIN_PX, axis=1,
                                                         origin=-1, mode="nearest").astype(bool).ravel()

    def clipped_at(self, xq: np.ndarray, near: bool = False) -> np.ndarray | None:
        """Where an interpolation at ``xq`` uses a clipped pixel, or comes within the margin of one
        (``near``); None if the image has none."""
        if self.clipped_taps is None:
            return None
        i = np.clip(np.floor(xq).astype(np.intp), 1, self.w - 3) + self.row_start
        return (self.clipped_near if near else self.clipped_taps)[i]

    def sample(self, xq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Values at positions ``xq[y, :]`` along each row, and where all four taps exist."""
        base = np.floor(xq)
        # The fraction is formed in float64 (positions reach 1e3 px) and only then narrowed.
        t = (xq - base).astype(np.float32)
        inside = (base >= 1) & (base <= self.w - 3)
        i = np.clip(base.astype(np.intp), 1, self.w - 3) + self.row_start
        t2 = t * t
        t3 = t2 * t
        u = 1.0 - t
        # Uniform cubic B-spline basis, times 6.
        val = u * u * u * self.coef[i - 1]
        val += (3.0 * t3 - 6.0 * t2 + 4.0) * self.coef[i]
        val += (3.0 * (t2 - t3 + t) + 1.0) * self.coef[i + 1]
        val += t3 * self.coef[i + 2]
        return val.astype(np.float64) / 6.0, inside


def _exponents(order: int) -> list[tuple[int, int]]:
    """Monomials ``xi**i * eta**j`` of a shape function of total degree <= order."""
    return [(i, deg - i) for deg in range(order + 1) for i in range(deg, -1, -1)]


class _Moments:
    """Subset sums of ``f * xi**i * eta**j`` at the subset centres, from box filters.

    ``xi, eta`` are pixel offsets from the centre divided by the subset
    half-width (so they lie in [-1, 1] and the normal matrix is well
    scaled). Each sum is obtained from box filters of ``f * x**a * y**b`` in
    global (image-centred) coordinates and the binomial expansion of
    ``(x - xc)**i``; float64 keeps the cancellation harmless.
    """

    def __init__(self, shape, half: int, cy: np.ndarray, cx: np.ndarray):
        h, w = shape
        self.half = half
        self.ksize = (2 * half + 1, 2 * half + 1)
        self.cy, self.cx = cy, cx
        self.xs = ((np.arange(w) - 0.5 * (w - 1)) / half)[None, :]
        self.ys = ((np.arange(h) - 0.5 * (h - 1)) / half)[:, None]
        self.xc = self.xs[0, cx]
        self.yc = self.ys[cy, 0]
        self._xc_pow = {0: 1.0}
        self._yc_pow = {0: 1.0}
        # Column and row weights of the raw moments, by power.
        self._xs_pow = {}
        self._ys_pow = {}

    def _pow(self, cache: dict, base: np.ndarray, k: int):
        if k not in cache:
            cache[k] = base**k
        return cache[k]

    def box(self, image: np.ndarray) -> np.ndarray:
        out = cv2.boxFilter(image, cv2.CV_64F, self.ksize, normalize=False, borderType=cv2.BORDER_REPLICATE)
        return out[self.cy, self.cx]

    def local(self, image: np.ndarray, exps) -> dict:
        """Local moments for every exponent pair in ``exps``."""
        need = {(a, b) for i, j in exps for a in range(i + 1) for b in range(j + 1)}
        raw = {}
        for b in sorted({b for _, b in need}):
            row_weighted = image * self._pow(self._ys_pow, self.ys, b) if b else image
            for a in sorted(a for a, bb in need if bb == b):
                raw[a, b] = self.box(row_weighted * self._pow(self._xs_pow, self.xs, a) if a else row_weighted)
        out = {}
        for i, j in exps:
            acc = 0.0
            for a in range(i + 1):
                for b in range(j + 1):
                    c = math.comb(i, a) * math.comb(j, b)
                    acc = acc + c * (self._pow(self._xc_pow, -self.xc, i - a)
                                     * self._pow(self._yc_pow, -self.yc, j - b)) * raw[a, b]
            out[i, j] = acc
        return out


@dataclasses.dataclass
class _Solution:
    """One linearised fit at all subset centres."""

    coef: np.ndarray       # (K, n) shape coefficients, disparity relative to d_ref
    clipped: np.ndarray    # (K,) fraction of the subset left out as clipped
    resid_var: np.ndarray  # (K,) residual variance per pixel of the intensity match
    zncc: np.ndarray       # (K,)
    covered: np.ndarray    # (K,) subset and its warp inside both images
    solved: np.ndarray     # (K,) finite solution


class _Refiner:
    """State of the subset refinement of one rectified pair (reference = left).

    The linearisation uses the x-gradient of the *left* image (as the
    inverse-compositional form of Gauss-Newton does). Noise of the warped right
    image, smoothed by an interpolation that depends on the sub-pixel position,
    then never multiplies itself in the normal equations; with the right
    image's own gradient it does, and pulls estimates towards half-pixel
    positions (0.016 px at quarter-pixel shifts with 1 % noise, measured). The
    normal matrix is also fixed, so it is factorised once. Where the disparity
    varies, the left gradient is off by the factor ``1 - dd/dx``, which only
    slows convergence: the fixed point is unchanged.

    Clipped pixels (saturated or black) break the intensity model and are
    left out of every subset sum: those of the left image, with the pixels
    whose gradient uses them, and those of the right image where the warp
    reads them. The latter move with the warp, so when the right image has
    clipped pixels the left-image sums are rebuilt every iteration.
    """

    def __init__(self, left: np.ndarray, right: np.ndarray, subset_px: int, order: int,
                 cy: np.ndarray, cx: np.ndarray, x_offset: int = 0, clip_levels=None):
        # ``left`` may be a crop starting at column ``x_offset`` of the right image's frame.
        self.L = left.astype(np.float64)
        clipped_r = None
        self.weight_l = None
        if clip_levels is not None:
            lo, hi = clip_levels
            clipped_l = (left <= lo) | (left >= hi)
            clipped_r = (right <= lo) | (right >= hi)
            if clipped_l.any():
                reach = _DERIVATIVE_KERNEL.shape[1]
                near = ndimage.maximum_filter1d(clipped_l.astype(np.uint8), size=reach, axis=1, mode="nearest")
                self.weight_l = (near == 0).astype(np.float64)
        self.spline = _RowSpline(right, clipped_r)
        self.half = subset_px // 2
        self.n_pix = float((2 * self.half + 1) ** 2)
        self.exps = exps = _exponents(order)
        self.exps2 = sorted({(i1 + i2, j1 + j2) for i1, j1 in exps for i2, j2 in exps})
        self.mom = _Moments(self.L.shape, self.half, cy, cx)
        self.X = (np.arange(self.L.shape[1], dtype=np.float64) + x_offset)[None, :]
        self.g = cv2.filter2D(self.L, cv2.CV_64F, _DERIVATIVE_KERNEL, borderType=cv2.BORDER_REPLICATE)
        off = np.arange(-self.half, self.half + 1) / self.half
        xi, eta = np.meshgrid(off, off)
        phi = np.stack([(xi**i * eta**j).ravel() for i, j in exps])
        # Moments of a full subset of unit gradient energy, and the variance of
        # its centre value relative to a plain mean (1 for the affine model).
        self.uniform_full = phi @ phi.T
        self.uniform_inflation = float(self.n_pix * np.linalg.inv(self.uniform_full)[0, 0])
        self._mask_r = None
        if self.spline.clipped_taps is None:
            self._left_sums(self.weight_l)
        # Otherwise the first solve builds the sums with the right image's mask.

    def _left_sums(self, weight: np.ndarray | None) -> None:
        """Subset sums of the left image and the normal matrices, for pixel weights (None: all 1)."""
        mom, exps = self.mom, self.exps
        n = len(exps)
        self.weight = weight
        gw = self.g if weight is None else self.g * weight
        lw = self.L if weight is None else self.L * weight
        self.gw = gw
        self.n_w = np.full(len(mom.cy), self.n_pix) if weight is None else mom.box(weight)
        self.sum_l = mom.box(lw)
        with np.errstate(divide="ignore", invalid="ignore"):
            var_l = mom.box(self.L * lw) / self.n_w - (self.sum_l / self.n_w) ** 2
        self.var_l = np.maximum(np.nan_to_num(var_l), 0.0)
        m_g2 = mom.local(self.g * gw, self.exps2)
        m_g = mom.local(gw, exps)
        self.m_gl = mom.local(gw * self.L, exps)
        # Normal matrix of the unknowns (coefficients, -offset) with regressors (g phi, 1),
        # stored as (n + 1, n + 1, K) so that every element is a contiguous vector.
        a = np.empty((n + 1, n + 1, len(mom.cy)))
        for p, (i1, j1) in enumerate(exps):
            for q, (i2, j2) in enumerate(exps):
                a[p, q] = m_g2[i1 + i2, j1 + j2]
            a[p, n] = a[n, p] = m_g[i1, j1]
        a[n, n] = self.n_w
        self.normal = a
        self.chol, self.solvable = _cholesky(a)
        with np.errstate(invalid="ignore", divide="ignore"):
            self.inv00 = np.where(self.solvable, _cho_inv00(self.chol), np.inf)
            self.energy = m_g2[0, 0] - m_g[0, 0] ** 2 / self.n_w

    def solve(self, field: np.ndarray, d_ref: float) -> _Solution:
        """One linearised subset fit about the warp ``field`` (H, W)."""
        mom, exps, npx = self.mom, self.exps, self.n_pix
        n = len(exps)
        xq = self.X - field
        rw, inside = self.spline.sample(xq)
        # The right image's clipped pixels move with the warp. The mask leaves
        # out a margin around them, so the left sums need rebuilding only when
        # the warp reads a clipped pixel outside the current mask.
        if self.spline.clipped_taps is not None and (
                self._mask_r is None or (self.spline.clipped_at(xq) & ~self._mask_r).any()):
            self._mask_r = self.spline.clipped_at(xq, near=True)
            weight = (~self._mask_r).astype(np.float64)
            if self.weight_l is not None:
                weight *= self.weight_l
            self._left_sums(weight)
        n_w, gw = self.n_w, self.gw
        rww = rw if self.weight is None else rw * self.weight
        dr = field - d_ref
        m_gr = mom.local(gw * rw, exps)
        m_g2d = mom.local(gw * self.g * dr, exps)
        sum_r = mom.box(rww)
        sum_gd = mom.box(gw * dr)
        covered = mom.box(inside.astype(np.float64)) >= npx - 0.5
        with np.errstate(divide="ignore", invalid="ignore"):
            var_r = np.maximum(mom.box(rw * rww) / n_w - (sum_r / n_w) ** 2, 0.0)
            cov = mom.box(self.L * rww) / n_w - self.sum_l * sum_r / n_w**2
            gain = np.sqrt(self.var_l / var_r)
            zncc = cov / np.sqrt(self.var_l * var_r)
        # Model L = a R(x - m) + b, linearised about the warp:
        # g (m - d_ref) - b = a R_w + g (d - d_ref) - L.
        rhs = np.empty((n + 1, len(sum_r)))
        for p, e in enumerate(exps):
            rhs[p] = gain * m_gr[e] + m_g2d[e] - self.m_gl[e]
        rhs[n] = gain * sum_r + sum_gd - self.sum_l
        coef = _cho_solve(self.chol, rhs)[:n].T
        with np.errstate(invalid="ignore", divide="ignore"):
            # Residual of the zero-normalised match, N var_L 2 (1 - zncc), per degree of freedom.
            resid_var = 2.0 * self.var_l * np.clip(1.0 - zncc, 0.0, None) * n_w / (n_w - n - 1)
            solved = self.solvable & (gain > 0) & np.isfinite(coef).all(axis=1) & (n_w > n + 1)
        return _Solution(coef, 1.0 - n_w / npx, resid_var, zncc, covered, solved)

    def uncertainty(self, sol: _Solution, noise_var: float) -> tuple[np.ndarray, np.ndarray]:
        """Predicted variance of the centre disparity and its texture inflation.

        Image noise adds ``kappa * noise_var`` of gradient energy to every
        pixel that carries no information about the shift (the two cameras'
        noise is independent). In a blank area that noise energy would pass
        for texture and make a subset that only has texture at one edge look
        well conditioned, so it is removed from the normal matrix first.

        Returns
        -------
        var0 : ndarray
            ``resid_var * inv(A_signal)[0, 0]``, px^2 (inf where the signal
            part of the normal matrix is not positive definite).
        inflation : ndarray
            ``var0`` relative to the same signal energy spread evenly over a
            full subset (about 1 for good texture; large when the texture, or
            the unclipped part of the subset, lies to one side of the point).
        """
        n = len(self.exps)
        noise_energy = _DERIVATIVE_NOISE_GAIN * noise_var
        a = self.normal.copy()
        if self.weight is None:
            a[:n, :n] -= noise_energy * self.uniform_full[:, :, None]
        else:
            m_w = self.mom.local(self.weight, self.exps2)
            for p, (i1, j1) in enumerate(self.exps):
                for q, (i2, j2) in enumerate(self.exps):
                    a[p, q] -= noise_energy * m_w[i1 + i2, j1 + j2]
        low, pd = _cholesky(a)
        a_inv00 = np.where(pd, _cho_inv00(low), np.inf)
        signal = self.energy - self.n_w * noise_energy
        with np.errstate(invalid="ignore", over="ignore"):
            var0 = np.where(pd, sol.resid_var * a_inv00, np.inf)
            inflation = np.where(pd & (signal > 0), a_inv00 * signal / self.uniform_inflation, np.inf)
        return var0, inflation


def _cholesky(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cholesky factors of a stack of small symmetric matrices, and which are positive definite.

    ``a`` has shape (m, m, K): K matrices, each element a contiguous vector.
    Written out over the (small) matrix size and vectorised over the stack:
    numpy's batched routines stop at the first failure, and an eigenvalue test
    costs several times more. Factors of matrices that are not positive
    definite are finite garbage and must be masked with the returned flags.
    Only the lower triangle of the factor is set.
    """
    m = a.shape[0]
    low = np.empty_like(a)
    pd = np.isfinite(a).all(axis=(0, 1))
    with np.errstate(invalid="ignore", over="ignore"):
        for j in range(m):
            s = a[j, j] - np.einsum("ik,ik->k", low[j, :j], low[j, :j])
            pd &= s > 0
            d = np.sqrt(np.where(s > 0, s, 1.0))
            low[j, j] = d
            for i in range(j + 1, m):
                low[i, j] = (a[i, j] - np.einsum("ik,ik->k", low[i, :j], low[j, :j])) / d
    return low, pd


def _forward(low: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``low @ y = b`` for each matrix of the stack (b: (m, K))."""
    y = np.empty_like(b)
    # Factors of rejected (not positive definite) matrices may overflow; their
    # results are masked by the callers.
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for i in range(b.shape[0]):
            y[i] = (b[i] - np.einsum("jk,jk->k", low[i, :i], y[:i])) / low[i, i]
    return y


def _cho_solve(low: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Solve ``(low @ low.T) @ x = b`` for each matrix of the stack (b: (m, K))."""
    y = _forward(low, b)
    x = np.empty_like(b)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        for i in range(b.shape[0] - 1, -1, -1):
            x[i] = (y[i] - np.einsum("jk,jk->k", low[i + 1:, i], x[i + 1:])) / low[i, i]
    return x


def _cho_inv00(low: np.ndarray) -> np.ndarray:
    """Element (0, 0) of the inverse: the squared norm of ``inv(low) @ e0``."""
    e0 = np.zeros(low.shape[1:])
    e0[0] = 1.0
    y = _forward(low, e0)
    with np.errstate(invalid="ignore", over="ignore"):
        return np.einsum("ik,ik->k", y, y)


def _grid_axis(size: int, half: int, step: int) -> np.ndarray:
    """Sample positions along one axis whose subsets fit in the image."""
    return np.arange(half, size - half, step)


def _upsample(values: np.ndarray, gx: np.ndarray, gy: np.ndarray, shape) -> np.ndarray:
    """Bilinear full-resolution field from values on the regular sample grid.

    Beyond the outermost samples (the outer half of the edge subsets) the
    field is extrapolated linearly: held constant it would be off by the
    field's slope times half a subset there (1 px for a slope of 0.07) and
    spoil those subsets' residuals.
    """
    h, w = shape
    step_x = gx[1] - gx[0] if len(gx) > 1 else 1
    step_y = gy[1] - gy[0] if len(gy) > 1 else 1
    pad_x = int(math.ceil(gx[0] / step_x)) + 1 if len(gx) > 1 else 0
    pad_y = int(math.ceil(gy[0] / step_y)) + 1 if len(gy) > 1 else 0
    pad_x = max(pad_x, int(math.ceil((w - 1 - gx[-1]) / step_x)) + 1 if len(gx) > 1 else 0)
    pad_y = max(pad_y, int(math.ceil((h - 1 - gy[-1]) / step_y)) + 1 if len(gy) > 1 else 0)
    # Odd reflection continues the edge slope (exact for a linear field).
    padded = np.pad(values, ((min(pad_y, len(gy) - 1),) * 2, (min(pad_x, len(gx) - 1),) * 2),
                    mode="reflect", reflect_type="odd")
    oy = min(pad_y, len(gy) - 1)
    ox = min(pad_x, len(gx) - 1)
    mx = np.broadcast_to(((np.arange(w) - gx[0]) / step_x + ox)[None, :], (h, w)).astype(np.float32)
    my = np.broadcast_to(((np.arange(h) - gy[0]) / step_y + oy)[:, None], (h, w)).astype(np.float32)
    out = cv2.remap(padded.astype(np.float32), mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    return out.astype(np.float64)


@dataclasses.dataclass
class _Result:
    gx: np.ndarray
    gy: np.ndarray
    field: np.ndarray      # (H, W - x0) last warp field of the used columns
    x0: int                # first used column of the left image
    sol: _Solution
    refiner: _Refiner
    textured: np.ndarray
    d_ref: float
    iterations: int
    noise_var: float       # left-image noise variance used for the corrections


def _first_column(d_min: float, width: int, subset_px: int) -> int:
    """First left-image column worth processing: pixels left of ``d_min`` have no partner."""
    return int(np.clip(np.floor(d_min), 0, max(width - subset_px, 0)))


def _noise_var(sol: _Solution, usable: np.ndarray) -> float:
    """Left-image noise variance from the match residuals of usable subsets."""
    if not usable.any():
        return 0.0
    # The residual holds the noise of both images; the left one's share is half.
    return LEFT_NOISE_SHARE * float(np.median(sol.resid_var[usable]))


def _iterate(left, right, seed_full, subset_px, step_px, order, d_min, d_max, min_texture, max_inflation,
             iterations, tol_px, max_step_px, extra_cy, extra_cx, clip_levels, max_clipped, max_misfit,
             noise_std) -> _Result:
    """Gauss-Newton on the regular grid (the field) plus extra centres (explicit points)."""
    h, w = left.shape
    half = subset_px // 2
    x0 = _first_column(d_min, w, subset_px)
    gx, gy = _grid_axis(w - x0, half, step_px), _grid_axis(h, half, step_px)
    if len(gx) == 0 or len(gy) == 0:
        raise ValueError(f"image of {w} x {h} px is smaller than one subset of {subset_px} px")
    ggy, ggx = np.meshgrid(gy, gx, indexing="ij")
    n_grid = ggx.size
    cy = np.concatenate([ggy.ravel(), extra_cy]).astype(np.intp)
    cx = np.concatenate([ggx.ravel(), np.asarray(extra_cx) - x0]).astype(np.intp)
    refiner = _Refiner(left[:, x0:], right, subset_px, order, cy, cx, x_offset=x0, clip_levels=clip_levels)
    field = seed_full[:, x0:]
    grid = field[ggy, ggx].astype(np.float64).ravel()
    # Moments are taken relative to a typical disparity to keep them small.
    d_ref = float(np.median(grid))
    done = 0
    sol = None
    textured = steer = None
    for done in range(1, iterations + 1):
        sol = refiner.solve(field, d_ref)
        if textured is None:
            textured = refiner.var_l >= min_texture**2
            # Before the noise is known, steer only with subsets whose texture
            # surrounds them (raw gradient energy); the final test is stricter.
            with np.errstate(invalid="ignore"):
                steer = textured & (refiner.inv00 * refiner.energy <= max_inflation * refiner.uniform_inflation)
            steer = steer[:n_grid]
        usable = textured & sol.solved & sol.covered & (sol.clipped <= max_clipped)
        ok = steer & usable[:n_grid]
        new = d_ref + sol.coef[:n_grid, 0]
        step = np.where(ok, np.clip(new - grid, -max_step_px, max_step_px), 0.0)
        grid = np.clip(grid + step, d_min, d_max)
        # A step well below a point's own noise no longer matters. Subsets the
        # model does not fit (depth steps) wander and must not hold up the end;
        # they still move, since a poor seed also leaves a large residual.
        typical = np.median(sol.resid_var[usable]) if usable.any() else np.inf
        with np.errstate(invalid="ignore"):
            noise = np.sqrt(sol.resid_var[:n_grid] * refiner.inv00[:n_grid])
            fits = sol.resid_var[:n_grid] <= (np.inf if max_misfit is None else max_misfit) * typical
        settled = np.abs(step) < np.maximum(tol_px, CONVERGED_NOISE_FRACTION * noise)
        judged = ok & fits
        if not judged.any() or np.mean(settled[judged]) >= CONVERGED_QUANTILE:
            break
        # Where a subset cannot be fitted, continue the field from its fitted
        # neighbours: a stale seed there would warp texture into the blank
        # part of a neighbouring subset and corrupt its gain.
        if ok.any():
            grid = np.where(ok, grid, _fill_nearest(np.where(ok, grid, np.nan).reshape(ggx.shape), d_ref).ravel())
        field = _upsample(grid.reshape(ggx.shape), gx, gy, field.shape)
    noise_var = _noise_var(sol, usable) if noise_std is None else float(noise_std) ** 2
    return _Result(gx + x0, gy, field, x0, sol, refiner, textured, d_ref, done, noise_var)


def _clip_levels(left: np.ndarray, right: np.ndarray, levels):
    """Resolve the ``clip_levels`` argument to (low, high) or None."""
    if levels is None:
        return None
    if isinstance(levels, str):
        if levels != "auto":
            raise ValueError(f"clip_levels must be 'auto', (low, high) or None, got {levels!r}")
        if not (np.issubdtype(left.dtype, np.integer) and np.issubdtype(right.dtype, np.integer)):
            return None
        info = np.iinfo(np.promote_types(left.dtype, right.dtype))
        return float(info.min), float(info.max)
    lo, hi = (float(v) for v in levels)
    if not hi > lo:
        raise ValueError(f"clip_levels need low < high, got {levels}")
    return lo, hi


def _evaluate(coef: np.ndarray, exps, d_ref: float, dx: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """Disparity from the shape functions at offsets (dx, dy) (in half-subset units) from the centres."""
    out = np.zeros(len(dx))
    for p, (i, j) in enumerate(exps):
        out = out + coef[:, p] * dx**i * dy**j
    return d_ref + out


def correlate(left: np.ndarray, right: np.ndarray, subset_px: int = DEFAULT_SUBSET_PX,
              step_px: int = DEFAULT_STEP_PX, d_min: float | None = None, d_max: float | None = None,
              seed="sgbm", iterations: int = DEFAULT_ITERATIONS, min_zncc: float = DEFAULT_MIN_ZNCC, *,
              points: tuple[np.ndarray, np.ndarray] | None = None, shape_order: int = 2,
              min_texture: float | None = None, max_inflation: float = DEFAULT_MAX_INFLATION,
              max_std_px: float | None = DEFAULT_MAX_STD_PX, noise_std: float | None = None,
              max_misfit: float | None = DEFAULT_MAX_MISFIT,
              clip_levels="auto", max_clipped_fraction: float = DEFAULT_MAX_CLIPPED_FRACTION,
              tol_px: float = DEFAULT_TOL_PX, max_step_px: float = DEFAULT_MAX_STEP_PX,
              lr_check_px: float | None = None) -> Disparity:
    """Sub-pixel disparity of a rectified pair by subset correlation.

    Parameters
    ----------
    left, right : ndarray, shape (H, W)
        Rectified grey images, same shape (any numeric type).
    subset_px : int
        Side of the square subset, px (odd; about three speckle diameters).
    step_px : int
        Spacing of the regular sample grid, px. Samples start half a subset
        from the top edge and from column ``max(0, floor(d_min))`` (left of it
        no pixel has a partner in the right image).
    d_min, d_max : float, optional
        Disparity search range, px (from the rig geometry and the depth
        range). Default 0 to :data:`DEFAULT_D_MAX_FRACTION` of the width; a
        tight range is faster and more robust.
    seed : "sgbm", float or ndarray (H, W)
        Starting disparity: SGBM on a downscaled pair, a constant, or a field.
    iterations : int
        Maximum number of Gauss-Newton iterations.
    min_zncc : float
        Lowest accepted zero-normalised cross-correlation.
    points : (x, y) arrays, optional
        Explicit sample positions in the left image, px; returned in that
        order instead of the grid. Each uses the subset centred on the
        nearest pixel and evaluates its shape function at the exact position.
    shape_order : {1, 2}
        Disparity model within a subset: 1 affine (default, lowest noise),
        2 quadratic (follows curvature within the subset, about twice the
        noise).
    min_texture : float, optional
        Lowest accepted subset intensity standard deviation, image units.
        Default: :data:`DEFAULT_TEXTURE_FRACTION` of the left image's robust
        range while iterating, and at least :data:`DEFAULT_TEXTURE_SNR` times
        the image noise for the final decision.
    max_inflation : float
        Largest accepted variance inflation of a point's disparity by uneven
        texture in its subset (1 = texture spread evenly; see
        :data:`DEFAULT_MAX_INFLATION`).
    max_std_px : float or None
        Largest accepted predicted disparity standard deviation, px.
    max_misfit : float or None
        Largest accepted misfit (residual variance over the noise-only
        expectation; see :data:`DEFAULT_MAX_MISFIT`).
    noise_std : float, optional
        Standard deviation of the left image's noise (image units). Default:
        estimated from the match residuals, assuming both cameras are equally
        noisy.
    clip_levels : "auto", (low, high) or None
        Pixels at or beyond these intensities are clipped (saturated or
        black) and break the intensity model. "auto": the limits of an
        integer image type (none for float images); None: no check.
    max_clipped_fraction : float
        Largest accepted fraction of clipped pixels in a subset (either image).
    tol_px : float
        Convergence tolerance on the update, px.
    max_step_px : float
        Largest update per iteration, px.
    lr_check_px : float, optional
        If given, also match right-to-left and reject points whose two
        disparities differ by more than this, px (doubles the run time).

    Returns
    -------
    Disparity
    """
    left = np.asarray(left)
    right = np.asarray(right)
    if left.ndim != 2 or left.shape != right.shape:
        raise ValueError(f"need two grey images of one shape, got {left.shape} and {right.shape}")
    if subset_px < 3 or subset_px % 2 == 0:
        raise ValueError(f"subset_px must be odd and >= 3, got {subset_px}")
    if step_px < 1:
        raise ValueError(f"step_px must be >= 1, got {step_px}")
    if shape_order not in (1, 2):
        raise ValueError(f"shape_order must be 1 or 2, got {shape_order}")
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    h, w = left.shape
    d_min = 0.0 if d_min is None else float(d_min)
    d_max = DEFAULT_D_MAX_FRACTION * w if d_max is None else float(d_max)
    if not d_max > d_min:
        raise ValueError(f"need d_max > d_min, got [{d_min}, {d_max}]")
    clip_levels = _clip_levels(left, right, clip_levels)
    texture_from_noise = min_texture is None
    if texture_from_noise:
        lo, hi = np.percentile(left, TEXTURE_RANGE_PERCENTILES)
        min_texture = DEFAULT_TEXTURE_FRACTION * float(hi - lo)
    half = subset_px // 2

    if points is not None:
        px = np.asarray(points[0], dtype=np.float64).ravel()
        py = np.asarray(points[1], dtype=np.float64).ravel()
        if px.shape != py.shape:
            raise ValueError("points: x and y need the same length")
        x_lo = _first_column(d_min, w, subset_px) + half
        with np.errstate(invalid="ignore"):
            inside = ((np.rint(px) >= x_lo) & (np.rint(px) < w - half)
                      & (np.rint(py) >= half) & (np.rint(py) < h - half))
        ecx = np.where(inside, np.rint(px), x_lo).astype(np.intp)
        ecy = np.where(inside, np.rint(py), half).astype(np.intp)
    else:
        ecx = ecy = np.zeros(0, dtype=np.intp)

    seed_full = _seed_field(left, right, seed, d_min, d_max, subset_px)
    res = _iterate(left, right, seed_full, subset_px, step_px, shape_order, d_min, d_max, min_texture,
                   max_inflation, iterations, tol_px, max_step_px, ecy, ecx, clip_levels, max_clipped_fraction,
                   max_misfit, noise_std)
    sol, refiner, noise_var = res.sol, res.refiner, res.noise_var
    var0, inflation = refiner.uncertainty(sol, noise_var)
    textured = res.textured
    if texture_from_noise:
        textured = textured & (refiner.var_l >= DEFAULT_TEXTURE_SNR**2 * noise_var)

    exps = _exponents(shape_order)
    n_grid = len(res.gx) * len(res.gy)
    if points is None:
        sel = slice(0, n_grid)
        gyy, gxx = np.meshgrid(res.gy, res.gx, indexing="ij")
        x_out, y_out = gxx.astype(np.float64), gyy.astype(np.float64)
        dx = dy = np.zeros(n_grid)
        border = np.zeros(n_grid, dtype=bool)
    else:
        sel = slice(n_grid, None)
        x_out, y_out = px, py
        dx, dy = (px - ecx) / half, (py - ecy) / half
        border = ~inside
    shape = x_out.shape
    disp = _evaluate(sol.coef[sel], exps, res.d_ref, dx, dy)
    std = np.sqrt(var0[sel])
    zncc = sol.zncc[sel]
    with np.errstate(divide="ignore", invalid="ignore"):
        misfit = sol.resid_var[sel] * LEFT_NOISE_SHARE / noise_var

    reject = np.zeros(disp.shape, dtype=np.uint16)
    with np.errstate(invalid="ignore"):
        reject[border | ~sol.covered[sel]] |= REJECT_BORDER
        reject[~textured[sel]] |= REJECT_TEXTURE
        reject[~(inflation[sel] <= max_inflation)] |= REJECT_UNEVEN
        reject[~sol.solved[sel]] |= REJECT_SOLVE
        reject[~(sol.clipped[sel] <= max_clipped_fraction)] |= REJECT_CLIPPED
        reject[~(zncc >= min_zncc)] |= REJECT_ZNCC
        if max_misfit is not None:
            reject[~(misfit <= max_misfit)] |= REJECT_MISFIT
        if max_std_px is not None:
            reject[~(std <= max_std_px)] |= REJECT_NOISE
        reject[~((disp >= d_min) & (disp <= d_max))] |= REJECT_RANGE
    if lr_check_px is not None:
        full_field = np.pad(res.field, ((0, 0), (res.x0, 0)), mode="edge")
        back = _reverse_disparity(left, right, full_field, x_out.ravel() - disp, y_out.ravel(),
                                  subset_px=subset_px, step_px=step_px, d_min=d_min, d_max=d_max,
                                  iterations=iterations, min_zncc=min_zncc, shape_order=shape_order,
                                  min_texture=None if texture_from_noise else min_texture,
                                  max_inflation=max_inflation, max_std_px=max_std_px, max_misfit=max_misfit,
                                  noise_std=noise_std, clip_levels=clip_levels,
                                  max_clipped_fraction=max_clipped_fraction, tol_px=tol_px,
                                  max_step_px=max_step_px)
        with np.errstate(invalid="ignore"):
            reject[~(np.abs(back - disp) <= lr_check_px)] |= REJECT_LR
    valid = reject == 0
    disp = np.where(valid, disp, np.nan)
    return Disparity(x_px=x_out, y_px=y_out, disparity_px=disp.reshape(shape), zncc=zncc.reshape(shape),
                     texture=np.sqrt(refiner.var_l[sel]).reshape(shape), disparity_std_px=std.reshape(shape),
                     misfit=misfit.reshape(shape), valid=valid.reshape(shape), reject=reject.reshape(shape),
                     subset_px=int(subset_px), shape_order=int(shape_order), iterations=int(res.iterations),
                     noise_std=float(np.sqrt(noise_var)))


def _reverse_disparity(left, right, field, xr, yr, **kwargs) -> np.ndarray:
    """Right-to-left disparity at right-image positions (xr, yr), NaN where it fails.

    Both images are mirrored so the right image becomes the reference of an
    ordinary left-to-right match (disparities stay positive). ``kwargs`` are
    the forward match's settings, so a point passes the check only if both
    directions accept it.
    """
    h, w = left.shape
    rows = np.broadcast_to(np.arange(h, dtype=np.float64)[:, None], (h, w))
    x = np.arange(w, dtype=np.float64)[None, :]
    # Disparity seen from the right image: d_R(x) = d_L(x + d_R(x)); fixed-point
    # passes converge quickly because the field's slope is small.
    seed_r = field.copy()
    for _ in range(REVERSE_SEED_PASSES):
        seed_r = ndimage.map_coordinates(field, [rows, np.clip(x + seed_r, 0, w - 1)], order=1, mode="nearest")
    ok = np.isfinite(xr) & np.isfinite(yr)
    xm = np.where(ok, (w - 1) - xr, 0.0)
    ym = np.where(ok, yr, 0.0)
    rev = correlate(np.ascontiguousarray(right[:, ::-1]), np.ascontiguousarray(left[:, ::-1]),
                    seed=np.ascontiguousarray(seed_r[:, ::-1]), points=(xm, ym), **kwargs)
    return np.where(ok, rev.disparity_px, np.nan)
