"""Tying the pairs after a dead-reckoned gap to the section's known profile.

Where successive pairs share no texture (the ramp plates), the link between
them is dead-reckoned from odometry with the rig's rotation held
(:func:`roadtex.stereo.reconstruct.register_pairs`). The rig's pitch and roll
change from pair to pair by a few tenths of a degree, which that link cannot
see, and every pair chained after it inherits the error: on the trailer block
the measured block sat 15 mm above the exit floor's level and the ramps, modelled
from the block's edges, leaned across by tens of mm/m.

The layout says more than the dead reckoning uses: the segments without a
stated rise are level at the height the rises before them add up to
(:func:`roadtex.stereo.reconstruct.known_profile`). So each run of
feature-registered pairs after a gap is moved rigidly, with everything chained
after it, to put the plane through its points on those segments onto the
known profile: a heave and a rotation about its centre undoing the plane's
pitch and roll. The plane is the least-squares mean plane of the points (the
reference plane of ISO 25178), so ``rise_m`` is read as the step between the
segments' mean planes; on a paving the joints' holes lift the points' mean by
a little (on the study's block the tied block's mean lies 0.2 mm off the
truth's over the road's width). The in-plane errors (along, across, yaw) stay; no height
figure can show them.

The first run of pairs defines the road frame and is never moved. A run with
too few points on level segments is left as chained. A correction larger than
a dead-reckoned link could plausibly cause is refused: the layout's profile
then contradicts the measurement (a wrong ``rise_m``, or a road that is not
level where the layout says it is), which the user must resolve.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from roadtex.errors import InputError
from roadtex.stereo.registration import apply

__all__ = ["ProfileTie", "feature_runs", "tie_to_known_profile"]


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
    max_heave_m, max_tilt_rad : float
        Largest correction accepted; beyond it the profile and the
        measurement disagree (InputError).
    """

    enabled: bool = True
    margin_m: float = 0.02
    min_points: int = 2000
    max_heave_m: float = 0.05
    max_tilt_rad: float = float(np.deg2rad(3.0))

    @classmethod
    def from_config(cls, cfg: dict | None) -> "ProfileTie":
        if not cfg:
            return cls()
        return cls(enabled=bool(cfg["enabled"]), margin_m=cfg["margin_mm"] * 1e-3, min_points=int(cfg["min_points"]),
                   max_heave_m=cfg["max_heave_mm"] * 1e-3,
                   max_tilt_rad=float(np.deg2rad(cfg["max_tilt_deg"])))


def feature_runs(link_methods: list[str]) -> list[list[int]]:
    """Pair indices grouped into runs joined by feature-registered links.

    ``link_methods[i]`` is how pair i+1 was registered to pair i
    (``features`` or ``odometry``).
    """
    runs = [[0]]
    for i, method in enumerate(link_methods):
        if method == "features":
            runs[-1].append(i + 1)
        else:
            runs.append([i + 1])
    return runs


def _level_points(points: np.ndarray, segments: list[dict], margin_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on segments the layout states level, and the known height under each."""
    keep = np.zeros(points.shape[0], dtype=bool)
    height = np.zeros(points.shape[0])
    level_at = 0.0
    for seg in segments:
        if seg.get("rise_m") is not None:
            level_at += float(seg["rise_m"])
            continue
        inside = (points[:, 0] >= seg["x_start_m"] + margin_m) & (points[:, 0] <= seg["x_end_m"] - margin_m)
        keep |= inside
        height[inside] = level_at
    return points[keep], height[keep]


def _mean_plane(x: np.ndarray, y: np.ndarray, dz: np.ndarray) -> tuple[np.ndarray, float]:
    """Least-squares ``dz = a + b x + c y`` (x, y centred) and its residual rms.

    Not trimmed: a paving's joints are part of its mean plane, and trimming
    them lifted the tied block by 2.5 mm against the truth's mean plane.
    """
    design = np.column_stack([np.ones_like(x), x, y])
    coef = np.linalg.lstsq(design, dz, rcond=None)[0]
    return coef, float(np.sqrt(np.mean((dz - design @ coef) ** 2)))


def _levelling(b: float, c: float) -> np.ndarray:
    """Rotation taking the normal of ``z = b x + c y`` onto +z (smallest rotation)."""
    n = np.array([-b, -c, 1.0]) / np.sqrt(1.0 + b * b + c * c)
    axis = np.cross(n, [0.0, 0.0, 1.0])
    s, cos = np.linalg.norm(axis), n[2]
    if s < 1e-15:
        return np.eye(3)
    k = axis / s
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * kx + (1 - cos) * kx @ kx


def tie_to_known_profile(world: list[np.ndarray], clouds: list, link_methods: list[str], segments: list[dict],
                         tie: ProfileTie = ProfileTie(), source: str = "section") -> tuple[list[np.ndarray], list[dict]]:
    """Move each run of pairs after a dead-reckoned gap onto the known profile.

    Parameters
    ----------
    world : list of ndarray (4, 4)
        Road-from-camera transform of every pair (levelled on the first run).
    clouds : list of PairCloud
        The pairs' points in their camera frames.
    link_methods : list of str
        How each pair was registered to the one before it.
    segments : list of dict
        The section's segments (``x_start_m``, ``x_end_m``, optional ``rise_m``).
    tie : ProfileTie
    source : str
        Named in errors (the section).

    Returns
    -------
    world : list of ndarray
        Corrected transforms (the input is not modified).
    report : list of dict
        Per run after a gap: its pairs, the points used, the correction
        (``heave_mm``: the run's level minus the known one, ``pitch_mrad`` and
        ``roll_mrad`` of its plane), the plane's residual and whether it was
        applied.
    """
    if len(link_methods) != len(world) - 1:
        raise ValueError("one link method per pair after the first is needed")
    world = [w.copy() for w in world]
    report = []
    if not tie.enabled:
        return world, report
    runs = feature_runs(link_methods)
    for run in runs[1:]:
        pts = [apply(world[i], clouds[i].points) for i in run if clouds[i].points.shape[0]]
        entry = {"pairs": [clouds[i].pair_id for i in run], "points": 0, "applied": False}
        report.append(entry)
        if not pts:
            entry["reason"] = "no correlated points"
            continue
        p, known = _level_points(np.vstack(pts), segments, tie.margin_m)
        entry["points"] = int(p.shape[0])
        if p.shape[0] < tie.min_points:
            entry["reason"] = f"fewer than {tie.min_points} points on level segments"
            continue
        centre = p[:, :2].mean(axis=0)
        coef, rms = _mean_plane(p[:, 0] - centre[0], p[:, 1] - centre[1], p[:, 2] - known)
        heave, pitch, roll = float(coef[0]), float(np.arctan(coef[1])), float(np.arctan(coef[2]))
        entry.update(heave_mm=heave * 1e3, pitch_mrad=pitch * 1e3, roll_mrad=roll * 1e3,
                     plane_rms_mm=rms * 1e3)
        if abs(heave) > tie.max_heave_m or max(abs(pitch), abs(roll)) > tie.max_tilt_rad:
            raise InputError(source, "segments",
                             f"pairs {entry['pairs'][0]}..{entry['pairs'][-1]} after a dead-reckoned gap lie "
                             f"{heave * 1e3:.1f} mm off the level the layout's rise_m gives, tilted "
                             f"{np.degrees(pitch):.2f} deg along and {np.degrees(roll):.2f} deg across; more than "
                             f"a dead-reckoned link explains (limits {tie.max_heave_m * 1e3:.0f} mm, "
                             f"{np.degrees(tie.max_tilt_rad):.1f} deg): check the segments' rise_m and that the "
                             "segments without one are level, or set stereo.registration.profile_tie.enabled false")
        pivot = np.array([centre[0], centre[1], float(np.mean(p[:, 2]))])
        corr = np.eye(4)
        corr[:3, :3] = _levelling(float(coef[1]), float(coef[2]))
        corr[:3, 3] = pivot - corr[:3, :3] @ pivot - np.array([0.0, 0.0, heave])
        # Everything chained after the gap moved with it, later gaps included.
        for i in range(run[0], len(world)):
            world[i] = corr @ world[i]
        entry["applied"] = True
    return world, report
