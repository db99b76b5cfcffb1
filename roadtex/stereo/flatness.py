"""The rig's systematic disparity error, measured on a flat reference plate.

Why
    A calibration from a few dozen circle centres per view leaves small
    errors in the lens and pair parameters. On a single cloud they are
    invisible (a bow of a few micrometres over the field), but registration
    chains dozens of clouds through their overlaps: a bow of curvature
    ``kappa`` in every cloud adds the same relative pitch ``kappa * s`` to
    every link (``s`` the shift between pairs), and the chained road bends
    by ``kappa * L**2 / 8`` over a length ``L``, about a millimetre over 5 m
    for a 14-view calibration. The bow cannot be seen from the road itself:
    the difference of two shifted quadratic bows is a plane, which the rigid
    link absorbs. DIC practice measures it instead on a reference known to be
    flat (a speckle-painted surface plate) at the working distance.

Model
    On a rectified pair the disparity of a plane is exactly affine in the
    rectified pixel position (``1 / Z`` is affine in ``x, y`` on a plane and
    ``d = f b / Z`` plus a constant). So the plate views are fitted jointly as
    ``d_k(x, y) = a_k x + b_k y + c_k + beta(u, v)``: one plane per view and one
    bias ``beta`` shared by all views, a polynomial of total degree 2 to
    ``degree`` in the normalised position ``u = (x - x_c) / h_x``,
    ``v = (y - y_c) / h_y``. Constant and linear terms of the bias are
    indistinguishable from the planes (and harmless to a chained road: every
    cloud shares them), so they are not part of ``beta``. Outliers are
    rejected iteratively beyond ``reject_sigma`` robust standard deviations.
    Road disparities are corrected by subtracting ``beta`` before
    triangulation.

Limits
    The plate's own bow within its certified flatness enters ``beta``: the
    fit reports the flatness as a disparity (``flatness_limit_px``), below
    which the correction is not resolved. ``beta`` is a disparity error and
    so holds for the rig's working distance; a road much nearer or farther
    than the plate (see ``plate_depth_m``) would need a plate at that distance.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from roadtex.errors import InputError
from roadtex.stereo.correlate import Disparity
from roadtex.stereo.triangulate import focal_baseline, reproject

JSON_FORMAT = "roadtex-stereo-disparity-bias"
JSON_VERSION = 1
# Points per plate view in the fit: the bias has a few tens of coefficients, so a
# regular subsample of this size loses nothing and bounds the memory of the fit.
_MAX_POINTS_PER_VIEW = 60000
_ROBUST_ITERATIONS = 4
_MAD_TO_SD = 1.4826
# Floor of the robust spread (px), far below any correlation noise: noise-free input
# (a synthetic check) must not have its rounding errors rejected as outliers.
_MIN_SD_PX = 1e-5


def bias_exponents(degree: int) -> list[tuple[int, int]]:
    """Exponents ``(i, j)`` of the bias terms ``u**i v**j`` with ``2 <= i + j <= degree``."""
    if degree < 2:
        raise ValueError(f"degree must be at least 2 (quadratic), got {degree}")
    return [(n - j, j) for n in range(2, degree + 1) for j in range(n + 1)]


@dataclass
class DisparityBias:
    """Systematic disparity error of a rectified rig as a polynomial in the image position.

    Attributes
    ----------
    degree : int
    exponents : list of (int, int)
    coefficients_px : ndarray
        One per exponent, px.
    centre_px, half_size_px : (float, float)
        Normalisation of the rectified left-image position.
    rectification : dict
        ``P1`` and ``P2`` of the rectification the bias belongs to.
    report : dict
        Fit statistics (see :func:`fit_disparity_bias`).
    """

    degree: int
    exponents: list
    coefficients_px: np.ndarray
    centre_px: tuple
    half_size_px: tuple
    rectification: dict
    report: dict = field(default_factory=dict)

    def _basis(self, x_px, y_px) -> np.ndarray:
        u = (np.asarray(x_px, dtype=np.float64) - self.centre_px[0]) / self.half_size_px[0]
        v = (np.asarray(y_px, dtype=np.float64) - self.centre_px[1]) / self.half_size_px[1]
        return np.stack([u**i * v**j for i, j in self.exponents], axis=-1)

    def __call__(self, x_px, y_px) -> np.ndarray:
        """Bias at rectified left-image positions, px."""
        return self._basis(x_px, y_px) @ self.coefficients_px

    def check_rectification(self, rect: dict, source: str | Path) -> None:
        """Fail unless ``rect`` is the rectification the bias was measured with."""
        for key in ("P1", "P2"):
            if not np.allclose(np.asarray(self.rectification[key]), rect[key], rtol=1e-9, atol=1e-6):
                raise InputError(source, f"rectification.{key}", "the disparity bias was measured with another "
                                 "calibration or rectification; re-run the flatness fit")

    def correct(self, disp: Disparity) -> Disparity:
        """A copy of ``disp`` with the bias subtracted from its disparities."""
        return dataclasses.replace(disp, disparity_px=disp.disparity_px - self(disp.x_px, disp.y_px))

    def to_json(self, path: str | Path | None = None) -> str:
        doc = {
            "format": JSON_FORMAT, "version": JSON_VERSION,
            "model": "d_true = d_measured - sum(c * u**i * v**j), u = (x - xc) / hx, v = (y - yc) / hy, "
                     "rectified left-image pixels",
            "degree": int(self.degree),
            "terms": [{"i": int(i), "j": int(j), "coefficient_px": float(c)}
                      for (i, j), c in zip(self.exponents, self.coefficients_px)],
            "centre_px": [float(v) for v in self.centre_px],
            "half_size_px": [float(v) for v in self.half_size_px],
            "rectification": {k: np.asarray(v, float).tolist() for k, v in self.rectification.items()},
            "report": self.report,
        }
        text = json.dumps(doc, indent=2)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_json(cls, path: str | Path) -> "DisparityBias":
        """Read a bias written by :meth:`to_json`, checking its fields."""
        path = Path(path)
        try:
            doc = json.loads(path.read_text())
        except FileNotFoundError:
            raise InputError(path, "file", "disparity bias file not found") from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(path, "file", f"not valid JSON: {exc}") from None
        if not isinstance(doc, dict) or doc.get("format") != JSON_FORMAT:
            raise InputError(path, "format", f"expected {JSON_FORMAT!r}")
        try:
            degree = int(doc["degree"])
            terms = doc["terms"]
            exps = [(int(t["i"]), int(t["j"])) for t in terms]
            coef = np.array([float(t["coefficient_px"]) for t in terms])
            centre = tuple(float(v) for v in doc["centre_px"])
            half = tuple(float(v) for v in doc["half_size_px"])
            rect = {k: np.asarray(doc["rectification"][k], dtype=np.float64) for k in ("P1", "P2")}
        except (KeyError, TypeError, ValueError) as exc:
            raise InputError(path, "terms", f"missing or malformed field ({exc})") from None
        if exps != bias_exponents(degree):
            raise InputError(path, "terms", f"expected the terms of degree 2..{degree} in order, got {exps}")
        if not np.isfinite(coef).all() or len(centre) != 2 or len(half) != 2 or min(half) <= 0:
            raise InputError(path, "terms", "coefficients must be finite and half_size_px positive")
        if any(v.shape != (3, 4) for v in rect.values()):
            raise InputError(path, "rectification", "P1 and P2 must be 3 x 4 matrices")
        return cls(degree, exps, coef, centre, half, rect, dict(doc.get("report", {})))


def _sample(disp: Disparity, max_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    ok = np.asarray(disp.valid, dtype=bool) & np.isfinite(disp.disparity_px)
    x, y, d = disp.x_px[ok].ravel(), disp.y_px[ok].ravel(), disp.disparity_px[ok].ravel()
    if x.size > max_points:
        # A regular stride: deterministic and spread over the whole image.
        sel = np.linspace(0, x.size - 1, max_points).astype(int)
        x, y, d = x[sel], y[sel], d[sel]
    return x, y, d


def fit_disparity_bias(views: list[Disparity], image_size: tuple[int, int], rect: dict, degree: int = 3,
                       reject_sigma: float = 4.0, flatness_m: float = 0.0, min_points: int = 5000,
                       sources: list[str] | None = None) -> DisparityBias:
    """Joint fit of one plane per plate view and the rig's shared disparity bias.

    Parameters
    ----------
    views : list of Disparity
        Correlated plate pairs (rectified, same rectification as ``rect``).
    image_size : (int, int)
        Rectified image ``(width, height)``, px; sets the normalisation.
    rect : dict
        Rectification (``P1``, ``P2``, ``Q``) the views were correlated in.
    degree : int
        Highest total degree of the bias polynomial (at least 2).
    reject_sigma : float
        Points beyond this many robust standard deviations are left out.
    flatness_m : float
        Certified flatness of the plate (peak to valley), reported as the
        disparity it amounts to at the plate's depth.
    min_points : int
        Fewest valid points a view must have.
    sources : list of str, optional
        Names of the views for messages (pair ids or files).

    Returns
    -------
    DisparityBias
        With ``report``: per-view points and residuals, the bias range over
        the measured area in px and as depth at the plate, and ``flatness_limit_px``.
    """
    if not views:
        raise ValueError("no plate views to fit")
    sources = sources or [f"view {k}" for k in range(len(views))]
    w, h = image_size
    centre, half = (0.5 * (w - 1), 0.5 * (h - 1)), (0.5 * (w - 1), 0.5 * (h - 1))
    exps = bias_exponents(degree)
    template = DisparityBias(degree, exps, np.zeros(len(exps)), centre, half,
                             {k: np.asarray(rect[k], dtype=np.float64) for k in ("P1", "P2")})
    xs, ys, ds, view_of = [], [], [], []
    for k, disp in enumerate(views):
        x, y, d = _sample(disp, _MAX_POINTS_PER_VIEW)
        if x.size < min_points:
            raise InputError(sources[k], "points", f"only {x.size} valid correlated points on the plate, at least "
                             f"{min_points} needed; is the plate in focus, speckled and filling the field?")
        xs.append(x), ys.append(y), ds.append(d), view_of.append(np.full(x.size, k))
    x, y, d, view_of = (np.concatenate(a) for a in (xs, ys, ds, view_of))
    n_views = len(views)
    # Columns: per view (x, y, 1) in normalised units, then the shared bias terms.
    u = (x - centre[0]) / half[0]
    v = (y - centre[1]) / half[1]
    plane = np.zeros((x.size, 3 * n_views))
    for k in range(n_views):
        s = view_of == k
        plane[s, 3 * k:3 * k + 3] = np.column_stack([u[s], v[s], np.ones(s.sum())])
    bias_cols = template._basis(x, y)
    design = np.hstack([plane, bias_cols])
    use = np.ones(x.size, dtype=bool)

    def solve(cols: np.ndarray, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        sol, *_ = np.linalg.lstsq(cols[keep], d[keep], rcond=None)
        return sol, d - cols @ sol

    for _ in range(_ROBUST_ITERATIONS):
        sol, res = solve(design, use)
        sd = max(_MAD_TO_SD * np.median(np.abs(res[use] - np.median(res[use]))), _MIN_SD_PX)
        new = np.abs(res) <= reject_sigma * sd
        if np.array_equal(new, use):
            break
        use = new
    sol, res = solve(design, use)
    _, res_planes = solve(plane, use)
    coef = sol[3 * n_views:]
    bias = DisparityBias(degree, exps, coef, centre, half, template.rectification)
    # The bias where the plate was measured (a polynomial says nothing beyond its data,
    # the image corners the rectification leaves empty), and what it means as depth.
    b_img = bias(x[use], y[use])
    f_px, baseline_m = focal_baseline(rect["Q"])
    depth = float(np.median(reproject(x[use], y[use], d[use], rect["Q"])[:, 2]))
    px_per_m = f_px * baseline_m / depth**2
    per_view = []
    for k in range(n_views):
        s = (view_of == k) & use
        per_view.append({"view": sources[k], "points": int(s.sum()),
                         "rms_plane_only_px": float(np.sqrt(np.mean(res_planes[s] ** 2))),
                         "rms_with_bias_px": float(np.sqrt(np.mean(res[s] ** 2)))})
    bias.report = {
        "views": per_view,
        "points_used": int(use.sum()),
        "points_rejected": int((~use).sum()),
        "plate_depth_m": depth,
        "bias_peak_to_valley_px": float(np.ptp(b_img)),
        "bias_peak_to_valley_depth_um": float(np.ptp(b_img) / px_per_m * 1e6),
        "flatness_um": float(flatness_m * 1e6),
        "flatness_limit_px": float(flatness_m * px_per_m),
        "resolved": bool(np.ptp(b_img) > flatness_m * px_per_m),
    }
    return bias


def campaign_bias(campaign, calibration_json: str | Path, params: dict) -> DisparityBias:
    """The rig's disparity bias from a campaign's flatness measurement.

    Parameters
    ----------
    campaign : roadtex.campaign.manifest.Campaign
    calibration_json : path-like
        The rig's calibration (``stereo_calibrate``).
    params : dict
        The config's ``stereo`` block (``calibration``, ``correlation``, ``flatness``).
    """
    from roadtex.stereo.images import read_pairs_csv
    from roadtex.stereo.reconstruct import calibration_and_rectification, correlate_pair

    m = campaign.stereo_flatness()
    if m is None:
        raise InputError(campaign.manifest_path, "measurements", "no stereo_rig measurement with role flatness")
    flatness_um = m.metadata.get("flatness_um")
    if flatness_um is None:
        raise InputError(campaign.manifest_path, f"measurements[{m.id}].metadata.flatness_um",
                         "the plate's certified flatness (peak to valley, um) is required")
    calib, rect = calibration_and_rectification(calibration_json, params["calibration"]["rectify_alpha"])
    pairs = read_pairs_csv(m.path)
    views = [correlate_pair(p.left, p.right, calib, rect, params["correlation"]) for p in pairs]
    f = params["flatness"]
    return fit_disparity_bias(views, rect["image_size"], rect, degree=f["degree"], reject_sigma=f["reject_sigma"],
                              flatness_m=float(flatness_um) * 1e-6, sources=[str(p.left) for p in pairs])
