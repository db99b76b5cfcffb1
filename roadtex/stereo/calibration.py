"""Stereo rig calibration from views of a planar target, and rectification.

Conventions (OpenCV's):

- a point ``X_left`` in the left camera frame is ``X_right = R @ X_left + T``
  in the right camera frame; ``T`` is in metres because the target's object
  points are;
- image points are pixels with the origin at the centre of the top-left pixel;
- ``image_size`` is ``(width, height)`` in pixels.

Targets are described by a small dict (see :func:`object_points`):

- ``{"type": "chessboard", "rows": 6, "cols": 9, "square_mm": 25.0}`` where
  ``rows`` and ``cols`` count *inner corners*; OpenCV is handed ``(cols, rows)``;
- ``{"type": "asymmetric_circles", "rows": 4, "cols": 11, "spacing_mm": 20.0}``
  where OpenCV is handed ``(rows, cols)``: ``rows`` circles on each grid row
  and ``cols`` grid rows (the usual "4 x 11" asymmetric board). ``spacing_mm``
  is the distance between neighbouring grid rows, i.e. *half* the centre
  distance of two circles on one grid row.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import cv2
import numpy as np

from roadtex.errors import InputError
from roadtex.stereo.images import load_pair, read_pairs_csv

MM_PER_M = 1000.0

#: Pattern types this module can detect.
PATTERN_TYPES = ("chessboard", "asymmetric_circles")

#: Chessboard detection: adaptive threshold and normalisation cope with the
#: uneven light of outdoor rigs (they are OpenCV's defaults, named here).
CHESSBOARD_FLAGS = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE

#: Largest half-size of the corner refinement window, px: cornerSubPix's
#: winSize is the *half* side, so 11 is the 23 x 23 window of OpenCV's samples.
SUBPIX_HALF_WINDOW_PX = 11
#: The refinement window must stay clear of the neighbouring corners, whose
#: edges pull the saddle point: cap the half-size at this fraction of the
#: smallest corner-to-corner distance in the image. On the OpenCV sample pairs
#: an uncapped 23 x 23 window drags corners of the distant boards (19-25 px
#: apart) by up to 5 px, which doubles the RMS error (0.41 -> 0.18 px with the
#: cap); 0.3 was the most conservative fraction that reached the low plateau.
SUBPIX_WINDOW_FRACTION = 0.3
#: Smallest useful refinement half-window, px.
SUBPIX_MIN_HALF_WINDOW_PX = 2
#: Corner refinement stops after this many iterations or a step below this, px.
SUBPIX_MAX_ITER = 50
SUBPIX_EPS_PX = 1e-3

#: Blob area limits for circle detection, as fractions of the image area.
#: OpenCV's default detector keeps blobs of 25-5000 px only, which loses the
#: circles of a close board on a megapixel sensor; scaling with the image keeps
#: the same range of board distances at any resolution.
BLOB_MIN_AREA_FRACTION = 1e-5
BLOB_MAX_AREA_FRACTION = 0.02
#: findCirclesGrid modes, tried in turn. The plain mode's graph search has
#: constants in pixels and lost a rendered board once its grid rows were
#: about 140 px apart (close-up on a large sensor); the clustering mode is
#: scale-free. Every valid numbering of an odd-row grid becomes the same one
#: after :func:`_right_handed`, so the fallback cannot change the point order.
CIRCLE_GRID_FLAGS = (cv2.CALIB_CB_ASYMMETRIC_GRID, cv2.CALIB_CB_ASYMMETRIC_GRID | cv2.CALIB_CB_CLUSTERING)
#: Blobs smaller than this many pixels have too few edge pixels for a centre.
BLOB_MIN_AREA_PX = 9.0

#: Optimiser stopping rule of calibrateCamera / stereoCalibrate.
CALIB_MAX_ITER = 100
CALIB_EPS = 1e-9

#: Default alpha of :func:`rectify`: 0 keeps only valid pixels, so no
#: correlation subset straddles the black border that alpha = 1 would add.
RECTIFY_ALPHA = 0.0

#: Distortion vector lengths OpenCV's pinhole model uses.
DIST_COEFF_LENGTHS = (4, 5, 8, 12, 14)
#: Tolerance on R^T R = I when reading a calibration file.
ROTATION_TOL = 1e-6
#: Relative tolerance between a file's baseline_m and |T_m|.
BASELINE_REL_TOL = 1e-6

#: Identifies calibration JSON files written by :meth:`StereoCalibration.to_json`.
JSON_FORMAT = "roadtex.stereo_calibration"
JSON_VERSION = 1


# --------------------------------------------------------------------------- patterns


@dataclass(frozen=True)
class _Board:
    kind: str
    rows: int
    cols: int
    pitch_m: float

    @property
    def cv_size(self) -> tuple[int, int]:
        """Pattern size handed to OpenCV: (points per grid row, grid rows)."""
        if self.kind == "chessboard":
            return (self.cols, self.rows)
        return (self.rows, self.cols)

    @property
    def n_points(self) -> int:
        return self.rows * self.cols


def _parse_pattern(pattern: Mapping[str, Any], source: str | Path = "pattern") -> _Board:
    if not isinstance(pattern, Mapping):
        raise InputError(source, "pattern", f"expected a mapping with type, rows, cols; got {type(pattern).__name__}")
    kind = pattern.get("type")
    if kind not in PATTERN_TYPES:
        raise InputError(source, "pattern.type", f"{kind!r} is not one of {', '.join(PATTERN_TYPES)}")
    pitch_key = "square_mm" if kind == "chessboard" else "spacing_mm"
    for key in ("rows", "cols"):
        value = pattern.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 2:
            raise InputError(source, f"pattern.{key}", f"expected an integer >= 2, got {value!r}")
    pitch = pattern.get(pitch_key)
    if (isinstance(pitch, bool) or not isinstance(pitch, (int, float, np.number))
            or not math.isfinite(pitch) or pitch <= 0):
        raise InputError(source, f"pattern.{pitch_key}", f"expected a positive length in mm, got {pitch!r}")
    rows, cols = int(pattern["rows"]), int(pattern["cols"])
    if kind == "chessboard" and rows == cols:
        # A square corner grid looks the same turned by 90 degrees, so the two
        # cameras could number the corners differently.
        raise InputError(source, "pattern.rows",
                         f"a chessboard needs rows != cols to fix its orientation, got {rows} x {cols}")
    if kind == "asymmetric_circles" and cols % 2 == 0:
        # With an even number of grid rows the circle set is symmetric under a
        # half turn, so the numbering is ambiguous.
        raise InputError(source, "pattern.cols",
                         f"an asymmetric circle grid needs an odd number of grid rows (cols), got {cols}")
    return _Board(kind, rows, cols, float(pitch) / MM_PER_M)


def object_points(pattern: Mapping[str, Any]) -> np.ndarray:
    """3-D target points in the order OpenCV detects them.

    Parameters
    ----------
    pattern : dict
        Target description (see the module docstring).

    Returns
    -------
    numpy.ndarray
        ``(N, 3)`` float32 points on the target plane ``Z = 0``, in metres.

    Notes
    -----
    Point ``k`` lies on grid row ``i`` at position ``j`` along it:

    - chessboard, ``s = square_mm / 1000``: ``i = k // cols``,
      ``j = k % cols``, point ``(j * s, i * s, 0)``;
    - asymmetric circles, ``s = spacing_mm / 1000``: ``i = k // rows``,
      ``j = k % rows``, point ``((2 * j + i % 2) * s, i * s, 0)``. So ``s`` is
      the distance between neighbouring grid rows and *half* the centre
      distance of two circles of one grid row; a wrong ``s`` scales every
      3-D point and the baseline with it.
    """
    board = _parse_pattern(pattern)
    per_row, n_rows = board.cv_size
    i, j = np.divmod(np.arange(board.n_points), per_row)
    if board.kind == "chessboard":
        x = j
    else:
        x = 2 * j + i % 2
    s = board.pitch_m
    pts = np.column_stack([x * s, i * s, np.zeros(board.n_points)])
    return pts.astype(np.float32)


def _blob_detector(shape: tuple[int, int], min_area_fraction: float, max_area_fraction: float):
    area = float(shape[0] * shape[1])
    params = cv2.SimpleBlobDetector_Params()
    params.filterByArea = True
    params.minArea = max(BLOB_MIN_AREA_PX, min_area_fraction * area)
    params.maxArea = max(params.minArea + 1.0, max_area_fraction * area)
    return cv2.SimpleBlobDetector_create(params)


def _right_handed(points: np.ndarray, per_row: int, n_rows: int) -> np.ndarray:
    """Number the grid so that it is right-handed in the image.

    Reversing the order of the grid rows gives another numbering that fits
    the object points equally well (the board seen from behind). Left and
    right images must agree, so both are brought to the numbering whose row
    direction turns clockwise (image y down) into the across-row direction,
    i.e. the board seen from its printed side. OpenCV 5.0 already returned
    that numbering for every view tried (all in-plane turns, mirror images,
    both circle-grid modes); this guards the stereo pairing against a
    detector or version that does not.
    """
    grid = points.reshape(n_rows, per_row, 2)
    along = grid[0, -1] - grid[0, 0]
    across = grid[-1, 0] - grid[0, 0]
    if along[0] * across[1] - along[1] * across[0] < 0:
        grid = grid[::-1]
    return np.ascontiguousarray(grid.reshape(-1, 2))


def detect_pattern(gray: np.ndarray, pattern: Mapping[str, Any], *,
                   subpix_half_window_px: int = SUBPIX_HALF_WINDOW_PX,
                   blob_min_area_fraction: float = BLOB_MIN_AREA_FRACTION,
                   blob_max_area_fraction: float = BLOB_MAX_AREA_FRACTION) -> np.ndarray | None:
    """Find the calibration target in a grey-level image.

    Parameters
    ----------
    gray : numpy.ndarray
        2-D ``uint8`` image.
    pattern : dict
        Target description (see the module docstring).
    subpix_half_window_px : int, optional
        Largest half-size of the chessboard corner refinement window, px
        (OpenCV's ``winSize``: the window is ``2 h + 1`` wide). In each image
        it is further capped at ``SUBPIX_WINDOW_FRACTION`` times the smallest
        distance between neighbouring corners.
    blob_min_area_fraction, blob_max_area_fraction : float, optional
        Circle area limits as fractions of the image area.

    Returns
    -------
    numpy.ndarray or None
        ``(N, 2)`` float32 image points in pixels, in the order of
        :func:`object_points`, or ``None`` if the whole target was not found.

    Notes
    -----
    Chessboard: ``findChessboardCorners`` with pattern size ``(cols, rows)``
    then ``cornerSubPix``. Circles: ``findCirclesGrid`` with pattern size
    ``(rows, cols)`` and ``CALIB_CB_ASYMMETRIC_GRID``, using a blob detector
    whose area limits scale with the image. Either way the numbering is made
    right-handed in the image so that both cameras of a pair agree.
    """
    board = _parse_pattern(pattern)
    gray = np.asarray(gray)
    if gray.ndim != 2 or gray.dtype != np.uint8:
        raise ValueError(f"detect_pattern needs a 2-D uint8 image, got shape {gray.shape} dtype {gray.dtype}")
    per_row, n_rows = board.cv_size
    if board.kind == "chessboard":
        found, corners = cv2.findChessboardCorners(gray, board.cv_size, flags=CHESSBOARD_FLAGS)
        if not found or corners is None or len(corners) != board.n_points:
            return None
        grid = corners.reshape(n_rows, per_row, 2)
        spacing = min(np.linalg.norm(np.diff(grid, axis=0), axis=2).min(),
                      np.linalg.norm(np.diff(grid, axis=1), axis=2).min())
        half = int(min(subpix_half_window_px, SUBPIX_WINDOW_FRACTION * spacing))
        half = max(half, SUBPIX_MIN_HALF_WINDOW_PX)
        criteria = (cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, SUBPIX_MAX_ITER, SUBPIX_EPS_PX)
        corners = cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), criteria)
        points = corners.reshape(-1, 2)
    else:
        detector = _blob_detector(gray.shape, blob_min_area_fraction, blob_max_area_fraction)
        for flags in CIRCLE_GRID_FLAGS:
            found, centres = cv2.findCirclesGrid(gray, board.cv_size, flags=flags, blobDetector=detector)
            if found and centres is not None and len(centres) == board.n_points:
                break
        else:
            return None
        points = centres.reshape(-1, 2)
    return _right_handed(points.astype(np.float32), per_row, n_rows)


def _same_orientation(left: np.ndarray, right: np.ndarray, per_row: int, n_rows: int) -> bool:
    # The cameras of a rig are nearly parallel, so the same labelling runs the
    # same way in both images; a half-turned labelling in one of them would
    # wreck R and T.
    gl, gr = left.reshape(n_rows, per_row, 2), right.reshape(n_rows, per_row, 2)
    along = np.dot(gl[0, -1] - gl[0, 0], gr[0, -1] - gr[0, 0])
    across = np.dot(gl[-1, 0] - gl[0, 0], gr[-1, 0] - gr[0, 0])
    return along > 0 and across > 0


# --------------------------------------------------------------------------- calibration


@dataclass
class StereoCalibration:
    """Intrinsics of both cameras and the pose of the right camera.

    Attributes
    ----------
    K1, K2 : numpy.ndarray
        3 x 3 camera matrices of the left and right cameras, px.
    D1, D2 : numpy.ndarray
        Distortion coefficients (OpenCV order k1, k2, p1, p2, k3, ...).
    R : numpy.ndarray
        3 x 3 rotation, ``X_right = R @ X_left + T``.
    T : numpy.ndarray
        Translation, shape (3,), m.
    E : numpy.ndarray
        Essential matrix, m (it scales with ``T``).
    F : numpy.ndarray
        Fundamental matrix (pixel coordinates, defined up to scale).
    image_size : tuple of int
        ``(width, height)``, px.
    rms_left_px, rms_right_px : float
        RMS reprojection error of each camera's own calibration, px.
    rms_stereo_px : float
        RMS reprojection error of the final stereo fit over both cameras, px.
    used_views : tuple of str
        Pair ids that entered the calibration.
    per_view_rms_left_px, per_view_rms_right_px : numpy.ndarray
        RMS reprojection error of each used view under the final model, px,
        aligned with ``used_views``.
    skipped_views : tuple of (str, str)
        ``(pair_id, reason)`` of the pairs left out.
    rms_stereo_fixed_px : float
        Stereo RMS with the intrinsics fixed, before the joint refinement, px.
    pattern : dict
        The target description used.
    """

    K1: np.ndarray
    D1: np.ndarray
    K2: np.ndarray
    D2: np.ndarray
    R: np.ndarray
    T: np.ndarray
    E: np.ndarray
    F: np.ndarray
    image_size: tuple[int, int]
    rms_left_px: float
    rms_right_px: float
    rms_stereo_px: float
    used_views: tuple[str, ...]
    per_view_rms_left_px: np.ndarray
    per_view_rms_right_px: np.ndarray
    skipped_views: tuple[tuple[str, str], ...] = ()
    rms_stereo_fixed_px: float = float("nan")
    pattern: dict = field(default_factory=dict)

    @property
    def baseline_m(self) -> float:
        """Distance between the two optical centres, m (``|T|``)."""
        return float(np.linalg.norm(self.T))

    def to_json(self, path: str | Path | None = None) -> str:
        """Serialise to JSON (units in key names); write it if ``path`` is given.

        Parameters
        ----------
        path : str or pathlib.Path, optional
            File to write.

        Returns
        -------
        str
            The JSON text.
        """
        doc = {
            "format": JSON_FORMAT,
            "version": JSON_VERSION,
            "convention": "X_right = R @ X_left + T_m; pixels from the centre of the top-left pixel",
            "image_size_px": [int(v) for v in self.image_size],
            "K1_px": np.asarray(self.K1, float).tolist(),
            "D1": np.asarray(self.D1, float).ravel().tolist(),
            "K2_px": np.asarray(self.K2, float).tolist(),
            "D2": np.asarray(self.D2, float).ravel().tolist(),
            "R": np.asarray(self.R, float).tolist(),
            "T_m": np.asarray(self.T, float).ravel().tolist(),
            "E_m": np.asarray(self.E, float).tolist(),
            "F": np.asarray(self.F, float).tolist(),
            "baseline_m": self.baseline_m,
            "rms_left_px": float(self.rms_left_px),
            "rms_right_px": float(self.rms_right_px),
            "rms_stereo_px": float(self.rms_stereo_px),
            "rms_stereo_fixed_px": float(self.rms_stereo_fixed_px),
            "views": [{"pair_id": pid, "rms_left_px": float(a), "rms_right_px": float(b)}
                      for pid, a, b in zip(self.used_views, self.per_view_rms_left_px, self.per_view_rms_right_px)],
            "skipped_views": [{"pair_id": pid, "reason": reason} for pid, reason in self.skipped_views],
            "pattern": dict(self.pattern),
        }
        text = json.dumps(doc, indent=2, allow_nan=True)
        if path is not None:
            Path(path).write_text(text + "\n")
        return text

    @classmethod
    def from_json(cls, path: str | Path) -> "StereoCalibration":
        """Read a calibration written by :meth:`to_json`, checking every field.

        Parameters
        ----------
        path : str or pathlib.Path
            JSON file.

        Returns
        -------
        StereoCalibration

        Raises
        ------
        roadtex.errors.InputError
            If the file is missing, is not JSON, or a field is missing, has
            the wrong shape, is not finite, or is inconsistent (``R`` not a
            rotation, ``baseline_m`` not ``|T_m|``).
        """
        path = Path(path)
        if not path.is_file():
            raise InputError(path, "file", "calibration file not found")
        try:
            doc = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise InputError(path, "file", f"not valid JSON: {exc}") from None
        if not isinstance(doc, dict):
            raise InputError(path, "file", "expected a JSON object")
        if doc.get("format") != JSON_FORMAT:
            raise InputError(path, "format", f"expected {JSON_FORMAT!r}, got {doc.get('format')!r}")
        if doc.get("version") != JSON_VERSION:
            raise InputError(path, "version", f"expected {JSON_VERSION}, got {doc.get('version')!r}")

        def array(key: str, shape: tuple[int, ...] | None = None, lengths: Sequence[int] | None = None) -> np.ndarray:
            if key not in doc:
                raise InputError(path, key, "missing")
            try:
                value = np.asarray(doc[key], dtype=float)
            except (TypeError, ValueError):
                raise InputError(path, key, "expected numbers") from None
            if shape is not None and value.shape != shape:
                raise InputError(path, key, f"expected shape {shape}, got {value.shape}")
            if lengths is not None and (value.ndim != 1 or value.size not in lengths):
                raise InputError(path, key, f"expected a list of {', '.join(map(str, lengths))} numbers, "
                                            f"got shape {value.shape}")
            if not np.all(np.isfinite(value)):
                raise InputError(path, key, "contains non-finite values")
            return value

        def number(key: str) -> float:
            if key not in doc:
                raise InputError(path, key, "missing")
            value = doc[key]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value < 0:
                raise InputError(path, key, f"expected a finite number >= 0, got {value!r}")
            return float(value)

        size = doc.get("image_size_px")
        if (not isinstance(size, list) or len(size) != 2
                or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in size)):
            raise InputError(path, "image_size_px", f"expected [width, height] as two positive integers, got {size!r}")
        K1, K2 = array("K1_px", (3, 3)), array("K2_px", (3, 3))
        for key, K in (("K1_px", K1), ("K2_px", K2)):
            if K[0, 0] <= 0 or K[1, 1] <= 0 or not np.allclose(K[2], [0.0, 0.0, 1.0]) or K[1, 0] != 0 or K[2, 0] != 0:
                raise InputError(path, key, "not a camera matrix [[fx, s, cx], [0, fy, cy], [0, 0, 1]] with fx, fy > 0")
        D1, D2 = array("D1", lengths=DIST_COEFF_LENGTHS), array("D2", lengths=DIST_COEFF_LENGTHS)
        R = array("R", (3, 3))
        if not np.allclose(R.T @ R, np.eye(3), atol=ROTATION_TOL) or np.linalg.det(R) <= 0:
            raise InputError(path, "R", "not a rotation matrix (R^T R != I or det R <= 0)")
        T = array("T_m", (3,))
        E, F = array("E_m", (3, 3)), array("F", (3, 3))
        baseline = number("baseline_m")
        if not math.isclose(baseline, float(np.linalg.norm(T)), rel_tol=BASELINE_REL_TOL):
            raise InputError(path, "baseline_m", f"{baseline} m does not equal |T_m| = {np.linalg.norm(T)} m")
        rms = {key: number(key) for key in ("rms_left_px", "rms_right_px", "rms_stereo_px")}
        fixed = doc.get("rms_stereo_fixed_px", float("nan"))
        views = doc.get("views")
        if not isinstance(views, list):
            raise InputError(path, "views", "expected a list of {pair_id, rms_left_px, rms_right_px}")
        used, left, right = [], [], []
        for n, view in enumerate(views):
            if not isinstance(view, dict) or not isinstance(view.get("pair_id"), str):
                raise InputError(path, f"views[{n}]", "expected an object with a string pair_id")
            try:
                a, b = float(view["rms_left_px"]), float(view["rms_right_px"])
            except (KeyError, TypeError, ValueError):
                raise InputError(path, f"views[{n}]", "expected numeric rms_left_px and rms_right_px") from None
            used.append(view["pair_id"])
            left.append(a)
            right.append(b)
        skipped_doc = doc.get("skipped_views", [])
        if not isinstance(skipped_doc, list) or not all(
                isinstance(s, dict) and isinstance(s.get("pair_id"), str) and isinstance(s.get("reason"), str)
                for s in skipped_doc):
            raise InputError(path, "skipped_views", "expected a list of {pair_id, reason} strings")
        pattern = doc.get("pattern", {})
        if not isinstance(pattern, dict):
            raise InputError(path, "pattern", "expected an object")
        return cls(K1=K1, D1=D1, K2=K2, D2=D2, R=R, T=T, E=E, F=F, image_size=(size[0], size[1]),
                   rms_left_px=rms["rms_left_px"], rms_right_px=rms["rms_right_px"],
                   rms_stereo_px=rms["rms_stereo_px"], used_views=tuple(used),
                   per_view_rms_left_px=np.asarray(left), per_view_rms_right_px=np.asarray(right),
                   skipped_views=tuple((s["pair_id"], s["reason"]) for s in skipped_doc),
                   rms_stereo_fixed_px=float(fixed) if isinstance(fixed, (int, float)) else float("nan"),
                   pattern=pattern)


def _view_rms(obj: np.ndarray, img: np.ndarray, rvec: np.ndarray, tvec: np.ndarray,
              K: np.ndarray, D: np.ndarray) -> float:
    proj, _ = cv2.projectPoints(obj, rvec, tvec, K, D)
    return float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - img.reshape(-1, 2)) ** 2, axis=1))))


def calibrate_stereo(pairs: Sequence[tuple[str, str | Path, str | Path]], pattern: Mapping[str, Any],
                     image_size: tuple[int, int] | None = None, min_views: int = 8, max_rms_px: float = 1.0, *,
                     mono_flags: int = 0, refine: bool = True, refine_flags: int = 0,
                     source: str | Path | None = None, pattern_source: str | Path = "pattern",
                     **detect_options) -> StereoCalibration:
    """Calibrate a stereo rig from image pairs of a planar target.

    Parameters
    ----------
    pairs : sequence of (pair_id, left, right)
        Usually the list returned by :func:`roadtex.stereo.images.read_pairs_csv`,
        whose ``csv_path`` is then named in errors.
    pattern : dict
        Target description (see the module docstring).
    image_size : (int, int), optional
        Expected ``(width, height)``, px; by default the first pair's size.
        Every image must have it.
    min_views : int, optional
        Fewest pairs with the target found in both images.
    max_rms_px : float, optional
        Largest accepted RMS reprojection error (each camera's own and the
        stereo fit), px. Above about 1 px a detection or scale error is
        more likely than lens trouble.
    mono_flags : int, optional
        ``calibrateCamera`` flags for each camera (e.g. ``CALIB_RATIONAL_MODEL``);
        they are passed to the stereo fits too, so the lens model stays the same.
    refine : bool, optional
        After the fixed-intrinsics stereo fit, refine intrinsics and pose
        jointly (``CALIB_USE_INTRINSIC_GUESS``).
    refine_flags : int, optional
        Extra flags for the refinement (e.g. ``CALIB_FIX_K3``).
    source : str or pathlib.Path, optional
        File to name in errors about the set of views; defaults to
        ``pairs.csv_path`` or the first left image's folder.
    pattern_source : str or pathlib.Path, optional
        File to name in errors about ``pattern`` (e.g. the campaign manifest).
    **detect_options
        Passed to :func:`detect_pattern`.

    Returns
    -------
    StereoCalibration

    Raises
    ------
    roadtex.errors.InputError
        If an image is missing, unreadable or of the wrong size; if fewer
        than ``min_views`` pairs show the target in both images (the
        message lists the skipped views); or if an RMS error exceeds
        ``max_rms_px`` (the message gives the figures and worst views).

    Notes
    -----
    Each camera is calibrated alone (``calibrateCamera``), then the pair
    with the intrinsics fixed (``stereoCalibrate`` with
    ``CALIB_FIX_INTRINSIC``, OpenCV's default), then, if ``refine``, all
    parameters together starting from that solution. Per-view errors are
    recomputed with ``projectPoints`` from the final model: the left pose of
    each view and ``R``, ``T`` for the right camera.
    """
    board = _parse_pattern(pattern, pattern_source)
    pairs = list(pairs) if not hasattr(pairs, "csv_path") else pairs
    if source is None:
        source = getattr(pairs, "csv_path", None)
    if source is None:
        source = Path(pairs[0][1]).parent if pairs else Path("pairs")
    if not pairs:
        raise InputError(source, "pairs", "no image pairs given")
    obj = object_points(pattern)
    per_row, n_rows = board.cv_size

    used: list[str] = []
    points_left: list[np.ndarray] = []
    points_right: list[np.ndarray] = []
    skipped: list[tuple[str, str]] = []
    size_source = None
    for pair_id, left, right in pairs:
        image_left, image_right = load_pair(left, right)
        size = (image_left.shape[1], image_left.shape[0])
        if image_size is None:
            image_size, size_source = size, left
        elif tuple(size) != tuple(image_size):
            origin = f"the size of {size_source}" if size_source is not None else "the image_size asked for"
            raise InputError(left, "image size",
                             f"{size[0]}x{size[1]} px differs from {image_size[0]}x{image_size[1]} px ({origin})")
        found_left = detect_pattern(image_left, pattern, **detect_options)
        found_right = detect_pattern(image_right, pattern, **detect_options)
        if found_left is None or found_right is None:
            side = ("left and right images" if found_left is None and found_right is None
                    else "left image" if found_left is None else "right image")
            missing = [str(p) for p, f in ((left, found_left), (right, found_right)) if f is None]
            skipped.append((str(pair_id), f"{board.kind} not found in {side} ({', '.join(missing)})"))
            continue
        if not _same_orientation(found_left, found_right, per_row, n_rows):
            skipped.append((str(pair_id), f"{board.kind} numbered in opposite directions in {left} and {right}"))
            continue
        used.append(str(pair_id))
        points_left.append(found_left)
        points_right.append(found_right)

    if len(used) < min_views:
        listing = "; ".join(f"{pid}: {reason}" for pid, reason in skipped) or "none"
        problem = (f"only {len(used)} of {len(pairs)} pairs show the whole {board.kind} "
                   f"({per_row} x {n_rows}) in both images, at least {min_views} needed; skipped views: {listing}")
        if not used:
            problem = f"pattern never found; {problem}"
        raise InputError(source, "views", problem)

    size = (int(image_size[0]), int(image_size[1]))
    objs = [obj] * len(used)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, CALIB_MAX_ITER, CALIB_EPS)
    rms_left, K1, D1, _, _ = cv2.calibrateCamera(objs, points_left, size, None, None,
                                                 flags=mono_flags, criteria=criteria)
    rms_right, K2, D2, _, _ = cv2.calibrateCamera(objs, points_right, size, None, None,
                                                  flags=mono_flags, criteria=criteria)
    # With R, T = None OpenCV estimates the initial pose itself.
    out = cv2.stereoCalibrateExtended(objs, points_left, points_right, K1, D1, K2, D2, size, None, None,
                                      flags=cv2.CALIB_FIX_INTRINSIC | mono_flags, criteria=criteria)
    rms_fixed = float(out[0])
    if refine:
        flags = cv2.CALIB_USE_INTRINSIC_GUESS | cv2.CALIB_USE_EXTRINSIC_GUESS | mono_flags | refine_flags
        out = cv2.stereoCalibrateExtended(objs, points_left, points_right, out[1], out[2], out[3], out[4], size,
                                          out[5], out[6], flags=flags, criteria=criteria)
    rms_stereo, K1, D1, K2, D2, R, T, E, F, rvecs, tvecs, _ = out

    view_left, view_right = [], []
    for o, pl, pr, rvec, tvec in zip(objs, points_left, points_right, rvecs, tvecs):
        view_left.append(_view_rms(o, pl, rvec, tvec, K1, D1))
        rvec_right = cv2.Rodrigues(R @ cv2.Rodrigues(rvec)[0])[0]
        tvec_right = R @ tvec.reshape(3, 1) + T.reshape(3, 1)
        view_right.append(_view_rms(o, pr, rvec_right, tvec_right, K2, D2))

    calib = StereoCalibration(
        K1=K1, D1=D1.ravel(), K2=K2, D2=D2.ravel(), R=R, T=T.ravel(), E=E, F=F, image_size=size,
        rms_left_px=float(rms_left), rms_right_px=float(rms_right), rms_stereo_px=float(rms_stereo),
        used_views=tuple(used), per_view_rms_left_px=np.asarray(view_left),
        per_view_rms_right_px=np.asarray(view_right),
        skipped_views=tuple(skipped), rms_stereo_fixed_px=rms_fixed, pattern=dict(pattern))

    figures = {"left camera": calib.rms_left_px, "right camera": calib.rms_right_px, "stereo": calib.rms_stereo_px}
    too_high = {name: value for name, value in figures.items() if not value <= max_rms_px}
    if too_high:
        worst = np.argsort(-np.maximum(calib.per_view_rms_left_px, calib.per_view_rms_right_px))[:3]
        worst_text = ", ".join(
            f"{used[k]} ({calib.per_view_rms_left_px[k]:.3f} / {calib.per_view_rms_right_px[k]:.3f} px)" for k in worst)
        figures_text = ", ".join(f"{name} {value:.3f} px" for name, value in too_high.items())
        raise InputError(source, "rms",
                         f"RMS reprojection error {figures_text} exceeds max_rms_px = {max_rms_px:g} px; "
                         f"worst views (left / right): {worst_text}; check the pattern size and spacing")
    return calib


# --------------------------------------------------------------------------- rectification


def rectify(calib: StereoCalibration, alpha: float = RECTIFY_ALPHA, *,
            zero_disparity: bool = True, new_image_size: tuple[int, int] | None = None) -> dict[str, Any]:
    """Rectifying transforms and remap tables of a calibrated rig.

    Parameters
    ----------
    calib : StereoCalibration
    alpha : float, optional
        ``stereoRectify`` free scaling: 0 keeps only pixels valid in both
        rectified images, 1 keeps every source pixel (black borders).
    zero_disparity : bool, optional
        Give both rectified images the same principal point
        (``CALIB_ZERO_DISPARITY``), so disparity is zero at infinity.
    new_image_size : (int, int), optional
        Rectified image ``(width, height)``, px; default the calibration's.

    Returns
    -------
    dict
        ``R1``, ``R2`` (3 x 3 rotations), ``P1``, ``P2`` (3 x 4 projections,
        px; ``P2[0, 3] = -f * baseline`` in px m), ``Q`` (4 x 4
        disparity-to-depth map giving metres), ``roi1``, ``roi2`` (valid
        ``x, y, w, h``), ``image_size`` and the float32 remap tables
        ``map1x``, ``map1y``, ``map2x``, ``map2y`` (for each rectified pixel,
        the source pixel to sample).

    Notes
    -----
    The tables are kept as float32 (``CV_32FC1``) rather than OpenCV's
    fixed-point ``CV_16SC2``, which rounds source positions to 1/32 px: that
    rounding would show up as a systematic error in sub-pixel correlation.
    """
    size = tuple(int(v) for v in calib.image_size)
    out_size = size if new_image_size is None else tuple(int(v) for v in new_image_size)
    flags = cv2.CALIB_ZERO_DISPARITY if zero_disparity else 0
    R1, R2, P1, P2, Q, roi1, roi2 = cv2.stereoRectify(
        calib.K1, calib.D1, calib.K2, calib.D2, size, calib.R, calib.T.reshape(3, 1),
        flags=flags, alpha=alpha, newImageSize=out_size)
    map1x, map1y = cv2.initUndistortRectifyMap(calib.K1, calib.D1, R1, P1, out_size, cv2.CV_32FC1)
    map2x, map2y = cv2.initUndistortRectifyMap(calib.K2, calib.D2, R2, P2, out_size, cv2.CV_32FC1)
    return {"R1": R1, "R2": R2, "P1": P1, "P2": P2, "Q": Q, "roi1": tuple(roi1), "roi2": tuple(roi2),
            "image_size": out_size, "source_image_size": size,
            "map1x": map1x, "map1y": map1y, "map2x": map2x, "map2y": map2y}


def rectify_pair(left: np.ndarray, right: np.ndarray, rect: Mapping[str, Any], *,
                 interpolation: int = cv2.INTER_CUBIC, dtype: type = np.float32) -> tuple[np.ndarray, np.ndarray]:
    """Resample a stereo pair onto the rectified image grids.

    Parameters
    ----------
    left, right : numpy.ndarray
        2-D images of the calibration's source size.
    rect : dict
        Output of :func:`rectify`.
    interpolation : int, optional
        OpenCV interpolation. Cubic by default: linear interpolation smooths
        by an amount that depends on the sub-pixel position of each sample,
        so on speckle it imprints a periodic contrast pattern that biases
        sub-pixel correlation; cubic is much closer to ideal.
    dtype : numpy dtype, optional
        Working and output type. float32 by default so the cubic kernel's
        overshoot is neither clipped nor rounded to grey levels; pixels
        without a source are NaN. With ``numpy.uint8`` they are 0.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        Rectified left and right images of size ``rect["image_size"]``.
    """
    width, height = rect["source_image_size"]
    out = []
    for image, mx, my in ((left, rect["map1x"], rect["map1y"]), (right, rect["map2x"], rect["map2y"])):
        image = np.asarray(image)
        if image.ndim != 2 or image.shape != (height, width):
            raise ValueError(f"rectify_pair needs 2-D images of {width}x{height} px, got shape {image.shape}")
        floating = np.issubdtype(np.dtype(dtype), np.floating)
        border = float("nan") if floating else 0
        out.append(cv2.remap(image.astype(dtype, copy=False), mx, my, interpolation,
                             borderMode=cv2.BORDER_CONSTANT, borderValue=border))
    return out[0], out[1]


def calibrate_campaign(campaign, pairs_csv: str | Path, cfg: Mapping[str, Any]) -> StereoCalibration:
    """Calibrate the rig from a campaign's stereo_rig calibration measurement.

    Parameters
    ----------
    campaign : roadtex.campaign.manifest.Campaign
    pairs_csv : path-like
        The measurement's file (the pairs CSV); its manifest entry supplies the pattern.
    cfg : mapping
        The config's ``stereo.calibration`` block (``min_views``, ``max_rms_px``).
    """
    target = Path(pairs_csv).resolve()
    found = [m for m in campaign.measurements
             if m.instrument == "stereo_rig" and m.role == "calibration" and m.path.resolve() == target]
    if not found:
        raise InputError(campaign.manifest_path, "measurements",
                         f"no stereo_rig calibration measurement names {pairs_csv}")
    m = found[0]
    return calibrate_stereo(read_pairs_csv(m.path), m.metadata["pattern"], min_views=cfg["min_views"],
                            max_rms_px=cfg["max_rms_px"], source=m.path,
                            pattern_source=f"{campaign.manifest_path} ({m.id}.metadata.pattern)")
