"""Tying the pairs after a dead-reckoned gap to the section's known profile.

Where successive pairs share no texture (the ramp plates), the link between
them is dead-reckoned from odometry with the rig's rotation held
(:func:`roadtex.stereo.reconstruct.register_pairs`). The rig's pitch and roll
change from pair to pair by a few tenths of a degree, which that link cannot
see, and every pair chained after it inherits the error: a block beyond a
ramp is lifted and tilted against the floors, and ramps modelled from its
edges lean (docs/stereo.md measures it on the study's trailer block).

The layout says more than the dead reckoning uses: the segments without a
stated rise are level at the height the rises before them add up to
(:func:`known_profile`). So each run of feature-registered pairs after a gap
is moved rigidly, with everything chained after it, to put the plane through
its points on those segments onto the known profile: a heave and a rotation
about the centre of those points undoing the plane's pitch and roll. The
plane is the least-squares mean plane of the points (the reference plane of
ISO 25178), so ``rise_m`` is read as the step between the level segments'
mean planes. The in-plane errors (along, across, yaw) stay; no height can
show them.

The run holding the pair the road frame was levelled on, and every run before
it, is never moved; that run's mean plane against the known profile is the
datum the others are tied to (zero when the frame is levelled on the
approach, as it is when the section starts on a textured level segment).
A run with too few points on level segments is left as chained, one whose
points spread too little to fix a tilt is tied in height only. A correction
larger than a dead-reckoned link could plausibly cause is refused: the layout's profile
then contradicts the measurement (a wrong ``rise_m``, or a road that is not
level where the layout says it is), which the user must resolve.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.spatial.transform import Rotation

from roadtex.errors import InputError
from roadtex.stereo.registration import apply

__all__ = ["LINK_METHODS", "ProfileTie", "feature_runs", "known_profile", "tie_to_known_profile"]

#: How a pair can be registered to the one before it.
LINK_METHODS = ("features", "odometry")


@dataclasses.dataclass(frozen=True)
class ProfileTie:
    """Parameters of the tie (config ``stereo.registration.profile_tie``).

    Attributes
    ----------
    enabled : bool
        Without it the chained poses are kept (a road whose grade after a gap
        the layout does not state).
    margin_m : float
        Points are taken this far inside a level segment's ends (the ramp's
        foot and the block's edge are neither).
    min_points : int
        A run with fewer points on level segments is not tied.
    min_extent_m : float
        A run whose points span less than this along or across the road is
        tied in height only: a narrow strip leaves its tilt undetermined.
    max_heave_m, max_tilt_rad : float
        Largest correction accepted (the tilt along and across checked each
        on its own); beyond it the profile and the measurement disagree
        (InputError).
    """

    enabled: bool = True
    margin_m: float = 0.02
    min_points: int = 2000
    min_extent_m: float = 0.1
    max_heave_m: float = 0.05
    max_tilt_rad: float = float(np.deg2rad(3.0))

    @classmethod
    def from_config(cls, cfg: dict) -> "ProfileTie":
        """From the schema-validated config block (every key present)."""
        return cls(enabled=bool(cfg["enabled"]), margin_m=cfg["margin_mm"] * 1e-3, min_points=int(cfg["min_points"]),
                   min_extent_m=cfg["min_extent_mm"] * 1e-3, max_heave_m=cfg["max_heave_mm"] * 1e-3,
                   max_tilt_rad=float(np.deg2rad(cfg["max_tilt_deg"])))


def known_profile(segments: list[dict], x: np.ndarray) -> np.ndarray:
    """Road height change from the section start implied by the segments' known rises.

    Linear within a segment that states ``rise_m``, flat elsewhere: the geometry a
    user measures with a tape (ramp heights), not a measurement of the texture.
    """
    z = np.zeros_like(np.asarray(x, dtype=np.float64))
    for seg in segments:
        if seg.get("rise_m") is None:
            continue
        frac = np.clip((x - seg["x_start_m"]) / (seg["x_end_m"] - seg["x_start_m"]), 0.0, 1.0)
        z = z + seg["rise_m"] * frac
    return z


def feature_runs(link_methods: list[str]) -> list[list[int]]:
    """Pair indices grouped into runs joined by feature-registered links.

    ``link_methods[i]`` is how pair i+1 was registered to pair i (one of
    :data:`LINK_METHODS`).
    """
    unknown = sorted(set(link_methods) - set(LINK_METHODS))
    if unknown:
        raise ValueError(f"link methods {unknown}: expected one of {LINK_METHODS}")
    runs = [[0]]
    for i, method in enumerate(link_methods):
        if method == "features":
            runs[-1].append(i + 1)
        else:
            runs.append([i + 1])
    return runs


def _on_level_segments(points: np.ndarray, segments: list[dict], margin_m: float) -> np.ndarray:
    """Mask of the finite points on segments the layout states level (without ``rise_m``)."""
    keep = np.zeros(points.shape[0], dtype=bool)
    for seg in segments:
        if seg.get("rise_m") is None:
            keep |= (points[:, 0] >= seg["x_start_m"] + margin_m) & (points[:, 0] <= seg["x_end_m"] - margin_m)
    return keep & np.isfinite(points).all(axis=1)


def _mean_plane(x: np.ndarray, y: np.ndarray, dz: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares ``dz = a + b x + c y`` (x, y centred) and its residual rms.

    Not trimmed: a paving's joints are part of its mean plane (a fit without
    them lifts a paving's level by millimetres; docs/stereo.md).
    """
    design = np.column_stack([np.ones_like(x), x, y])
    coef = np.linalg.lstsq(design, dz, rcond=None)[0]
    return coef, float(np.sqrt(np.mean((dz - design @ coef) ** 2)))


def _levelling(b: float, c: float) -> np.ndarray:
    """Rotation taking the normal of ``z = b x + c y`` onto +z (the smallest such rotation)."""
    n = np.array([-b, -c, 1.0]) / np.sqrt(1.0 + b * b + c * c)
    return Rotation.align_vectors([[0.0, 0.0, 1.0]], [n])[0].as_matrix()


def _run_plane(world, clouds, run: list[int], segments: list[dict], tie: ProfileTie,
               entry: dict) -> tuple[np.ndarray, np.ndarray, float] | None:
    """A run's mean plane against the known profile on level segments (coefficients, centre, mean
    height), or None with the reason in ``entry`` when it has too few points; over too narrow a strip
    only its level (the tilt coefficients zero, the reason in ``entry["tilt"]``)."""
    pts = [apply(world[i], clouds[i].points) for i in run if clouds[i].points.shape[0]]
    if not pts:
        entry["reason"] = "no correlated points"
        return None
    p = np.vstack(pts)
    p = p[_on_level_segments(p, segments, tie.margin_m)]
    entry["points"] = int(p.shape[0])
    if p.shape[0] < tie.min_points:
        entry["reason"] = f"fewer than {tie.min_points} points on level segments"
        return None
    centre = p[:, :2].mean(axis=0)
    dz = p[:, 2] - known_profile(segments, p[:, 0])
    extent = np.ptp(p[:, :2], axis=0)
    if extent.min() < tie.min_extent_m:
        # Its level is still measured; its tilt is left as chained.
        coef = np.array([dz.mean(), 0.0, 0.0])
        rms = float(dz.std())
        entry["tilt"] = (f"not fitted: its points on level segments span {extent[0] * 1e3:.0f} mm along and "
                         f"{extent[1] * 1e3:.0f} mm across, under {tie.min_extent_m * 1e3:.0f} mm")
    else:
        coef, rms = _mean_plane(p[:, 0] - centre[0], p[:, 1] - centre[1], dz)
    entry.update(level_mm=float(coef[0]) * 1e3, plane_rms_mm=rms * 1e3)
    return coef, centre, float(np.mean(p[:, 2]))


def tie_to_known_profile(world: list[np.ndarray], clouds: list, link_methods: list[str], segments: list[dict],
                         tie: ProfileTie = ProfileTie(), source: str = "section",
                         frame_pair: int = 0) -> tuple[list[np.ndarray], list[dict]]:
    """Move each run of pairs after a dead-reckoned gap onto the known profile.

    Parameters
    ----------
    world : list of ndarray (4, 4)
        Road-from-camera transform of every pair.
    clouds : list of PairCloud
        The pairs' points in their camera frames.
    link_methods : list of str
        How each pair was registered to the one before it.
    segments : list of dict
        The section's segments (``x_start_m``, ``x_end_m``, optional ``rise_m``).
    tie : ProfileTie
    source : str
        Named in errors (the section).
    frame_pair : int
        The pair whose points levelled the road frame: its run and the runs
        before it stay.

    Returns
    -------
    world : list of ndarray
        Corrected transforms (the input is not modified).
    report : list of dict
        Per run from the frame's on: its pairs, the points used, its mean
        plane's ``level_mm`` above the known profile and residual
        ``plane_rms_mm``, and for the runs after the frame's the correction
        (``heave_mm``: the level less the frame run's, ``pitch_mrad`` and
        ``roll_mrad`` of its plane) and whether it was applied, or the reason
        it was not.
    """
    if len(link_methods) != len(world) - 1:
        raise ValueError(f"{len(link_methods)} link methods for {len(world)} pairs; expected {len(world) - 1}")
    runs = feature_runs(link_methods)
    world = [w.copy() for w in world]
    report = []
    if not tie.enabled:
        return world, report
    frame = next(k for k, run in enumerate(runs) if frame_pair in run)
    datum = 0.0
    for k, run in enumerate(runs[frame:], start=frame):
        entry = {"pairs": [clouds[i].pair_id for i in run], "points": 0, "applied": False}
        report.append(entry)
        fit = _run_plane(world, clouds, run, segments, tie, entry)
        if fit is None:
            continue
        coef, centre, pivot_z = fit
        if k == frame:
            # The frame's zero is this run's plane, wherever the layout puts it.
            datum = float(coef[0])
            entry["reason"] = "the road frame is levelled on it (the datum)"
            continue
        heave, pitch, roll = float(coef[0]) - datum, float(np.arctan(coef[1])), float(np.arctan(coef[2]))
        entry.update(heave_mm=heave * 1e3, pitch_mrad=pitch * 1e3, roll_mrad=roll * 1e3)
        if abs(heave) > tie.max_heave_m or max(abs(pitch), abs(roll)) > tie.max_tilt_rad:
            raise InputError(source, "segments",
                             f"pairs {entry['pairs'][0]}..{entry['pairs'][-1]} after a dead-reckoned gap lie "
                             f"{heave * 1e3:.1f} mm off the level the layout's rise_m gives, tilted "
                             f"{np.degrees(pitch):.2f} deg along and {np.degrees(roll):.2f} deg across; more than "
                             f"a dead-reckoned link explains (limits {tie.max_heave_m * 1e3:.0f} mm, "
                             f"{np.degrees(tie.max_tilt_rad):.1f} deg): check the segments' rise_m and that the "
                             "segments without one are level, or set stereo.registration.profile_tie.enabled false")
        pivot = np.array([centre[0], centre[1], pivot_z])
        corr = np.eye(4)
        corr[:3, :3] = _levelling(float(coef[1]), float(coef[2]))
        corr[:3, 3] = pivot - corr[:3, :3] @ pivot - np.array([0.0, 0.0, heave])
        # Everything chained after the gap moved with it, later gaps included.
        for i in range(run[0], len(world)):
            world[i] = corr @ world[i]
        entry["applied"] = True
    return world, report
