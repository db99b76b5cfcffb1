"""The road grid: a regular height map in road coordinates and its NPZ format.

A :class:`RoadGrid` holds heights ``z[ix, iy]`` in metres on a regular grid:
axis 0 runs along the track (``x``, OpenCRG's ``u``), axis 1 across it
(``y``, OpenCRG's ``v``, positive to the left). Node ``(ix, iy)`` sits at
``x = x0 + ix * dx`` and ``y = y0 + iy * dy``. NaN marks a hole (no data).

``modelled`` is a boolean mask of the same shape: True where the height was not
measured but completed by a documented model (for example a smooth ramp where a
stereo rig saw no texture). Downstream tables report the modelled fraction.

NPZ layout (``numpy.savez_compressed``): arrays ``z_m`` (float64, nx x ny),
``modelled`` (bool, nx x ny) and ``meta_json`` (a 0-d string array holding a
JSON object with at least ``x0_m``, ``y0_m``, ``dx_m``, ``dy_m``, ``section``,
``source`` and ``format_version``).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from roadtex.errors import InputError

FORMAT_VERSION = 1
_REQUIRED_META = ("x0_m", "y0_m", "dx_m", "dy_m")


@dataclasses.dataclass
class RoadGrid:
    """Regular road height grid (SI units).

    Parameters
    ----------
    z : ndarray, shape (nx, ny)
        Heights in metres, NaN for holes.
    dx, dy : float
        Grid steps along and across the track in metres.
    x0, y0 : float
        Position of node (0, 0) in metres.
    modelled : ndarray of bool, optional
        True where the height comes from a model, not a measurement.
    meta : dict, optional
        Provenance (section, source file, instrument, processing steps).
    """

    z: np.ndarray
    dx: float
    dy: float
    x0: float = 0.0
    y0: float = 0.0
    modelled: np.ndarray | None = None
    meta: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        self.z = np.asarray(self.z, dtype=np.float64)
        if self.z.ndim != 2 or min(self.z.shape) < 2:
            raise ValueError(f"z must be a 2-D array of at least 2 x 2 heights, got shape {self.z.shape}")
        if not (np.isfinite(self.dx) and np.isfinite(self.dy) and self.dx > 0 and self.dy > 0):
            raise ValueError(f"grid steps must be positive, got dx={self.dx}, dy={self.dy}")
        if self.modelled is None:
            self.modelled = np.zeros(self.z.shape, dtype=bool)
        self.modelled = np.asarray(self.modelled, dtype=bool)
        if self.modelled.shape != self.z.shape:
            raise ValueError(f"modelled mask shape {self.modelled.shape} differs from z shape {self.z.shape}")
        self.dx, self.dy, self.x0, self.y0 = float(self.dx), float(self.dy), float(self.x0), float(self.y0)

    @property
    def shape(self) -> tuple[int, int]:
        return self.z.shape

    @property
    def x(self) -> np.ndarray:
        """Along-track node positions in metres."""
        return self.x0 + self.dx * np.arange(self.z.shape[0])

    @property
    def y(self) -> np.ndarray:
        """Lateral node positions in metres."""
        return self.y0 + self.dy * np.arange(self.z.shape[1])

    @property
    def length(self) -> float:
        return self.dx * (self.z.shape[0] - 1)

    @property
    def width(self) -> float:
        return self.dy * (self.z.shape[1] - 1)

    @property
    def missing_fraction(self) -> float:
        return float(np.isnan(self.z).mean())

    @property
    def modelled_fraction(self) -> float:
        return float(self.modelled.mean())

    def with_z(self, z: np.ndarray, **meta) -> "RoadGrid":
        """Same grid geometry with other heights and extra metadata."""
        return RoadGrid(z, self.dx, self.dy, self.x0, self.y0, self.modelled.copy(), {**self.meta, **meta})


def save_npz(grid: RoadGrid, path: str | Path) -> None:
    """Write a grid in the roadtex NPZ layout (see module docstring)."""
    meta = {
        **grid.meta,
        "x0_m": grid.x0,
        "y0_m": grid.y0,
        "dx_m": grid.dx,
        "dy_m": grid.dy,
        "format_version": FORMAT_VERSION,
    }
    path = Path(path)
    # Write through an open handle so numpy does not append ".npz" to names without it.
    with open(path, "wb") as fh:
        np.savez_compressed(
            fh, z_m=grid.z, modelled=grid.modelled, meta_json=np.array(json.dumps(meta, sort_keys=True))
        )


def load_npz(path: str | Path) -> RoadGrid:
    """Read a roadtex NPZ grid, validating every field.

    Raises
    ------
    InputError
        Naming the file and the missing or malformed field.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError(path, "file", "does not exist")
    try:
        with np.load(path, allow_pickle=False) as data:
            missing = [k for k in ("z_m", "meta_json") if k not in data.files]
            if missing:
                raise InputError(path, missing[0], "array missing; expected a roadtex NPZ grid with z_m and meta_json")
            z = data["z_m"]
            modelled = data["modelled"] if "modelled" in data.files else None
            meta_raw = str(data["meta_json"])
    except InputError:
        raise
    except Exception as exc:  # zip or pickle errors: the file is damaged or not an NPZ
        raise InputError(path, "file", f"is not a readable NPZ archive ({exc})") from exc
    try:
        meta = json.loads(meta_raw)
    except json.JSONDecodeError as exc:
        raise InputError(path, "meta_json", f"is not valid JSON ({exc})") from exc
    for key in _REQUIRED_META:
        if key not in meta:
            raise InputError(path, f"meta_json.{key}", "missing")
        if not isinstance(meta[key], (int, float)) or not np.isfinite(meta[key]):
            raise InputError(path, f"meta_json.{key}", f"must be a finite number, got {meta[key]!r}")
    for key in ("dx_m", "dy_m"):
        if meta[key] <= 0:
            raise InputError(path, f"meta_json.{key}", f"must be positive, got {meta[key]}")
    if z.ndim != 2 or min(z.shape) < 2 or not np.issubdtype(z.dtype, np.floating):
        raise InputError(path, "z_m", f"must be a 2-D float array of at least 2 x 2, got {z.dtype} {z.shape}")
    if np.isnan(z).all():
        raise InputError(path, "z_m", "holds no valid height (all NaN)")
    if np.isinf(z).any():
        raise InputError(path, "z_m", "holds infinite heights")
    if modelled is not None and modelled.shape != z.shape:
        raise InputError(path, "modelled", f"shape {modelled.shape} differs from z_m shape {z.shape}")
    return RoadGrid(
        z, meta["dx_m"], meta["dy_m"], meta["x0_m"], meta["y0_m"], modelled,
        {k: v for k, v in meta.items() if k not in (*_REQUIRED_META, "format_version")},
    )
