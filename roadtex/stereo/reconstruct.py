"""From stereo image pairs of a section to a 1 mm road grid.

Per pair: rectify, correlate (subset DIC), triangulate into the left camera's
frame. Per section: register successive pairs by tracked image features and
a rigid fit, chain the transforms into poses, level the chain into a road
frame (z up, x along travel, origin from odometry), tie the pairs after a
dead-reckoned gap to the layout's known profile, merge the clouds and
interpolate them onto the grid by capped inverse-distance weighting, then
complete the ramps the rig could not see from their known geometry.
"""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from roadtex.errors import InputError
from roadtex.stereo import correlate as corr
from roadtex.stereo import triangulate as tri
from roadtex.stereo.calibration import StereoCalibration, rectify, rectify_pair
from roadtex.stereo.flatness import DisparityBias
from roadtex.stereo.images import load_gray, load_pair
from roadtex.stereo.interpolate import grid_from_points
from roadtex.stereo.profile_tie import ProfileTie, known_profile, tie_to_known_profile
from roadtex.stereo.registration import RigidFit, apply, chain, ransac_rigid, refine_out_of_plane, road_frame
from roadtex.surface.grid import RoadGrid
from roadtex.surface.ramp_model import RampModel, complete_ramps

log = logging.getLogger("roadtex.stereo")
# Points needed to fit the road plane that levels the road frame.
_MIN_PLANE_POINTS = 1000
# Dense points farther apart than this many RANSAC thresholds are outside the overlap.
_DENSE_DISTANCE_FACTOR = 3.0


@dataclasses.dataclass
class PairCloud:
    """Points of one pair in its left camera's frame (metres).

    ``pixels`` are the points' positions in the unrectified left image, used to
    give tracked features a 3-D position.
    """

    pair_id: str
    points: np.ndarray
    quality: np.ndarray
    pixels: np.ndarray
    valid_fraction: float


def disparity_range(calib: StereoCalibration, rect: dict, depth_min_m: float, depth_max_m: float) -> tuple[float, float]:
    """Disparity interval (px) of the rectified pair for depths in [depth_min, depth_max]."""
    f = float(rect["P1"][0, 0])
    b = calib.baseline_m
    # Rectification may shift the principal points apart; the Q matrix carries that offset.
    offset = float(rect["P1"][0, 2] - rect["P2"][0, 2])
    return f * b / depth_max_m + offset, f * b / depth_min_m + offset


def _near_invalid(img: np.ndarray, subset_px: int) -> np.ndarray:
    """Pixels within half a subset of an invalid (NaN) pixel or of the image border."""
    bad = ~np.isfinite(img)
    bad[[0, -1], :] = True
    bad[:, [0, -1]] = True
    r = subset_px // 2 + 1
    return cv2.dilate(bad.astype(np.uint8), np.ones((2 * r + 1, 2 * r + 1), np.uint8)).astype(bool)


def correlate_pair(left: Path, right: Path, calib: StereoCalibration, rect: dict, params: dict) -> corr.Disparity:
    """Sub-pixel disparities of one image pair on its rectified images.

    Points whose subset reaches the border of either rectified image are rejected.
    """
    L, R = load_pair(left, right)
    if (L.shape[1], L.shape[0]) != tuple(calib.image_size):
        raise InputError(left, "image size", f"{L.shape[1]} x {L.shape[0]} px, but the calibration is for "
                         f"{calib.image_size[0]} x {calib.image_size[1]} px")
    lr, rr = rectify_pair(L, R, rect)
    # Rectification leaves pixels with no source image as NaN; a flat fill makes them
    # texture-less, so correlation rejects them instead of matching an artificial edge.
    edge_l = _near_invalid(lr, params["subset_px"])
    edge_r = _near_invalid(rr, params["subset_px"])
    lr = np.where(np.isfinite(lr), lr, np.nanmedian(lr)).astype(np.float32)
    rr = np.where(np.isfinite(rr), rr, np.nanmedian(rr)).astype(np.float32)
    d_min, d_max = disparity_range(calib, rect, params["depth_min_m"], params["depth_max_m"])
    disp = corr.correlate(lr, rr, subset_px=params["subset_px"], step_px=params["step_px"],
                          d_min=d_min, d_max=d_max, min_zncc=params["min_zncc"])
    # A subset that reaches beyond either image's valid area (the image border after
    # rectification) mixes in the flat fill and biases its point: drop those points.
    xs, ys = disp.x_px, disp.y_px
    xr = np.clip(np.rint(xs - np.nan_to_num(disp.disparity_px)), 0, rr.shape[1] - 1).astype(int)
    yi = np.clip(np.rint(ys), 0, lr.shape[0] - 1).astype(int)
    xi = np.clip(np.rint(xs), 0, lr.shape[1] - 1).astype(int)
    bad = edge_l[yi, xi] | edge_r[yi, xr]
    disp.valid = disp.valid & ~bad
    disp.disparity_px = np.where(disp.valid, disp.disparity_px, np.nan)
    return disp


def reconstruct_pair(pair_id: str, left: Path, right: Path, calib: StereoCalibration, rect: dict,
                     params: dict, bias=None) -> PairCloud:
    """Dense points of one image pair in the left camera frame.

    ``bias`` (a :class:`roadtex.stereo.flatness.DisparityBias`) is subtracted
    from the disparities before triangulation when given.
    """
    disp = correlate_pair(left, right, calib, rect, params)
    if bias is not None:
        disp = bias.correct(disp)
    pts_rect, quality = tri.disparity_to_points(disp, rect["Q"])
    pts = tri.to_left_camera(pts_rect, rect["R1"])
    if pts.shape[0] == 0:
        # A pair that sees only an untextured surface (a ramp plate longer than the field)
        # has nothing to correlate: an empty cloud, bridged by odometry in registration.
        log.warning("pair %s: no point correlated (untextured view?)", pair_id)
        return PairCloud(pair_id, np.zeros((0, 3)), np.zeros(0), np.zeros((0, 2)), float(np.mean(disp.valid)))
    pix, _ = cv2.projectPoints(pts.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), calib.K1, calib.D1)
    valid_fraction = float(np.mean(disp.valid))
    log.info("pair %s: %d points (%.1f %% of samples valid)", pair_id, pts.shape[0], 100 * valid_fraction)
    return PairCloud(pair_id, pts.astype(np.float64), np.asarray(quality, dtype=np.float64), pix.reshape(-1, 2),
                     valid_fraction)


def save_clouds(clouds: list[PairCloud], path: str | Path) -> None:
    """All pair clouds of a section in one NPZ (arrays prefixed by the pair index)."""
    arrays = {"pair_ids": np.array([c.pair_id for c in clouds]),
              "valid_fraction": np.array([c.valid_fraction for c in clouds])}
    for i, c in enumerate(clouds):
        arrays[f"points_{i}"] = c.points.astype(np.float32)
        arrays[f"quality_{i}"] = c.quality.astype(np.float32)
        arrays[f"pixels_{i}"] = c.pixels.astype(np.float32)
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)


def load_clouds(path: str | Path) -> list[PairCloud]:
    try:
        with np.load(path, allow_pickle=False) as data:
            ids = [str(s) for s in data["pair_ids"]]
            vf = data["valid_fraction"]
            return [PairCloud(pid, data[f"points_{i}"].astype(np.float64), data[f"quality_{i}"].astype(np.float64),
                              data[f"pixels_{i}"].astype(np.float64), float(vf[i])) for i, pid in enumerate(ids)]
    except (OSError, KeyError, ValueError) as exc:
        raise InputError(path, "clouds", f"not a readable stereo cloud file ({exc})") from exc


def _features(image: np.ndarray, max_features: int):
    sift = cv2.SIFT_create(nfeatures=max_features)
    kp, desc = sift.detectAndCompute(image, None)
    return np.array([k.pt for k in kp], dtype=np.float64).reshape(-1, 2), desc


def _match(desc_a, desc_b, ratio: float) -> np.ndarray:
    """Mutual nearest neighbours passing Lowe's ratio test: (M, 2) index pairs."""
    if desc_a is None or desc_b is None or len(desc_a) < 2 or len(desc_b) < 2:
        return np.zeros((0, 2), dtype=int)
    matcher = cv2.BFMatcher(cv2.NORM_L2)
    ab = matcher.knnMatch(desc_a, desc_b, k=2)
    ba = {m[0].queryIdx: m[0].trainIdx for m in matcher.knnMatch(desc_b, desc_a, k=1) if m}
    out = [(m.queryIdx, m.trainIdx) for m, n in (p for p in ab if len(p) == 2)
           if m.distance < ratio * n.distance and ba.get(m.trainIdx) == m.queryIdx]
    return np.array(out, dtype=int).reshape(-1, 2)


def _points_at_pixels(cloud: PairCloud, pixels: np.ndarray, radius_px: float) -> tuple[np.ndarray, np.ndarray]:
    """3-D positions of image features from the dense cloud (IDW of cloud points within radius)."""
    if cloud.points.shape[0] == 0:
        return np.full((pixels.shape[0], 3), np.nan), np.zeros(pixels.shape[0], dtype=bool)
    tree = cKDTree(cloud.pixels)
    d, idx = tree.query(pixels, k=4, distance_upper_bound=radius_px)
    found = np.isfinite(d)
    ok = found.sum(axis=1) >= 2
    w = np.where(found, 1.0 / np.maximum(d, 1e-3), 0.0)
    safe = np.where(found, idx, 0)
    with np.errstate(invalid="ignore"):
        pts = (w[..., None] * cloud.points[safe]).sum(axis=1) / w.sum(axis=1, keepdims=True)
    return pts, ok


def _up_in_camera(cloud: PairCloud) -> np.ndarray | None:
    """Road normal (towards the camera) in a pair's camera frame, or None without points."""
    if cloud.points.shape[0] < _MIN_PLANE_POINTS:
        return None
    c = cloud.points.mean(axis=0)
    n = np.linalg.svd(cloud.points - c, full_matrices=False)[2][2]
    return -n if np.dot(-c, n) < 0 else n


def register_pairs(left_images: list[Path], clouds: list[PairCloud], params: dict, rng: np.random.Generator,
                   odometry_m: np.ndarray, segments: list[dict] | None = None) -> tuple[list[np.ndarray], list[dict]]:
    """Pair-to-pair rigid transforms (each maps pair i+1 into pair i).

    Successive pairs are registered by tracked features. Where their overlap
    has no texture (a smooth ramp plate), no feature has a 3-D position on
    both sides; that link is then dead-reckoned as a real trailer would: a
    pure translation by the odometry increment along the mean travel
    direction of the links that did register. Each link's method is reported.

    Raises
    ------
    InputError
        If no link at all can be registered from features.
    """
    feats = [_features(load_gray(p), params["max_features"]) for p in left_images]
    fits: list[RigidFit | None] = []
    report = []
    for i in range(len(clouds) - 1):
        (pa, da), (pb, db) = feats[i], feats[i + 1]
        m = _match(da, db, params["ratio"])
        entry = {"pair": clouds[i + 1].pair_id, "to": clouds[i].pair_id, "matches": int(len(m)), "with_3d": 0}
        fit = None
        if len(m):
            xa, oka = _points_at_pixels(clouds[i], pa[m[:, 0]], params["lookup_radius_px"])
            xb, okb = _points_at_pixels(clouds[i + 1], pb[m[:, 1]], params["lookup_radius_px"])
            ok = oka & okb
            entry["with_3d"] = int(ok.sum())
            try:
                fit = ransac_rigid(xb[ok], xa[ok], params["ransac_threshold_mm"] * 1e-3, rng,
                                   iterations=params["ransac_iterations"], min_inliers=params["min_inliers"])
            except ValueError as exc:
                entry["failure"] = str(exc)
        if fit is not None and params.get("refine_dense", True):
            # Height and tilt from the dense overlap, in-plane motion from the features.
            refined, info = refine_out_of_plane(clouds[i + 1].points, clouds[i].points, fit.transform,
                                                params["ransac_threshold_mm"] * 1e-3 * _DENSE_DISTANCE_FACTOR,
                                                rng=rng, max_slope_deg=params["refine_max_slope_deg"])
            fit = RigidFit(refined, fit.inliers, fit.rms_m, fit.n_matches)
            entry["dense_refinement"] = info
        if fit is not None:
            entry.update(method="features", inliers=fit.n_inliers, rms_mm=fit.rms_m * 1e3)
            log.info("registered %s -> %s: %d inliers of %d, rms %.3f mm", entry["pair"], entry["to"],
                     fit.n_inliers, entry["with_3d"], fit.rms_m * 1e3)
        fits.append(fit)
        report.append(entry)
    good = [f.transform[:3, 3] for f in fits if f is not None]
    if not good:
        raise InputError(left_images[0], "registration", "no pair could be registered to its neighbour from image "
                         "features; check the overlap of successive pairs and the texture of the road")
    direction = np.mean([t / np.linalg.norm(t) for t in good], axis=0)
    direction /= np.linalg.norm(direction)
    ups = [u for u in (_up_in_camera(c) for c in clouds) if u is not None]
    up = np.mean(ups, axis=0) / np.linalg.norm(np.mean(ups, axis=0)) if ups else None
    if up is not None:
        direction = direction - np.dot(direction, up) * up
        direction /= np.linalg.norm(direction)
    rise = known_profile(segments or [], np.asarray(odometry_m, dtype=np.float64))
    relative = []
    for i, fit in enumerate(fits):
        if fit is not None:
            relative.append(fit.transform)
            continue
        t = np.eye(4)
        # Transforms map pair i+1 into pair i, so the camera centre of pair i+1 lies ahead,
        # and as much higher as the road rises there (the rig rides on the road).
        t[:3, 3] = direction * float(odometry_m[i + 1] - odometry_m[i])
        if up is not None:
            t[:3, 3] += up * float(rise[i + 1] - rise[i])
        relative.append(t)
        report[i].update(method="odometry", inliers=0, rms_mm=None)
        log.warning("%s -> %s: no textured overlap (%s); dead-reckoned from odometry", report[i]["pair"],
                    report[i]["to"], report[i].get("failure", "no matches"))
    return relative, report


def rig_centre_in_left(calib: StereoCalibration) -> np.ndarray:
    """Midpoint of the two optical centres in the left camera's frame.

    The rig's reference point, which odometry and the run's centre line refer
    to; the right camera's centre in the left frame is -R^T T.
    """
    return 0.5 * (-calib.R.T @ calib.T.ravel())


def build_road(clouds: list[PairCloud], relative: list[np.ndarray], odometry_m: np.ndarray, section: dict,
               params: dict, ramp: RampModel, rig_centre: np.ndarray, link_methods: list[str] | None = None,
               tie: ProfileTie | None = None) -> tuple[RoadGrid, pd.DataFrame, dict]:
    """Merge registered clouds into a levelled 1 mm road grid with modelled ramps.

    With ``link_methods`` (how each pair was registered to the one before it)
    and ``tie``, the pairs after a dead-reckoned gap are tied to the section's
    known profile first (:func:`roadtex.stereo.profile_tie.tie_to_known_profile`).

    Returns
    -------
    grid : RoadGrid
    poses : DataFrame
        Left-camera pose of every pair in the road frame (world-from-camera
        rotation ``r00``..``r22`` and centre ``tx_m``, ``ty_m``, ``tz_m``), the
        rig centre ``rig_x_m``, ``rig_y_m``, ``rig_z_m`` and the odometry.
    report : dict
        Drift against odometry, holes, ramp completion.
    """
    poses = chain(relative)
    centres = np.array([apply(p, rig_centre[None, :])[0] for p in poses])
    # The road plane comes from the first pair that saw texture, in the first pair's frame.
    first = next((i for i, c in enumerate(clouds) if c.points.shape[0] >= _MIN_PLANE_POINTS), None)
    if first is None:
        raise InputError(section.get("name", "section"), "clouds", "no pair of the run has correlated points")
    t_road = road_frame(apply(poses[first], clouds[first].points), centres, float(odometry_m[0]))
    world = [t_road @ p for p in poses]
    tie_report = []
    if tie is not None and link_methods is not None:
        world, tie_report = tie_to_known_profile(world, clouds, link_methods, section.get("segments", []), tie,
                                                 section.get("name", "section"), frame_pair=first)
    pts = np.vstack([apply(w, c.points) for w, c in zip(world, clouds)])
    qual = np.concatenate([c.quality for c in clouds])
    step = params["step_mm"] * 1e-3
    half = 0.5 * section["width_m"]
    x_lo = max(0.0, np.floor(pts[:, 0].min() / step) * step)
    x_hi = min(section["length_m"], pts[:, 0].max())
    y_lo = max(-half, np.ceil(pts[:, 1].min() / step) * step)
    y_hi = min(half, pts[:, 1].max())
    grid = grid_from_points(pts, x_lo, x_hi, y_lo, y_hi, step, params["radius_mm"] * 1e-3, params["k"],
                            params["power"], weights=np.clip(qual, 1e-3, None),
                            meta={"source_format": "stereo", "pairs": len(clouds)})
    measured_missing = grid.missing_fraction
    grid, ramp_report = complete_ramps(grid, section.get("segments", []), ramp)
    centres_road = np.array([apply(w, rig_centre[None, :])[0] for w in world])
    along = centres_road[:, 0]
    # Odometry has its own scale error (tyre radius), so compare shapes: fit
    # odometry = a + s * registered, and report s and what the line leaves (the random
    # walk of the chain shows there, beyond the encoder's own noise).
    if len(along) >= 3:
        s_fit, a_fit = np.polyfit(along, odometry_m, 1)
    else:
        s_fit, a_fit = 1.0, float(odometry_m[0] - along[0])
    resid = odometry_m - (a_fit + s_fit * along)
    rows = []
    for c, w, od in zip(clouds, world, odometry_m):
        r = w[:3, :3]
        rc = apply(w, rig_centre[None, :])[0]
        rows.append({"pair_id": c.pair_id, **{f"r{i}{j}": r[i, j] for i in range(3) for j in range(3)},
                     "tx_m": w[0, 3], "ty_m": w[1, 3], "tz_m": w[2, 3],
                     "rig_x_m": rc[0], "rig_y_m": rc[1], "rig_z_m": rc[2], "odometry_m": od})
    report = {
        "pairs": len(clouds),
        "points": int(pts.shape[0]),
        "grid_shape": list(grid.shape),
        "missing_fraction_measured": measured_missing,
        "missing_fraction_after_ramps": grid.missing_fraction,
        "modelled_fraction": grid.modelled_fraction,
        "ramps": ramp_report,
        "profile_tie": tie_report,
        "odometry_scale_vs_registration": float(s_fit),
        "odometry_residual_rms_mm": float(np.sqrt(np.mean(resid**2)) * 1e3),
        "odometry_residual_max_mm": float(np.abs(resid).max() * 1e3),
        "lateral_excursion_mm": float(np.ptp(centres_road[:, 1]) * 1e3),
        "registered_length_m": float(along[-1] - along[0]),
        "odometry_length_m": float(odometry_m[-1] - odometry_m[0]),
    }
    return grid, pd.DataFrame(rows), report


def calibration_and_rectification(path: str | Path, alpha: float) -> tuple[StereoCalibration, dict]:
    calib = StereoCalibration.from_json(path)
    # The cameras are toed in to converge on the road; keeping the rectified principal
    # points apart (no CALIB_ZERO_DISPARITY) keeps the road near zero disparity, so the
    # whole common field is correlated instead of losing a strip as wide as f b / Z.
    return calib, rectify(calib, alpha, zero_disparity=False)


def _ramp_model(cfg: dict) -> RampModel:
    return RampModel(min_measured_fraction=cfg["min_measured_fraction"], edge_window_m=cfg["edge_window_mm"] * 1e-3,
                     top_percentile=cfg["top_percentile"], plate=cfg["plate"],
                     min_edge_span_m=cfg["min_edge_span_mm"] * 1e-3)


def section_clouds(campaign, section: str, calibration_json: str | Path, params: dict,
                   bias_json: str | Path | None = None) -> list[PairCloud]:
    """Dense clouds of every image pair of a section's stereo measurement.

    ``params`` is the config's ``stereo`` block; ``bias_json`` the rig's
    disparity bias from the flatness reference (no correction without it).
    """

    from roadtex.stereo.images import read_pairs_csv

    m = campaign.stereo_road(section)
    if m is None:
        raise InputError(campaign.manifest_path, "measurements", f"section {section!r} has no stereo_rig road measurement")
    calib, rect = calibration_and_rectification(calibration_json, params["calibration"]["rectify_alpha"])
    bias = None
    if bias_json is not None:
        bias = DisparityBias.from_json(bias_json)
        bias.check_rectification(rect, bias_json)
    pairs = read_pairs_csv(m.path)
    clouds = []
    for k, p in enumerate(pairs, 1):
        clouds.append(reconstruct_pair(p.pair_id, p.left, p.right, calib, rect, params["correlation"], bias))
        log.info("pair %d of %d correlated (%.0f %%)", k, len(pairs), 100 * k / len(pairs))
    return clouds


def read_odometry(path: Path, n_pairs: int) -> np.ndarray:
    """The ``odometry_m`` column of a stereo pairs CSV, validated."""
    try:
        df = pd.read_csv(path)
    except Exception as exc:  # pandas raises several types for damaged CSVs
        raise InputError(path, "file", f"not a readable CSV ({exc})") from exc
    if "odometry_m" not in df.columns:
        raise InputError(path, "odometry_m", "column missing; road pairs need the rig's along-track position")
    odo = pd.to_numeric(df["odometry_m"], errors="coerce").to_numpy()
    if odo.size != n_pairs or not np.isfinite(odo).all():
        raise InputError(path, "odometry_m", "must be a finite number for every pair")
    if np.any(np.diff(odo) <= 0):
        raise InputError(path, "odometry_m", "must increase from pair to pair (the rig moves forward)")
    return odo


def section_road(campaign, section: str, clouds: list[PairCloud], calibration_json: str | Path, params: dict,
                 seed: int) -> tuple[RoadGrid, pd.DataFrame, dict, list[dict]]:
    """Register a section's clouds and build its road grid (see :func:`build_road`)."""
    from roadtex.stereo.images import read_pairs_csv

    m = campaign.stereo_road(section)
    pairs = read_pairs_csv(m.path)
    if [p.pair_id for p in pairs] != [c.pair_id for c in clouds]:
        raise InputError(m.path, "pair_id", "the pairs differ from those of the correlated clouds; re-run correlation")
    odo = read_odometry(m.path, len(pairs))
    calib = StereoCalibration.from_json(calibration_json)
    relative, reg_report = register_pairs([p.left for p in pairs], clouds, params["registration"],
                                          np.random.default_rng(seed), odo,
                                          campaign.sections[section].get("segments", []))
    grid, poses, report = build_road(clouds, relative, odo, {"name": section, **campaign.sections[section]},
                                     params["interpolation"], _ramp_model(params["ramp_model"]),
                                     rig_centre_in_left(calib), [link["method"] for link in reg_report],
                                     ProfileTie.from_config(params["registration"]["profile_tie"]))
    grid.meta.update({"section": section, "measurement_id": m.id, "instrument": "stereo_rig", "source": str(m.path)})
    report["links_dead_reckoned"] = sum(1 for link in reg_report if link["method"] == "odometry")
    return grid, poses, report, reg_report
