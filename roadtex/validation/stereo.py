"""Accuracy of the stereo measurement against a generated campaign's truth (validation only).

- Calibration: focal lengths, principal points and baseline against the true cameras.
- Road: the reconstructed grid is aligned to the true surface by a best-fit
  rigid transform (the road frame of a measurement is arbitrary to within a
  rigid motion), then height errors are taken on the stone area, and the
  along-track PSD is compared with the truth's in the 5-500 mm band.
- Drift: the registered rig positions against the true ones, after the same alignment.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from roadtex.surface.grid import RoadGrid
from roadtex.surface.holes import fill_holes
from roadtex.surface.psd import profile_psd

# The PSD comparison uses rows measured on more than this share of their nodes (joints,
# where subsets straddle the walls, are the usual holes; they are interpolated).
_PSD_MIN_ROW_COVERAGE = 0.5
_PSD_MIN_ROWS = 64


def _longest_run(mask: np.ndarray) -> tuple[int, int]:
    best, run_start = (0, 0), None
    for i, v in enumerate(np.append(mask, False)):
        if v and run_start is None:
            run_start = i
        elif not v and run_start is not None:
            if i - run_start > best[1]:
                best = (run_start, i - run_start)
            run_start = None
    return best


# Gauss-Newton iterations of the rigid alignment; it converges in a handful from the
# odometry-based start (offsets of a few mm).
_ALIGN_ITERATIONS = 20
_ALIGN_TOL = 1e-9


def _rotation(rx, ry, rz):
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    return (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
            @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]))


def height_sampler(truth: RoadGrid):
    """``h(x, y)``: the grid's height, bilinear, held at the border beyond it (holes take the mean)."""
    z = np.where(np.isfinite(truth.z), truth.z, np.nanmean(truth.z))

    def h(x, y):
        coords = np.stack([(x - truth.x0) / truth.dx, (y - truth.y0) / truth.dy])
        return ndimage.map_coordinates(z, coords, order=1, mode="nearest")
    return h


def _smooth(z: np.ndarray, sigma_cells: float) -> np.ndarray:
    """NaN-aware Gaussian smoothing."""
    ok = np.isfinite(z)
    num = ndimage.gaussian_filter(np.where(ok, z, 0.0), sigma_cells)
    den = ndimage.gaussian_filter(ok.astype(float), sigma_cells)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ok, num / den, np.nan)


# Coarse-to-fine smoothing (m) of the alignment: a smooth surface has a wide basin of
# convergence (offsets of centimetres), the raw one the precise minimum.
_ALIGN_SCALES_M = (0.012, 0.004, 0.0)


def align_to_truth(measured: RoadGrid, truth: RoadGrid, mask: np.ndarray | None = None) -> np.ndarray:
    """Rigid transform (4x4) taking measured points onto the true surface, coarse to fine."""
    params = np.zeros(6)
    for scale in _ALIGN_SCALES_M:
        if scale > 0:
            m = measured.with_z(_smooth(measured.z, scale / measured.dx))
            t = truth.with_z(_smooth(truth.z, scale / truth.dx))
        else:
            m, t = measured, truth
        params = _align(m, t, mask, params)
    out = np.eye(4)
    out[:3, :3] = _rotation(*params[:3])
    out[:3, 3] = params[3:]
    return out


def _align(measured: RoadGrid, truth: RoadGrid, mask, params) -> np.ndarray:
    """Rigid transform (4x4) taking measured points onto the true surface.

    Minimises the height residual z' - h_true(x', y') of the transformed
    measured nodes (Gauss-Newton over three rotations and three translations;
    the truth's slopes supply the in-plane terms).

    Parameters
    ----------
    mask : ndarray of bool, optional
        Measured nodes to use (default: all finite, not modelled).
    """
    xx, yy = np.meshgrid(measured.x, measured.y, indexing="ij")
    use = np.isfinite(measured.z) & ~measured.modelled if mask is None else mask & np.isfinite(measured.z)
    p = np.column_stack([xx[use], yy[use], measured.z[use]])
    h = height_sampler(truth)
    gx_grid, gy_grid = np.gradient(np.where(np.isfinite(truth.z), truth.z, np.nanmean(truth.z)), truth.dx, truth.dy)
    params = params.copy()
    if not params.any():
        # Start from the mean height offset: the rest is small for a measured road frame.
        params[5] = float(np.mean(h(p[:, 0], p[:, 1]) - p[:, 2]))
    for _ in range(_ALIGN_ITERATIONS):
        r = _rotation(*params[:3])
        q = p @ r.T + params[3:]
        res = q[:, 2] - h(q[:, 0], q[:, 1])
        coords = np.stack([(q[:, 0] - truth.x0) / truth.dx, (q[:, 1] - truth.y0) / truth.dy])
        gx = ndimage.map_coordinates(gx_grid, coords, order=1, mode="nearest")
        gy = ndimage.map_coordinates(gy_grid, coords, order=1, mode="nearest")
        # d(res)/dq = (-gx, -gy, 1); small-angle derivatives of q about the current rotation.
        dq = np.column_stack([-gx, -gy, np.ones_like(gx)])
        c = q - params[3:]
        # Near identity the Euler-angle increments equal the small rotation vector.
        jr = np.column_stack([np.einsum("ij,ij->i", dq, np.cross(np.eye(3)[k], c)) for k in range(3)])
        jac = np.column_stack([jr, dq])
        step, *_ = np.linalg.lstsq(jac, -res, rcond=None)
        params += step
        if np.abs(step).max() < _ALIGN_TOL:
            break
    return params


def _aligned_errors(measured: RoadGrid, truth: RoadGrid, truth_labels: np.ndarray, t: np.ndarray):
    """Aligned node positions, height errors and true labels of a measured grid under transform ``t``."""
    xx, yy = np.meshgrid(measured.x, measured.y, indexing="ij")
    p = np.column_stack([xx.ravel(), yy.ravel(), measured.z.ravel()]) @ t[:3, :3].T + t[:3, 3]
    h = height_sampler(truth)
    err = (p[:, 2] - h(p[:, 0], p[:, 1])).reshape(measured.shape)
    coords = np.stack([(p[:, 0] - truth.x0) / truth.dx, (p[:, 1] - truth.y0) / truth.dy])
    lab = ndimage.map_coordinates(truth_labels.astype(float), coords, order=0, mode="nearest").reshape(measured.shape)
    inside = ((p[:, 0] >= truth.x[0]) & (p[:, 0] <= truth.x[-1]) & (p[:, 1] >= truth.y[0])
              & (p[:, 1] <= truth.y[-1])).reshape(measured.shape)
    return p, err, lab, inside


def _interior(mask: np.ndarray, margin: int) -> np.ndarray:
    return ndimage.binary_erosion(mask, iterations=margin, border_value=1) & mask


def road_accuracy(measured: RoadGrid, truth: RoadGrid, truth_labels: np.ndarray, stone_label: int,
                  band_m=(0.005, 0.5), edge_margin_m: float = 0.002) -> tuple[dict, np.ndarray, np.ndarray]:
    """Height errors on the stone area and PSD agreement after rigid alignment.

    The alignment is found in two stages: on every measured node, then on the
    sett interiors alone, on which the figures are taken. On a track measured
    in one registered chain the two agree; where the chain was bridged by dead
    reckoning (untextured ramps), the separately registered islands are
    misplaced against each other and the first alignment is a compromise
    between them: its figures are reported too (``*_global_alignment``), and
    the misplacement itself shows in the drift.

    Returns
    -------
    metrics : dict
    aligned_error : ndarray
        Height error of every measured node after alignment (NaN elsewhere), for figures.
    transform : ndarray
        The 4x4 alignment (measured road frame to the section frame).
    """
    margin = max(1, int(round(edge_margin_m / measured.dx)))
    t_global = align_to_truth(measured, truth)
    _, err_g, lab_g, inside_g = _aligned_errors(measured, truth, truth_labels, t_global)
    good = np.isfinite(measured.z) & ~measured.modelled
    stone_g = _interior((lab_g == stone_label) & inside_g, margin) & good
    t = align_to_truth(measured, truth, stone_g) if stone_g.sum() >= _PSD_MIN_ROWS**2 else t_global
    p, err, lab, inside = _aligned_errors(measured, truth, truth_labels, t)
    stone = (lab == stone_label) & inside
    # Within a few mm of a sett edge the surface falls steeply into the joint, and any
    # sub-millimetre registration offset shows as a large height error there: the
    # figures are taken on the sett interiors, and their share of the stone area is reported.
    interior = _interior(stone, margin)
    measured_stone = interior & np.isfinite(err) & ~measured.modelled
    e = err[measured_stone]
    e_g = err_g[stone_g]
    # PSDs of the measured grid and of the truth's own grid over the same area: no
    # re-interpolation of the truth, which would itself low-pass the short waves. The
    # area is the longest stretch of rows that is measured (not modelled) almost
    # everywhere; its few holes are interpolated.
    rows = good.mean(axis=1) > _PSD_MIN_ROW_COVERAGE
    start, length = _longest_run(rows)
    if length < _PSD_MIN_ROWS:
        raise ValueError(f"no measured stretch of at least {_PSD_MIN_ROWS} rows for the PSD comparison")
    sub = slice(start, start + length)
    x_al, y_al = p[:, 0].reshape(measured.shape)[sub], p[:, 1].reshape(measured.shape)[sub]
    # Truth on the measured nodes: the nearest true node (no interpolation, which would
    # itself low-pass the short waves), with the measurement's holes, filled the same way,
    # so the ratio shows the measurement's own fidelity where it measured.
    ii = np.clip(np.rint((np.nan_to_num(x_al) - truth.x0) / truth.dx).astype(int), 0, truth.shape[0] - 1)
    jj = np.clip(np.rint((np.nan_to_num(y_al) - truth.y0) / truth.dy).astype(int), 0, truth.shape[1] - 1)
    holes = ~good[sub]
    z_sub, _ = fill_holes(np.where(holes, np.nan, measured.z[sub]))
    t_sub, _ = fill_holes(np.where(holes, np.nan, truth.z[ii, jj]))
    n, g_meas, _ = profile_psd(z_sub, measured.dx, window="hann")
    _, g_true, _ = profile_psd(t_sub, measured.dx, window="hann")
    # What the road products see: the filled measurement against the complete truth.
    i0, i1 = np.searchsorted(truth.x, [np.nanmin(x_al), np.nanmax(x_al)])
    j0, j1 = np.searchsorted(truth.y, [np.nanmin(y_al), np.nanmax(y_al)])
    _, g_full, _ = profile_psd(truth.z[i0:i1, j0:j1], truth.dx, window="hann", min_valid_fraction=0.5)
    n_full = np.fft.rfftfreq(i1 - i0, truth.dx)[1:g_full.size + 1]
    g_full = np.interp(n, n_full, g_full)
    band = (n >= 1 / band_m[1]) & (n <= 1 / band_m[0])
    edges = np.geomspace(1 / band_m[1], 1 / band_m[0], 8)
    ratios, ratios_full = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = band & (n >= lo) & (n < hi)
        if sel.any():
            ratios.append(float(g_meas[sel].sum() / g_true[sel].sum()))
            ratios_full.append(float(g_meas[sel].sum() / g_full[sel].sum()))
    rot = np.degrees(np.arccos(np.clip((np.trace(t[:3, :3]) - 1) / 2, -1, 1)))
    metrics = {
        "alignment_translation_mm": (t[:3, 3] * 1e3).tolist(),
        "alignment_rotation_deg": float(rot),
        # The rotation about the vertical: a vehicle driven straight along x over the measured road crosses
        # its setts' joints at this angle from where it crosses the true ones (the road's frame is the path).
        "alignment_yaw_deg": float(np.degrees(np.arctan2(t[1, 0], t[0, 0]))),
        "stone_coverage": float(measured_stone.sum() / max(stone.sum(), 1)),
        "stone_edge_margin_mm": edge_margin_m * 1e3,
        "stone_rms_error_mm": float(np.sqrt(np.mean(e**2)) * 1e3) if e.size else None,
        "stone_p90_abs_error_mm": float(np.percentile(np.abs(e), 90) * 1e3) if e.size else None,
        "all_rms_error_mm": float(np.sqrt(np.nanmean(err[~measured.modelled] ** 2)) * 1e3),
        "stone_rms_error_global_alignment_mm": float(np.sqrt(np.mean(e_g**2)) * 1e3) if e_g.size else None,
        "all_rms_error_global_alignment_mm": float(np.sqrt(np.nanmean(err_g[~measured.modelled] ** 2)) * 1e3),
        "alignment_difference_mm": (np.abs(t[:3, 3] - t_global[:3, 3]) * 1e3).tolist(),
        "psd_ratio_octaves": ratios,
        "psd_max_deviation": float(max(abs(r - 1) for r in ratios)) if ratios else None,
        "psd_ratio_octaves_filled_grid": ratios_full,
        "psd_max_deviation_filled_grid": float(max(abs(r - 1) for r in ratios_full)) if ratios_full else None,
        "psd_band_m": list(band_m),
        "psd_stretch_m": [float(measured.x[start]), float(measured.x[start + length - 1])],
    }
    return metrics, err, t


def drift(est_centres: np.ndarray, true_centres: np.ndarray, t_align: np.ndarray) -> dict:
    """Position error of the registered rig along the run, after the surface alignment.

    The error of the first pair is removed (it is absorbed by the alignment's
    choice of origin); what remains grows with the chain: the drift.
    """
    est = est_centres @ t_align[:3, :3].T + t_align[:3, 3]
    e = est - true_centres
    e = e - e[0]
    d = np.linalg.norm(e, axis=1)
    travelled = float(np.linalg.norm(true_centres[-1] - true_centres[0]))
    return {"drift_end_mm": float(d[-1] * 1e3), "drift_max_mm": float(d.max() * 1e3),
            "travelled_m": travelled, "drift_per_m_mm": float(d[-1] * 1e3 / travelled) if travelled else None}


# Acceptance limits of the stereo measurement (the validation targets).
TARGETS = {
    "rms_stereo_px": 0.3,
    "focal_error_pct": 0.5,
    "baseline_error_pct": 0.5,
    "stone_rms_error_mm": 0.3,
    "stone_coverage": 0.9,
    "psd_max_deviation": 0.2,
    "drift_end_mm": 2.0,
}


def calibration_accuracy(calib, rig: dict) -> dict:
    """Calibrated intrinsics and baseline against the true rig (``truth/stereo/rig.json``)."""
    kl, kr = np.asarray(rig["left"]["K"]), np.asarray(rig["right"]["K"])
    f_err = [100 * abs(calib.K1[0, 0] / kl[0, 0] - 1), 100 * abs(calib.K2[0, 0] / kr[0, 0] - 1)]
    return {
        "rms_stereo_px": float(calib.rms_stereo_px),
        "focal_error_pct": float(max(f_err)),
        "principal_point_error_px": float(max(np.hypot(*(calib.K1[:2, 2] - kl[:2, 2])),
                                              np.hypot(*(calib.K2[:2, 2] - kr[:2, 2])))),
        "baseline_m": float(calib.baseline_m),
        "baseline_true_m": float(rig["baseline_m"]),
        "baseline_error_pct": float(100 * abs(calib.baseline_m / rig["baseline_m"] - 1)),
    }


def validate_section(calib, rig: dict, grid: RoadGrid, poses, truth: RoadGrid, labels: np.ndarray,
                     true_poses, stone_label: int) -> dict:
    """All accuracy figures of one section's stereo measurement, with pass flags."""
    road, err, t = road_accuracy(grid, truth, labels, stone_label)
    est = poses[["rig_x_m", "rig_y_m", "rig_z_m"]].to_numpy()
    true = 0.5 * (true_poses[["left_cx_m", "left_cy_m", "left_cz_m"]].to_numpy()
                  + true_poses[["right_cx_m", "right_cy_m", "right_cz_m"]].to_numpy())
    d = drift(est, true, t)
    e = err[np.isfinite(err) & ~grid.modelled]
    hist, edges = np.histogram(np.clip(e * 1e3, -3, 3), bins=60, range=(-3, 3))
    est_al = est @ t[:3, :3].T + t[:3, 3]
    along = np.linalg.norm((est_al - true) - (est_al - true)[0], axis=1)
    out = {**calibration_accuracy(calib, rig), **road, **d,
           "error_histogram_mm": {"counts": hist.tolist(), "edges": edges.tolist()},
           "drift_along_run": {"x_m": true[:, 0].tolist(), "error_mm": (along * 1e3).tolist()},
           "modelled_fraction": grid.modelled_fraction, "missing_fraction": grid.missing_fraction}
    out["targets"] = TARGETS
    out["pass"] = {k: (out[k] is not None and (out[k] >= v if k == "stone_coverage" else out[k] <= v))
                   for k, v in TARGETS.items()}
    return out
