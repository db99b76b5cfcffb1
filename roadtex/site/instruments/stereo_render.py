"""Rendering of the virtual stereo rig's images: road views and calibration-target views.

Road views
    The section's true surface is evaluated once, on a regular grid (default
    step 0.25 mm, so texture down to 0.5 mm wavelength is present) covering
    the cameras' footprint, together with its labels, sett indices, albedo
    (:mod:`roadtex.site.albedo`) and Lambertian shading. Each camera ray
    (2 x 2 rays per pixel for anti-aliasing) is intersected with the height
    field by the fixed-point iteration ``z_{k+1} = h(x(z_k), y(z_k))`` with
    bilinear look-up, relaxed by a secant estimate of the surface slope along
    the ray: the rays are nearly vertical, so the iteration contracts wherever
    the surface slope times the ray's horizontal slope is below one (sett
    tops, ramp plates, floor). The pixel-centre rays are converged first and
    seed their sub-samples.

    Occlusion is ignored: a ray takes the fixed point it converges to, which
    near a joint wall can be a spot of the joint floor that the sett hides
    from the camera. Only rays that do not converge (they hop between the sett
    and the joint floor) are resolved by marching down the ray to its first
    crossing, which is what the camera sees there. Cast shadows and
    inter-reflections are ignored too. Both affect joints and sett walls
    only, which correlation cannot match reliably anyway (what one camera of
    the pair sees there the other does not).

    Because the surface is Lambertian its radiance does not depend on the
    viewing direction, so radiance is computed on the surface grid and
    looked up at the hit points.

Calibration views
    An asymmetric circle grid (black circles on a white board, OpenCV layout)
    rendered by ray-plane intersection, 4 x 4 supersampled at every pixel
    where the board pattern changes, under uniform illumination.

Sensor model (both)
    Exposure gain, Gaussian blur (optics and pixel cross-talk), photon shot
    noise and read noise, optional gamma, 8-bit quantisation with clipping.

Frames: road views work in the section frame (x along, y lateral left, z
up); calibration views in whatever frame the camera and board poses share
(normally the rig frame of :class:`StereoRig`, whose cameras carry rig-frame
poses). All lengths are metres, angles radians.
"""

from __future__ import annotations

import dataclasses

import cv2
import numpy as np
from scipy import ndimage

from roadtex.site.albedo import SurfaceAlbedo
from roadtex.site.instruments.stereo_camera import Camera, RigPose, StereoRig, rig_pose_over_road, rot_z
from roadtex.site.sections import STONE, GridSampler, Section

# 8-bit camera output.
FULL_SCALE_DN = 255
# Border rays per image side used to bound the ground footprint of a camera.
_FOOTPRINT_RAYS_PER_SIDE = 33
# Sett indices are looked up on a sub-grid of the surface grid (every n-th node in both
# axes) and spread over the connected stone region; regions whose samples disagree
# (touching setts) or that hold no sample are evaluated node by node.
_SETT_SAMPLE_STRIDE = 8
# Ray directions cached per camera intrinsics and sampling; a few entries cover a rig's
# two cameras for both road and calibration rendering.
_RAY_CACHE_SIZE = 4
_RAY_CACHE: dict = {}
# A ray has converged once its height misfit is below this: 1 um moves a hit by under
# 0.5 um sideways, 1/600 of a pixel.
_CONVERGED_M = 1e-6
# Clip range of the secant relaxation factor of the ray iteration: wide enough for slopes
# of -3 to +0.75 along the ray, narrow enough that a wall cannot throw a ray far.
_SECANT_RELAXATION = (0.25, 4.0)
# The ray iteration compacts its work set when less than this share of it is still moving.
_COMPACT_FRACTION = 0.6
# Margin of the first, coarse footprint (from rays meeting z = 0): the footprint moves by
# about 0.4 x the relief at the image corners, so 30 mm covers relief of +-75 mm.
_COARSE_MARGIN_M = 0.03
# Relative tolerance on lengths in pose counting (floating-point slack only).
_LENGTH_TOLERANCE = 1e-9
# Points on each circle's rim checked for visibility when placing calibration boards.
_RIM_POINTS = 16
# Attempts at a random board pose before the pose's tilt and offset are reduced, the factor
# they are reduced by, and how many times.
_POSE_ATTEMPTS = 200
_POSE_SHRINK = 0.7
_POSE_SHRINK_ROUNDS = 3
# Board-centre offsets are drawn within this share of the half field at the board's distance
# (the board itself covers about half the field).
_POSE_REACH = 0.4


@dataclasses.dataclass(frozen=True)
class RenderParams:
    """Rendering and sensor parameters.

    Attributes
    ----------
    supersample : int
        Rays per pixel along each axis for road views (anti-aliasing).
    grid_step_m : float
        Step of the surface grid; the surface is evaluated with ``step_m`` equal
        to it, so waves shorter than twice the step are left out.
    ray_iterations : int
        Iterations of the ray/height-field intersection at the pixel centres.
    subsample_iterations : int
        Iterations of the sub-sample rays, which start from the interpolated
        pixel-centre heights and their pixel's relaxation, so most converge in
        two or three.
    subsample_tolerance_m : float
        Height misfit at which a sub-sample ray counts as converged (5 um
        moves the radiance look-up by under 3 um, 1 % of a pixel).
    ray_secant : bool
        Relax the fixed-point iteration with a secant slope estimate (see
        :meth:`_RayBundle.intersect`); False gives the plain iteration.
    march_steps, bisection_steps : int
        Rays the iteration leaves unconverged (at joint walls) are marched down
        the patch's height range in this many steps to their first crossing,
        then bisected (see :meth:`_RayBundle.first_hit`).
    light_direction : (float, float, float)
        Direction towards the light in the section frame (normalised internally).
    ambient : float
        Share of the illumination a level surface receives from ambient light.
    exposure : float
        Gain from reflectance to full-scale signal for road views (with level
        shading 1, reflectance ``1 / exposure`` saturates).
    blur_sigma_px : float
        Standard deviation of the Gaussian point spread function.
    read_noise_fs : float
        Read noise as a fraction of full scale.
    full_well_e : float
        Electrons at full scale, setting the shot noise ``sqrt(signal / full_well_e)``.
    gamma : float
        Output gamma (1 = linear, as set for measurement).
    footprint_margin_m : float
        Margin added around the footprint of the surface grid.
    height_pad_m : float
        Margin on the coarse height range when bounding the footprint (texture
        and joints the coarse look-up misses).
    coarse_step_m : float
        Step of the coarse look-up of the section's height range.
    calibration_supersample : int
        Rays per pixel along each axis at pattern edges of calibration views.
    calibration_exposure : float
        Gain of calibration views (uniform lab lighting).
    calibration_background : float
        Reflectance of what surrounds the calibration board.
    """

    supersample: int = 2
    grid_step_m: float = 0.25e-3
    ray_iterations: int = 8
    subsample_iterations: int = 8
    subsample_tolerance_m: float = 5e-6
    ray_secant: bool = True
    march_steps: int = 48
    bisection_steps: int = 12
    light_direction: tuple[float, float, float] = (0.35, 0.25, 1.0)
    ambient: float = 0.3
    exposure: float = 1.3
    blur_sigma_px: float = 0.6
    read_noise_fs: float = 0.006
    full_well_e: float = 8000.0
    gamma: float = 1.0
    footprint_margin_m: float = 0.005
    height_pad_m: float = 0.004
    coarse_step_m: float = 0.005
    calibration_supersample: int = 4
    calibration_exposure: float = 0.95
    calibration_background: float = 0.45

    def __post_init__(self):
        if self.supersample < 1 or self.calibration_supersample < 1:
            raise ValueError("supersampling factors must be at least 1")
        if self.grid_step_m <= 0 or self.ray_iterations < 1:
            raise ValueError("grid_step_m must be positive and ray_iterations at least 1")
        if not 0 <= self.ambient <= 1:
            raise ValueError("ambient must lie in [0, 1]")
        if self.light_direction[2] <= 0:
            raise ValueError("the light must be above the road (positive z component)")


# --------------------------------------------------------------------------- sensor


def expose(radiance: np.ndarray, rng: np.random.Generator, params: RenderParams, exposure: float) -> np.ndarray:
    """Sensor model: gain, blur, shot and read noise, gamma, 8-bit quantisation.

    Parameters
    ----------
    radiance : ndarray (height, width)
        Scene radiance per pixel in reflectance units.
    rng : numpy.random.Generator
        Source of the noise.
    params : RenderParams
    exposure : float
        Gain to full-scale units.

    Returns
    -------
    ndarray of uint8
    """
    s = exposure * np.asarray(radiance, dtype=np.float64)
    if params.blur_sigma_px > 0:
        s = ndimage.gaussian_filter(s, params.blur_sigma_px, mode="nearest")
    sigma = np.sqrt(params.read_noise_fs**2 + np.clip(s, 0.0, None) / params.full_well_e)
    s = np.clip(s + sigma * rng.standard_normal(s.shape), 0.0, 1.0)
    if params.gamma != 1.0:
        s = s ** (1.0 / params.gamma)
    return np.round(s * FULL_SCALE_DN).astype(np.uint8)


# --------------------------------------------------------------------------- rays


def _subpixel_coords(n: int, ss: int) -> np.ndarray:
    """Centres of ``ss`` sub-samples per pixel over ``n`` pixels (pixel centres at integers)."""
    return (np.arange(n * ss) + 0.5) / ss - 0.5


def _normalized_grid(camera: Camera, ss: int) -> tuple[np.ndarray, np.ndarray]:
    """Undistorted normalised coordinates of every sub-sample, cached per intrinsics.

    The distortion is inverted exactly at the pixel centres (plus a one-pixel
    border); sub-samples interpolate that map bilinearly, which errs by about
    1e-5 px for this lens (the map's curvature is ~6 k1 x / f^2 per px^2) and
    is several times cheaper than inverting every sub-sample.
    """
    key = (camera.K.tobytes(), camera.dist.tobytes(), camera.size, ss)
    if key not in _RAY_CACHE:
        if len(_RAY_CACHE) >= _RAY_CACHE_SIZE:
            _RAY_CACHE.pop(next(iter(_RAY_CACHE)))
        if ss == 1:
            uu, vv = np.meshgrid(np.arange(camera.width, dtype=np.float64),
                                 np.arange(camera.height, dtype=np.float64))
            _RAY_CACHE[key] = camera.pixels_to_normalized(uu, vv)
        else:
            uu, vv = np.meshgrid(np.arange(-1.0, camera.width + 1.0), np.arange(-1.0, camera.height + 1.0))
            xb, yb = camera.pixels_to_normalized(uu, vv)
            vs, us = np.meshgrid(_subpixel_coords(camera.height, ss) + 1.0, _subpixel_coords(camera.width, ss) + 1.0,
                                 indexing="ij")
            coords = np.stack([vs.ravel(), us.ravel()])
            shape = vs.shape
            _RAY_CACHE[key] = tuple(ndimage.map_coordinates(g, coords, order=1, prefilter=False).reshape(shape)
                                    for g in (xb, yb))
    return _RAY_CACHE[key]


def clear_ray_cache() -> None:
    """Drop the cached ray grids (they hold up to a few hundred MB)."""
    _RAY_CACHE.clear()


def _world_directions(camera: Camera, x: np.ndarray, y: np.ndarray):
    """World directions (not normalised) of camera-frame rays ``(x, y, 1)``."""
    R = camera.R_wc
    return tuple(R[i, 0] * x + R[i, 1] * y + R[i, 2] for i in range(3))


# --------------------------------------------------------------------------- road surface


@dataclasses.dataclass
class SurfacePatch:
    """A section's surface on a regular grid, ready for ray casting.

    Attributes
    ----------
    x1d, y1d : ndarray
        Grid coordinates in the section frame (aligned to multiples of ``step``).
    z : ndarray (nx, ny)
        True heights (evaluated with ``step_m = step``).
    labels : ndarray (nx, ny)
        Surface labels.
    sett_index : ndarray (nx, ny) or None
        Sett index on paving (-1 elsewhere).
    albedo : ndarray (nx, ny)
        Reflectance.
    radiance : ndarray (nx, ny)
        Reflectance times shading: what a pixel looking at the node records.
    step : float
    """

    x1d: np.ndarray
    y1d: np.ndarray
    z: np.ndarray
    labels: np.ndarray
    sett_index: np.ndarray | None
    albedo: np.ndarray
    radiance: np.ndarray
    step: float

    def index_coords(self, x, y):
        """Fractional grid indices of section coordinates."""
        return (np.asarray(x) - self.x1d[0]) / self.step, (np.asarray(y) - self.y1d[0]) / self.step

    def lookup(self, field: np.ndarray, x, y, order: int = 1) -> np.ndarray:
        """Interpolate a grid field at section coordinates (bilinear by default, clamped at the edges)."""
        ix, iy = self.index_coords(x, y)
        coords = np.stack([np.ravel(ix), np.ravel(iy)])
        return ndimage.map_coordinates(field, coords, order=order, mode="nearest",
                                       prefilter=False).reshape(np.shape(ix))


def _border_pixels(camera: Camera) -> tuple[np.ndarray, np.ndarray]:
    w, h = camera.width - 1, camera.height - 1
    t = np.linspace(0.0, 1.0, _FOOTPRINT_RAYS_PER_SIDE)
    u = np.concatenate([t * w, np.full_like(t, w), t * w, np.zeros_like(t)])
    v = np.concatenate([np.zeros_like(t), t * h, np.full_like(t, h), t * h])
    return u, v


def _ray_plane_xy(cameras, z_planes) -> np.ndarray:
    """Section (x, y) where the cameras' border rays cross horizontal planes."""
    pts = []
    for cam in cameras:
        o, d = cam.pixel_rays(*_border_pixels(cam))
        if np.any(d[:, 2] >= 0):
            raise ValueError("a camera's border ray does not point down at the road")
        for z in z_planes:
            s = (z - o[:, 2]) / d[:, 2]
            pts.append(o[:, :2] + s[:, None] * d[:, :2])
    return np.concatenate(pts)


def footprint_bounds(cameras, section: Section, params: RenderParams = RenderParams()):
    """Section-frame box ``(x_min, x_max, y_min, y_max)`` the cameras can see, and the coarse height range.

    The box holds every point of the surface seen by any border ray, found by
    intersecting the border rays with horizontal planes at the ends of the
    height range (padded), that range coming from a coarse look-up.
    """
    xy = _ray_plane_xy(cameras, [0.0])
    pad = _COARSE_MARGIN_M
    x = np.arange(xy[:, 0].min() - pad, xy[:, 0].max() + pad, params.coarse_step_m)
    y = np.arange(xy[:, 1].min() - pad, xy[:, 1].max() + pad, params.coarse_step_m)
    xx, yy = np.meshgrid(x, y, indexing="ij")
    zc, _ = section.evaluate(xx, yy, params.coarse_step_m, sampler=GridSampler(x, y))
    z_lo, z_hi = float(zc.min()) - params.height_pad_m, float(zc.max()) + params.height_pad_m
    xy = _ray_plane_xy(cameras, [z_lo, z_hi])
    m = params.footprint_margin_m
    box = (xy[:, 0].min() - m, xy[:, 0].max() + m, xy[:, 1].min() - m, xy[:, 1].max() + m)
    return tuple(float(b) for b in box), (z_lo, z_hi)


def _paving_layout(section: Section):
    surface = getattr(section, "surface", None)
    return getattr(surface, "layout", None)


def sett_index_grid(section: Section, x1d: np.ndarray, y1d: np.ndarray, labels: np.ndarray) -> np.ndarray | None:
    """Sett index on a grid whose labels are known (-1 off stones), cheaply.

    Each connected stone region of the label grid is one sett (setts are
    convex and separated by joints), so the layout is evaluated on a sparse
    sub-grid only and its index spread over the region. Regions where the
    samples disagree (touching setts) or that hold no sample are evaluated
    node by node, so the result equals a full evaluation.
    """
    layout = _paving_layout(section)
    stone = labels == STONE
    if layout is None or not stone.any():
        return None
    regions, n = ndimage.label(stone)
    out = np.full(labels.shape, -1, dtype=np.int64)
    k = _SETT_SAMPLE_STRIDE
    sub = regions[::k, ::k]
    sx, sy = np.nonzero(sub > 0)
    _, idx = layout.evaluate(x1d[::k][sx], y1d[::k][sy])
    reg = sub[sx, sy]
    # Per region: the smallest and largest sampled index; equal means one sett.
    lo = np.full(n + 1, np.iinfo(np.int64).max)
    hi = np.full(n + 1, -1)
    np.minimum.at(lo, reg, idx)
    np.maximum.at(hi, reg, idx)
    good = (hi >= 0) & (lo == hi)
    good[0] = False
    index_of = np.where(good, hi, -1)
    out[stone] = index_of[regions[stone]]
    redo = stone & ~good[regions]
    if redo.any():
        rx, ry = np.nonzero(redo)
        out[rx, ry] = layout.evaluate(x1d[rx], y1d[ry])[1]
    return out


def shading_grid(z: np.ndarray, step: float, params: RenderParams) -> np.ndarray:
    """Lambertian shading of a height grid, 1 on level ground.

    ``ambient + (1 - ambient) * max(n . l, 0) / l_z`` with ``n`` the surface
    normal from the grid gradient and ``l`` the unit direction to the light.
    """
    gx, gy = np.gradient(z, step, step)
    light = np.asarray(params.light_direction, dtype=np.float64)
    light = light / np.linalg.norm(light)
    cos_incidence = (-gx * light[0] - gy * light[1] + light[2]) / np.sqrt(1.0 + gx * gx + gy * gy)
    return params.ambient + (1.0 - params.ambient) * np.clip(cos_incidence, 0.0, None) / light[2]


def surface_patch(section: Section, cameras, params: RenderParams = RenderParams(),
                  albedo: SurfaceAlbedo | None = None) -> SurfacePatch:
    """Evaluate a section's surface once over the footprint of one or more cameras.

    Parameters
    ----------
    section : Section
    cameras : sequence of Camera
        Cameras with poses in the section frame (both cameras of a pair share one patch).
    params : RenderParams
    albedo : SurfaceAlbedo, optional
        Reflectance model; default ``SurfaceAlbedo()``.
    """
    albedo = albedo or SurfaceAlbedo()
    (x0, x1, y0, y1), _ = footprint_bounds(cameras, section, params)
    h = params.grid_step_m
    # Grid nodes on multiples of the step: overlapping views then sample identical nodes.
    ix0, ix1 = int(np.floor(x0 / h)), int(np.ceil(x1 / h))
    iy0, iy1 = int(np.floor(y0 / h)), int(np.ceil(y1 / h))
    x1d = np.arange(ix0, ix1 + 1) * h
    y1d = np.arange(iy0, iy1 + 1) * h
    xx, yy = np.meshgrid(x1d, y1d, indexing="ij")
    z, labels = section.evaluate(xx, yy, h, sampler=GridSampler(x1d, y1d))
    del xx, yy
    sett = sett_index_grid(section, x1d, y1d, labels)
    alb = albedo.reflectance_grid(x1d, y1d, labels, sett)
    radiance = alb * shading_grid(z, h, params)
    return SurfacePatch(x1d, y1d, z, labels, sett, alb, radiance, h)


@dataclasses.dataclass
class RoadViewTruth:
    """Where each pixel of a road view looks: the hit of its centre ray.

    Attributes
    ----------
    x, y, z : ndarray (height, width)
        Hit point in the section frame.
    labels : ndarray (height, width)
        Surface label at the hit point (nearest grid node).
    residual : ndarray (height, width)
        Height misfit ``|h(x, y) - z|`` of the last iteration: below 1 um
        where the intersection converged (not so at some joint walls).
    """

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    labels: np.ndarray
    residual: np.ndarray


class _RayBundle:
    """Rays of one camera sampling, with grid indices affine in the hit height.

    For a ray from ``o`` with direction ``d``, the fractional grid index of its
    point at height z is ``c + p (z - o_z)`` along each axis.
    """

    def __init__(self, camera: Camera, patch: SurfacePatch, ss: int):
        xn, yn = _normalized_grid(camera, ss)
        dx, dy, dz = _world_directions(camera, xn, yn)
        h = patch.step
        self.px = (dx / (dz * h)).ravel()
        self.py = (dy / (dz * h)).ravel()
        self.oz = camera.t_wc[2]
        self.cx = (camera.t_wc[0] - patch.x1d[0]) / h
        self.cy = (camera.t_wc[1] - patch.y1d[0]) / h
        self.shape = xn.shape

    def coords(self, z: np.ndarray, px: np.ndarray | None = None, py: np.ndarray | None = None) -> np.ndarray:
        """Grid indices ``(2, n)`` of the rays' points at heights z (all rays, or those of ``px, py``)."""
        px = self.px if px is None else px
        py = self.py if py is None else py
        w = z - self.oz
        c = np.empty((2, w.size))
        np.multiply(px, w, out=c[0])
        c[0] += self.cx
        np.multiply(py, w, out=c[1])
        c[1] += self.cy
        return c

    def intersect(self, patch: SurfacePatch, z: np.ndarray, iterations: int, tol: float, secant: bool = True,
                  relax0: np.ndarray | None = None):
        """Intersect the rays with the height field, starting from heights ``z``.

        Fixed-point iteration ``z <- z + a (h(x(z), y(z)) - z)``: with ``a = 1``
        the plain iteration, which contracts by the surface slope times the ray's
        horizontal slope per step. With ``secant`` the relaxation ``a = 1 / (1 - s)``
        uses the slope ``s`` of ``h`` along the ray estimated from the last two
        steps (clipped, so steep walls cannot throw a ray far): much faster on
        the granite texture, whose slopes at 0.5 mm reach tens of per cent.
        Rays whose misfit is below ``tol`` are dropped from the work set.
        ``relax0`` optionally gives the relaxation of the first step (e.g. from
        neighbouring rays that have converged already).

        Returns the heights, each ray's last misfit ``|h - z|`` and its last
        relaxation factor.
        """
        z = np.array(z, dtype=np.float64)
        residual = np.zeros(z.size)
        idx = None  # None: the work set is every ray, in order
        relax_out = np.ones(z.size)
        px, py, za = self.px, self.py, z.copy()
        zp = gp = None
        relax = None if relax0 is None else np.asarray(relax0, dtype=np.float64).ravel()
        for it in range(iterations):
            g = ndimage.map_coordinates(patch.z, self.coords(za, px, py), order=1, mode="nearest", prefilter=False)
            misfit = g - za
            step = misfit if relax is None else relax * misfit
            if secant and zp is not None:
                with np.errstate(divide="ignore", invalid="ignore"):
                    slope = (g - gp) / (za - zp)
                    relax = 1.0 / (1.0 - slope)
                # No usable slope (the ray did not move) or a slope beyond the ray's:
                # fall back to the plain step or the largest allowed relaxation.
                relax[~np.isfinite(relax)] = 1.0
                relax[slope >= 1.0] = _SECANT_RELAXATION[1]
                np.clip(relax, *_SECANT_RELAXATION, out=relax)
                step = relax * misfit
            zp, gp = za, g
            za = za + step
            live = np.abs(misfit) > tol
            last = it == iterations - 1 or not live.any()
            # Compact the work set once it has shrunk enough to pay for the gathers.
            if last or live.mean() < _COMPACT_FRACTION:
                r = 1.0 if relax is None else relax
                if idx is None:
                    z[:], residual[:], relax_out[:] = za, np.abs(misfit), r
                    idx = np.arange(z.size)
                else:
                    z[idx], residual[idx], relax_out[idx] = za, np.abs(misfit), r
                if last:
                    break
                idx, px, py, za, zp, gp = idx[live], px[live], py[live], za[live], zp[live], gp[live]
                if relax is not None:
                    relax = relax[live]
        return z, residual, relax_out

    def first_hit(self, patch: SurfacePatch, rays: np.ndarray, n_march: int, n_bisect: int):
        """Highest crossing of the height field along selected rays (their first hit from above).

        For rays where the fixed point did not converge (steep joint walls, where
        it hops between the sett and the joint floor): march down the patch's
        height range in ``n_march`` equal steps to the first height at which the
        ray is below the surface, then bisect ``n_bisect`` times. This is the
        occluding surface a real camera sees there.

        Returns the heights of the rays and their misfits.
        """
        px, py = self.px[rays], self.py[rays]
        z_top, z_bottom = float(patch.z.max()), float(patch.z.min())

        def below(z):
            h = ndimage.map_coordinates(patch.z, self.coords(z, px, py), order=1, mode="nearest", prefilter=False)
            return h - z

        levels = np.linspace(z_top, z_bottom, n_march + 1)
        upper = np.full(rays.size, z_top)
        lower = np.full(rays.size, z_bottom)
        found = np.zeros(rays.size, dtype=bool)
        for k in range(1, n_march + 1):
            crossed = ~found & (below(np.full(rays.size, levels[k])) >= 0)
            upper[crossed] = levels[k - 1]
            lower[crossed] = levels[k]
            found |= crossed
            if found.all():
                break
        for _ in range(n_bisect):
            mid = 0.5 * (upper + lower)
            under = below(mid) >= 0
            lower = np.where(under, mid, lower)
            upper = np.where(under, upper, mid)
        z = 0.5 * (upper + lower)
        return z, np.abs(below(z))


def _trace_road(camera: Camera, patch: SurfacePatch, params: RenderParams, want_truth: bool):
    ss = params.supersample
    H, W = camera.height, camera.width
    # Converge the pixel-centre rays first (a quarter of the work at 2 x 2), then start the
    # sub-samples from the interpolated pixel heights and their pixel's relaxation.
    centre = _RayBundle(camera, patch, 1)
    z0 = np.full(H * W, float(np.median(patch.z)))
    zc, residual_c, relax_c = centre.intersect(patch, z0, params.ray_iterations, _CONVERGED_M, params.ray_secant)
    stuck = np.flatnonzero(residual_c > _CONVERGED_M)
    if stuck.size:
        zc[stuck], residual_c[stuck] = centre.first_hit(patch, stuck, params.march_steps, params.bisection_steps)
    if ss > 1:
        sub = _RayBundle(camera, patch, ss)
        vv, uu = np.meshgrid(_subpixel_coords(H, ss), _subpixel_coords(W, ss), indexing="ij")
        zs = ndimage.map_coordinates(zc.reshape(H, W), np.stack([vv.ravel(), uu.ravel()]), order=1,
                                     mode="nearest", prefilter=False)
        del vv, uu
        relax0 = np.repeat(np.repeat(relax_c.reshape(H, W), ss, axis=0), ss, axis=1)
        # Sub-sample heights only place the radiance look-up: a height error e moves it
        # by e times the ray's horizontal slope (< 0.6), so a looser tolerance suffices.
        z, residual, _ = sub.intersect(patch, zs, params.subsample_iterations, params.subsample_tolerance_m,
                                       params.ray_secant, relax0=relax0)
        stuck = np.flatnonzero(residual > params.subsample_tolerance_m)
        if stuck.size:
            z[stuck], _ = sub.first_hit(patch, stuck, params.march_steps, params.bisection_steps)
        coords = sub.coords(z)
        del sub, z, zs, relax0
    else:
        coords = centre.coords(zc)
    rad = ndimage.map_coordinates(patch.radiance, coords, order=1, mode="nearest", prefilter=False)
    radiance = rad.reshape(H, ss, W, ss).mean(axis=(1, 3))
    if not want_truth:
        return radiance, None
    # Truth: where each pixel-centre ray meets the surface.
    h = patch.step
    ix, iy = (c.reshape(H, W) for c in centre.coords(zc))
    nx, ny = patch.labels.shape
    lab = patch.labels[np.clip(np.rint(ix).astype(np.int64), 0, nx - 1),
                       np.clip(np.rint(iy).astype(np.int64), 0, ny - 1)]
    truth = RoadViewTruth(patch.x1d[0] + ix * h, patch.y1d[0] + iy * h, zc.reshape(H, W), lab,
                          residual_c.reshape(H, W))
    return radiance, truth


def render_road_view(camera: Camera, section: Section, rng: np.random.Generator,
                     params: RenderParams = RenderParams(), albedo: SurfaceAlbedo | None = None,
                     patch: SurfacePatch | None = None, return_truth: bool = False):
    """Render a grey-level image of a section as a camera sees it.

    Parameters
    ----------
    camera : Camera
        True intrinsics and pose in the section frame.
    section : Section
    rng : numpy.random.Generator
        Source of the sensor noise (the scene itself is deterministic).
    params : RenderParams
    albedo : SurfaceAlbedo, optional
        Reflectance of the site; default ``SurfaceAlbedo()``.
    patch : SurfacePatch, optional
        A precomputed surface (see :func:`surface_patch`) covering the camera's
        footprint, e.g. shared by both cameras of a pair.
    return_truth : bool
        Also return a :class:`RoadViewTruth` of where each pixel looks.

    Returns
    -------
    image : ndarray of uint8, shape (height, width)
    truth : RoadViewTruth
        Only with ``return_truth``.
    """
    if patch is None:
        patch = surface_patch(section, [camera], params, albedo)
    radiance, truth = _trace_road(camera, patch, params, return_truth)
    image = expose(radiance, rng, params, params.exposure)
    return (image, truth) if return_truth else image


def render_road_pair(rig: StereoRig, pose: RigPose, section: Section, rng: np.random.Generator,
                     params: RenderParams = RenderParams(), albedo: SurfaceAlbedo | None = None,
                     return_truth: bool = False):
    """Render the left and right images of a rig pose, sharing one surface evaluation.

    Returns ``(left, right)`` images, or ``(left, right, truth_left, truth_right)``
    with ``return_truth``. The noise of the left image is drawn first.
    """
    cams = rig.cameras_at(pose)
    patch = surface_patch(section, cams, params, albedo)
    out = [render_road_view(c, section, rng, params, patch=patch, return_truth=return_truth) for c in cams]
    if return_truth:
        return out[0][0], out[1][0], out[0][1], out[1][1]
    return out[0], out[1]


def render_road_run(rig: StereoRig, poses, section: Section, rng: np.random.Generator,
                    params: RenderParams = RenderParams(), albedo: SurfaceAlbedo | None = None,
                    poses_per_patch: int = 3, return_truth: bool = False):
    """Render the image pairs of a run of rig poses, sharing surface evaluations between neighbours.

    Successive fields overlap, so evaluating the surface once for a few
    neighbouring poses costs much less than once per pose. The images equal
    those of :func:`render_road_pair` pose by pose (noise drawn in the same
    order: left then right, pose after pose) but for the rounding of the
    intersection, which changes a few pixels in a million by one grey level.

    Yields
    ------
    (left, right) or (left, right, truth_left, truth_right)
        One tuple per pose, in order.
    """
    poses = list(poses)
    if poses_per_patch < 1:
        raise ValueError("poses_per_patch must be at least 1")
    for k in range(0, len(poses), poses_per_patch):
        group = [rig.cameras_at(p) for p in poses[k:k + poses_per_patch]]
        patch = surface_patch(section, [c for pair in group for c in pair], params, albedo)
        for cams in group:
            out = [render_road_view(c, section, rng, params, patch=patch, return_truth=return_truth) for c in cams]
            yield (out[0][0], out[1][0], out[0][1], out[1][1]) if return_truth else (out[0], out[1])
        del patch


# --------------------------------------------------------------------------- road acquisition


@dataclasses.dataclass(frozen=True)
class PoseJitter:
    """Random deviations of a trailer-mounted rig from its nominal path (independent per pose).

    Attributes
    ----------
    along_sd_m : float
        Trigger position error along the track.
    lateral_sd_m : float
        Lateral wander of the trailer.
    height_sd_m : float
        Bounce of the suspension.
    yaw_sd_rad, pitch_sd_rad, roll_sd_rad : float
        Attitude deviations about the section's z, y and x axes.
    """

    along_sd_m: float = 0.005
    lateral_sd_m: float = 0.010
    height_sd_m: float = 0.003
    yaw_sd_rad: float = float(np.deg2rad(0.5))
    pitch_sd_rad: float = float(np.deg2rad(0.3))
    roll_sd_rad: float = float(np.deg2rad(0.3))


def field_length_m(rig: StereoRig) -> float:
    """Along-track length of the left camera's field on a level road at the mounting height."""
    return rig.mount_height_m * rig.left.height / rig.left.K[1, 1]


def road_pair_poses(section: Section, rig: StereoRig, overlap: float = 0.5, rng: np.random.Generator | None = None,
                    jitter: PoseJitter = PoseJitter(), follow_surface: bool = True,
                    y_centre_m: float = 0.0, surface_step_m: float = 0.01) -> list[RigPose]:
    """True rig poses of a run along a section's centre line.

    Parameters
    ----------
    section : Section
    rig : StereoRig
    overlap : float
        Along-track overlap of successive fields (0 <= overlap < 1).
    rng : numpy.random.Generator, optional
        Draws the pose jitter (none without it).
    jitter : PoseJitter
    follow_surface : bool
        Keep the rig at its mounting height above the median surface height under
        the field (the trailer rides on the road, over ramps and blocks); without
        it the height is above the section's z = 0 plane.
    y_centre_m : float
        Lateral position of the run.
    surface_step_m : float
        Step of the coarse height look-up used by ``follow_surface``.

    Returns
    -------
    list of RigPose
        In order of travel (increasing x).
    """
    if not 0 <= overlap < 1:
        raise ValueError("overlap must lie in [0, 1)")
    field = field_length_m(rig)
    step = (1.0 - overlap) * field
    start, end = 0.5 * field, section.length_m - 0.5 * field
    if end < start:
        raise ValueError(f"section {section.name!r} ({section.length_m} m) is shorter than the field ({field:.3f} m)")
    # The tolerance keeps a pose whose field ends exactly at the section end.
    # Enough poses to cover the section to its end, evenly spaced: the overlap is at
    # least the requested one.
    n = int(np.ceil((end - start) / step - _LENGTH_TOLERANCE)) + 1
    x_nom = np.linspace(start, end, n) if n > 1 else np.array([start])
    if rng is not None:
        j = jitter
        noise = rng.standard_normal((n, 6))
        dev = noise * np.array([j.along_sd_m, j.lateral_sd_m, j.height_sd_m, j.yaw_sd_rad, j.pitch_sd_rad,
                                j.roll_sd_rad])
    else:
        dev = np.zeros((n, 6))
    width = rig.mount_height_m * rig.left.width / rig.left.K[0, 0]
    poses = []
    for k in range(n):
        base = 0.0
        if follow_surface:
            gx = x_nom[k] + np.linspace(-0.5 * field, 0.5 * field, int(field / surface_step_m) + 1)
            gy = y_centre_m + np.linspace(-0.5 * width, 0.5 * width, int(width / surface_step_m) + 1)
            xx, yy = np.meshgrid(gx, gy, indexing="ij")
            base = float(np.median(section.heights(xx, yy, surface_step_m)))
        poses.append(rig_pose_over_road(x_nom[k] + dev[k, 0], y_centre_m + dev[k, 1],
                                        base + rig.mount_height_m + dev[k, 2], dev[k, 3], dev[k, 4], dev[k, 5]))
    return poses


def odometry(poses, rng: np.random.Generator, scale_error_sd: float = 0.01, noise_sd_m: float = 0.002) -> np.ndarray:
    """Distance travelled at each pose as a wheel encoder reports it.

    The encoder has one scale error for the run (wheel radius, tyre pressure)
    and an independent error per increment (slip, quantisation), so errors
    accumulate along the run.

    Parameters
    ----------
    poses : sequence of RigPose
    rng : numpy.random.Generator
    scale_error_sd : float
        Standard deviation of the relative scale error.
    noise_sd_m : float
        Standard deviation of the error of each increment.

    Returns
    -------
    ndarray
        Reported distance from the first pose (0 there), metres.
    """
    x = np.array([p.x_along_m for p in poses], dtype=np.float64)
    scale = 1.0 + scale_error_sd * rng.standard_normal()
    inc = scale * np.diff(x) + noise_sd_m * rng.standard_normal(max(x.size - 1, 0))
    return np.concatenate([[0.0], np.cumsum(inc)])


# --------------------------------------------------------------------------- calibration


@dataclasses.dataclass(frozen=True)
class CircleGridBoard:
    """An asymmetric circle grid target (OpenCV layout), black circles on white.

    Object points (board frame, z = 0 on the printed face, the camera looking
    along +z): circle ``k = i * points_per_row + j`` of row ``i`` and column
    ``j`` sits at ``((2 j + i mod 2) s, i s, 0)`` with ``s = spacing_m``, which is
    the order ``cv2.findCirclesGrid(gray, (points_per_row, n_rows),
    flags=cv2.CALIB_CB_ASYMMETRIC_GRID)`` returns them in (checked by the
    tests on every rendered view).

    Attributes
    ----------
    points_per_row : int
        Circles per row (the first number of OpenCV's pattern size).
    n_rows : int
        Rows (the second number).
    spacing_m : float
        s: half the pitch of circles within a row, and the row spacing.
    diameter_m : float
        Circle diameter (must be below ``spacing_m`` so circles stay apart).
    margin_m : float
        White border between the outer circles' edges and the board edge.
    white, black : float
        Reflectances of the board and of the circles.
    """

    points_per_row: int = 4
    n_rows: int = 11
    spacing_m: float = 0.020
    diameter_m: float = 0.010
    margin_m: float = 0.020
    white: float = 0.85
    black: float = 0.05

    def __post_init__(self):
        if not 0 < self.diameter_m < self.spacing_m:
            raise ValueError("diameter_m must lie in (0, spacing_m)")

    @property
    def pattern_size(self) -> tuple[int, int]:
        """``patternSize`` for ``cv2.findCirclesGrid``."""
        return (self.points_per_row, self.n_rows)

    def object_points(self) -> np.ndarray:
        """Circle centres ``(n_rows * points_per_row, 3)`` in OpenCV's detection order."""
        i, j = np.divmod(np.arange(self.n_rows * self.points_per_row), self.points_per_row)
        s = self.spacing_m
        return np.column_stack([(2 * j + i % 2) * s, i * s, np.zeros(i.size)]).astype(np.float64)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """Board edges ``(x_min, x_max, y_min, y_max)`` in the board frame."""
        s, r, m = self.spacing_m, 0.5 * self.diameter_m, self.margin_m
        x_max = (2 * (self.points_per_row - 1) + 1) * s
        y_max = (self.n_rows - 1) * s
        return (-r - m, x_max + r + m, -r - m, y_max + r + m)

    @property
    def centre(self) -> np.ndarray:
        """Centre of the circle pattern in the board frame."""
        s = self.spacing_m
        return np.array([0.5 * (2 * (self.points_per_row - 1) + 1) * s, 0.5 * (self.n_rows - 1) * s, 0.0])

    def classify(self, bx: np.ndarray, by: np.ndarray) -> np.ndarray:
        """0 off the board, 1 white board, 2 inside a circle, at board coordinates."""
        bx, by = np.broadcast_arrays(np.asarray(bx, dtype=np.float64), np.asarray(by, dtype=np.float64))
        s, r = self.spacing_m, 0.5 * self.diameter_m
        x0, x1, y0, y1 = self.extent
        on = (bx >= x0) & (bx <= x1) & (by >= y0) & (by <= y1)
        out = on.astype(np.int8)
        px, py = bx[on], by[on]
        # With r < s / 2 only the nearest row, and within it the nearest circle, can hold a point.
        i = np.clip(np.rint(py / s), 0, self.n_rows - 1)
        odd = i % 2
        j = np.clip(np.rint((px / s - odd) * 0.5), 0, self.points_per_row - 1)
        inside = (px - (2 * j + odd) * s) ** 2 + (py - i * s) ** 2 < r * r
        out[on] += inside.astype(np.int8)
        return out

    def to_dict(self) -> dict:
        """Pattern description for a campaign manifest (``metadata.pattern``)."""
        return {"type": "asymmetric_circles", "rows": self.points_per_row, "cols": self.n_rows,
                "spacing_mm": self.spacing_m * 1e3, "diameter_mm": self.diameter_m * 1e3,
                "object_points": "((2 j + i mod 2) s, i s, 0), k = i * rows + j",
                "opencv_pattern_size": list(self.pattern_size)}


def _board_hits(camera: Camera, board_pose, board: CircleGridBoard, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Board class seen along camera-frame rays ``(x, y, 1)``."""
    R_wb, t_wb = (np.asarray(p, dtype=np.float64) for p in board_pose)
    # Rays in the board frame: origin o_b, direction d_b = R_bc (x, y, 1).
    R_bc = R_wb.T @ camera.R_wc
    o_b = R_wb.T @ (camera.t_wc - t_wb)
    d0 = R_bc[0, 0] * x + R_bc[0, 1] * y + R_bc[0, 2]
    d1 = R_bc[1, 0] * x + R_bc[1, 1] * y + R_bc[1, 2]
    d2 = R_bc[2, 0] * x + R_bc[2, 1] * y + R_bc[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -o_b[2] / d2
    hit = np.isfinite(s) & (s > 0)
    s = np.where(hit, s, 0.0)
    cls = board.classify(o_b[0] + s * d0, o_b[1] + s * d1)
    return np.where(hit, cls, 0)


def render_calibration_view(camera: Camera, board_pose, board: CircleGridBoard, rng: np.random.Generator,
                            params: RenderParams = RenderParams()) -> np.ndarray:
    """Render a camera's image of the circle-grid board.

    Parameters
    ----------
    camera : Camera
        Intrinsics and pose (e.g. a rig camera, pose in the rig frame).
    board_pose : (R, t)
        Board-to-world pose in the camera's frame of reference: ``X = R @ X_board + t``.
    board : CircleGridBoard
    rng : numpy.random.Generator
        Source of the sensor noise.
    params : RenderParams

    Returns
    -------
    ndarray of uint8, shape (height, width)
    """
    refl = np.array([params.calibration_background, board.white, board.black])
    xn, yn = _normalized_grid(camera, 1)
    cls = _board_hits(camera, board_pose, board, xn, yn)
    radiance = refl[cls]
    # Supersample only where the pattern changes between neighbouring pixel centres
    # (edges pass between the centres they separate), dilated by one pixel.
    edge = np.zeros(cls.shape, dtype=bool)
    edge[:, 1:] |= cls[:, 1:] != cls[:, :-1]
    edge[:, :-1] |= cls[:, 1:] != cls[:, :-1]
    edge[1:, :] |= cls[1:, :] != cls[:-1, :]
    edge[:-1, :] |= cls[1:, :] != cls[:-1, :]
    edge = ndimage.binary_dilation(edge, structure=np.ones((3, 3), dtype=bool))
    rows, cols = np.nonzero(edge)
    if rows.size:
        ss = params.calibration_supersample
        off = (np.arange(ss) + 0.5) / ss - 0.5
        du, dv = np.meshgrid(off, off)
        u = cols[:, None] + du.ravel()[None, :]
        v = rows[:, None] + dv.ravel()[None, :]
        # Normalised coordinates of the sub-samples interpolated from the pixel-centre grid:
        # the undistortion map is so smooth that bilinear interpolation errs by < 1e-4 px.
        coords = np.stack([v.ravel(), u.ravel()])
        xs = ndimage.map_coordinates(xn, coords, order=1, mode="nearest", prefilter=False).reshape(u.shape)
        ys = ndimage.map_coordinates(yn, coords, order=1, mode="nearest", prefilter=False).reshape(u.shape)
        radiance[rows, cols] = refl[_board_hits(camera, board_pose, board, xs, ys)].mean(axis=1)
    return expose(radiance, rng, params, params.calibration_exposure)


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64)
    axis = axis / np.linalg.norm(axis)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def _pattern_box(cam: Camera, R, t, board: CircleGridBoard):
    """Pixel bounding box ``(u_min, u_max, v_min, v_max)`` of every circle's rim (None if behind the camera)."""
    r = 0.5 * board.diameter_m
    a = 2 * np.pi * np.arange(_RIM_POINTS) / _RIM_POINTS
    rim = np.array([r * np.cos(a), r * np.sin(a), np.zeros_like(a)]).T
    pts = (board.object_points()[:, None, :] + rim[None]).reshape(-1, 3) @ R.T + t
    u, v = cam.project(pts)
    if not (np.all(np.isfinite(u)) and np.all(np.isfinite(v))):
        return None
    return u.min(), u.max(), v.min(), v.max()


def _pattern_visible(cameras, R, t, board: CircleGridBoard, margin_px: float) -> bool:
    for cam in cameras:
        box = _pattern_box(cam, R, t, board)
        if box is None or not (box[0] >= margin_px and box[1] <= cam.width - 1 - margin_px
                               and box[2] >= margin_px and box[3] <= cam.height - 1 - margin_px):
            return False
    return True


def _pattern_detected(cameras, R, t, board: CircleGridBoard, params: RenderParams, margin_px: float) -> bool:
    """Whether ``cv2.findCirclesGrid`` finds the pattern in clean renders of every camera.

    OpenCV's asymmetric-grid search fails on some strongly foreshortened views
    whatever the noise (its hull-corner step), so an operator, who watches the
    live detection, would present the board differently: so do we. The check
    renders only the pattern's bounding box (plus the margin), at pixel centres.
    """
    refl = np.array([params.calibration_background, board.white, board.black])
    for cam in cameras:
        u0, u1, v0, v1 = _pattern_box(cam, R, t, board)
        cu = slice(max(int(u0 - margin_px), 0), min(int(u1 + margin_px) + 2, cam.width))
        cv = slice(max(int(v0 - margin_px), 0), min(int(v1 + margin_px) + 2, cam.height))
        xn, yn = _normalized_grid(cam, 1)
        cls = _board_hits(cam, (R, t), board, xn[cv, cu], yn[cv, cu])
        s = ndimage.gaussian_filter(params.calibration_exposure * refl[cls], params.blur_sigma_px)
        img = np.round(np.clip(s, 0.0, 1.0) * FULL_SCALE_DN).astype(np.uint8)
        found, _ = cv2.findCirclesGrid(img, board.pattern_size, flags=cv2.CALIB_CB_ASYMMETRIC_GRID)
        if not found:
            return False
    return True


def calibration_board_poses(rig: StereoRig, n: int, rng: np.random.Generator,
                            board: CircleGridBoard = CircleGridBoard(),
                            distance_range_m: tuple[float, float] = (0.40, 0.60),
                            max_tilt_rad: float = float(np.deg2rad(35.0)), min_tilt_rad: float = float(np.deg2rad(5.0)),
                            max_spin_rad: float = float(np.deg2rad(10.0)),
                            margin_px: float = 25.0, require_detection: bool = True,
                            params: RenderParams = RenderParams()) -> list[tuple[np.ndarray, np.ndarray]]:
    """Varied board poses in the rig frame with the whole pattern visible in both cameras.

    Tilt directions are spread evenly around the circle and distances over
    their range (in shuffled order), as a careful operator would present the
    board; the lateral position is random within what keeps every circle at
    least ``margin_px`` inside both images. The board's long side (its rows
    axis) lies along the image's long side.

    Parameters
    ----------
    rig : StereoRig
    n : int
        Number of poses (12 or more for a calibration).
    rng : numpy.random.Generator
    board : CircleGridBoard
    distance_range_m : (float, float)
        Range of the board centre's distance along the rig z axis.
    max_tilt_rad, min_tilt_rad : float
        Range of the board's tilt away from facing the rig.
    max_spin_rad : float
        Largest in-plane rotation away from the nominal orientation.
    margin_px : float
    require_detection : bool
        Also require ``cv2.findCirclesGrid`` to find the pattern in clean renders
        of both cameras (see :func:`_pattern_detected`).
    params : RenderParams
        Rendering of those check images.

    Returns
    -------
    list of (R, t)
        Board-to-rig poses ``X_rig = R @ X_board + t``.
    """
    cams = (rig.left, rig.right)
    lo, hi = distance_range_m
    dist_order = rng.permutation(n)
    # Board y (rows) along rig x, board x along rig -y, board z along rig z (away from the cameras).
    R0 = rot_z(-0.5 * np.pi)
    poses = []
    for k in range(n):
        phi = 2 * np.pi * (k + rng.uniform()) / n
        shrink = 1.0
        for attempt in range(_POSE_ATTEMPTS * _POSE_SHRINK_ROUNDS):
            if attempt and attempt % _POSE_ATTEMPTS == 0:
                shrink *= _POSE_SHRINK
            tilt = shrink * rng.uniform(min_tilt_rad, max_tilt_rad)
            spin = shrink * rng.uniform(-max_spin_rad, max_spin_rad)
            z = lo + (hi - lo) * (dist_order[k] + rng.uniform()) / n
            reach = shrink * _POSE_REACH * z * np.array([0.5 * rig.left.width / rig.left.K[0, 0],
                                                         0.5 * rig.left.height / rig.left.K[1, 1]])
            off = rng.uniform(-1, 1, 2) * reach
            R = _axis_angle([np.cos(phi), np.sin(phi), 0.0], tilt) @ R0 @ rot_z(spin)
            t = np.array([off[0], off[1], z]) - R @ board.centre
            if _pattern_visible(cams, R, t, board, margin_px) and (
                    not require_detection or _pattern_detected(cams, R, t, board, params, margin_px)):
                poses.append((R, t))
                break
        else:
            raise RuntimeError("could not place the calibration board in both fields; widen the distance range")
    return poses
