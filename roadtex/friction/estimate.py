"""Friction estimated along a scanned drag line, and the experimental trend line it is compared with.

The thesis (section 3.1.4) estimates the friction coefficient "at 1 mm
increments ... over the length of the surface": the tread block is moved
along the scanned strip in 1 mm steps, and at every step the texture under
the block gives one estimate. Here that is

1. :func:`~roadtex.friction.scan.windows_along` cuts the footprint
   (``block_length_m`` along the drag direction x by ``block_width_m``) out
   of the scan every ``drag_step_m``;
2. :func:`~roadtex.friction.scan.top_psd` gives the isotropic PSD of the
   window's top topography (heights below ``mean + cut * rms`` replaced by the
   plane, area-fraction corrected);
3. the estimators run on that PSD with the rubber at its temperature (WLF
   shift of the master curve through :func:`~roadtex.friction.rubber.shifted`):

   * ``klueppel``: :func:`~roadtex.friction.hysteresis.hysteresis_friction`,
     band ``omega_min = 2 pi v / block_length`` to
     ``omega_max = 2 pi v / (lambda_min_steps * dx)``, ``<z_p>`` from the
     Greenwood-Williamson load balance on the window's summits;
   * ``persson``: :func:`~roadtex.friction.persson.persson_friction` over the
     whole band of the window's PSD, ``q0`` its fundamental (about
     ``2 pi / block_length``, the thesis's ``2 pi / L``) and ``q1`` its last
     node (just under ``pi / dx``): the short-wavelength cut-off follows the
     scan step, which is what the resolution study (Tables 7 and 9) probes.

Both are hysteresis-only models: no adhesion, so a texture-free window gives
``mu = 0``.

Positions
---------
``x_m`` is the window centre on the drag line in the scan's (section) frame,
the same frame as the CNC position ``x_m`` of the force-table logs, which is
the block's centre: estimates and experiments are compared at the same
positions (:func:`experimental_trend` bins the logs on a position grid).

Timing
------
The work is split in two: :func:`window_spectra` (everything of a window that
does not depend on speed, load, temperature or rubber: the top PSD, the
profile PSD on the Klueppel nodes, the GW summit statistics) and
:func:`estimate_from_spectra` (the estimators at one condition). On the
study's concrete scan (2084 x 334 points at 0.12 mm, 219 windows of 32 mm x
20 mm) the spectra took 1.5 s and one estimate with both estimators 0.14 s,
best of three on a quiet 2-CPU machine (``bench/friction_bench.py``,
docs/performance.md); the whole estimate took 5.5 s before the split.
Per-call constants are computed once, not per window: the WLF-shifted
modulus on each frequency grid (:class:`_MemoModulus`) and the plane fit's
pseudo-inverse (:class:`_PlaneRemover`).
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from roadtex.errors import InputError
from roadtex.friction import force_table
from roadtex.friction.greenwood import SummitStatistics
from roadtex.friction.hysteresis import (
    TREAD_BLOCK_LENGTH_M,
    HysteresisParams,
    hysteresis_friction,
    klueppel_wavenumbers,
    profile_psd_from_isotropic,
)
from roadtex.friction.persson import PerssonParams, persson_friction
from roadtex.friction.rubber import (
    THESIS_E_E_PA,
    THESIS_E_M_PA,
    THESIS_TG_C,
    Prony,
    Zener,
    shifted,
)
from roadtex.friction.scan import (
    AREA_CORRECTIONS,
    DEFAULT_AREA_CORRECTION,
    DEFAULT_CUT_FRACTION_OF_RMS,
    DEFAULT_MAX_GAP_POINTS,
    DRAG_STEP_M,
    MicroScan,
    fill_holes,
    level,
    top_psd,
    top_topography,
    windows_along,
)
from roadtex.params import from_mapping
from roadtex.surface import psd as surface_psd

__all__ = [
    "DEFAULT_PRONY_PARAMS",
    "DEFAULT_RUBBER_REFERENCE_C",
    "ESTIMATE_COLUMNS",
    "ESTIMATORS",
    "NAN_REASONS",
    "RUBBER_MODELS",
    "SPECTRA_FIELDS",
    "SPECTRA_FORMAT",
    "SPEED_LABEL_TOLERANCE",
    "TREAD_BLOCK_WIDTH_M",
    "EstimateParams",
    "WindowSpectra",
    "estimate_along_scan",
    "estimate_from_spectra",
    "experimental_trend",
    "nominal_pressure_Pa",
    "window_spectra",
]

#: Estimators :func:`estimate_along_scan` can run.
ESTIMATORS = ("klueppel", "persson")
#: Rubber models :meth:`EstimateParams.build_rubber` can build.
RUBBER_MODELS = ("zener", "prony")
#: Columns of the frame :func:`estimate_along_scan` returns, in order.
ESTIMATE_COLUMNS = ("x_m", "mu_klueppel", "mu_persson", "z_p_m", "rms_top_m", "window_valid_fraction")
#: Why a window's estimate is NaN (counted in ``attrs["nan_reasons"]``).
NAN_REASONS = ("too_few_valid_points", "psd_failed", "klueppel_failed", "persson_failed")

#: Width of the tread block across the drag direction: the bench's block
#: (``micro.tread_block.width_mm`` of the project configuration); the thesis gives
#: only the 32 mm contact length.
TREAD_BLOCK_WIDTH_M = 20e-3
#: Temperature of the rubber's master curve: the hysteresis test that gives the
#: rubber's damping ran at the bench's ambient (``micro.ambient_C``).
DEFAULT_RUBBER_REFERENCE_C = 20.0
#: Shortest excited wavelength of the Klueppel band in scan steps: two steps, the
#: Nyquist wavelength (the thesis names the 0.12 mm laser dot, which the 0.12 mm
#: grid cannot resolve as a wavelength).
DEFAULT_LAMBDA_MIN_STEPS = 2.0
#: A window whose levelled heights have an rms below this holds no texture the
#: rubber can feel: four orders of magnitude below the laser's 10 um height
#: resolution, and far above the rounding left by levelling a plane (1e-19 m).
DEFAULT_FLAT_RMS_M = 1e-9
#: Fewest valid points a window needs: the hole budget of
#: :func:`roadtex.surface.psd.area_psd_radial` (beyond it, filling holes with the
#: plane distorts the spectrum).
DEFAULT_MIN_VALID_FRACTION = 1.0 - surface_psd.DEFAULT_MAX_MISSING_FRACTION
#: Default compound: a broad Prony series (tan delta near 1 over six decades, the
#: shape of tread compounds; a single Zener element is far too sharp, see
#: :mod:`roadtex.friction.rubber`) between the thesis's rubbery and glassy moduli.
#: ``tau_max / tau_min = (E_glassy / E_rubbery)^2`` gives tan delta near 1; two
#: branches per decade keep the ripple small. The placement of the relaxation times
#: is a stand-in: set ``rubber_params`` from the hysteresis-loop fit.
DEFAULT_PRONY_PARAMS = {"E_glassy_Pa": THESIS_E_M_PA, "E_rubbery_Pa": THESIS_E_E_PA,
                        "tau_min_s": 1e-9, "tau_max_s": 1e-3, "n": 13}

#: A log's cruise speed may differ from its stated speed by this fraction: the CNC
#: holds its feed within 2 % (:data:`roadtex.friction.force_table.SPEED_TOLERANCE`),
#: while the closest speeds of the study (11 and 12 m/min) differ by 9 %, so a larger
#: mismatch means a mislabelled log.
SPEED_LABEL_TOLERANCE = 0.05

# Cached modulus evaluations per call: the Klueppel band, its GW frequency and the
# Persson (q, phi) grid, i.e. a handful of distinct frequency arrays.
_MODULUS_CACHE_SIZE = 16


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


# ---------------------------------------------------------------------------
# parameters
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class EstimateParams:
    """Parameters of the friction estimate along a scan.

    Lengths are in m (any consistent length unit works: the estimate is
    dimensionless, see the tests).

    Attributes
    ----------
    drag_step_m : float
        Advance of the block between estimates; the thesis's 1 mm.
    block_length_m, block_width_m : float
        Footprint of the tread block (window size) along and across the drag
        line; length 32 mm (thesis), width :data:`TREAD_BLOCK_WIDTH_M`. The
        length is also the Klueppel band's largest wavelength ``xi``.
    y_centre_m : float or None
        Lateral position of the drag line; None: the scan's centre line.
    cut_fraction_of_rms : float or None
        Top-topography cutting plane in rms above the mean (0.5, Sun et al.
        2025); None: the PSD of the whole levelled window.
    area_correction : {"divide", "none"}
        Area-fraction correction of the top PSD (see
        :func:`~roadtex.friction.scan.top_psd`).
    psd_bins : int or None
        Number of log-spaced radial PSD bins; None: the default density of
        :func:`~roadtex.surface.psd.area_psd_radial`.
    psd_window : str or None
        Taper of the window's FFT ("hann").
    fill_max_gap_points : int or None
        Dropout runs up to this length are bridged over the whole scan before
        windowing (:func:`~roadtex.friction.scan.fill_holes`); None: no filling.
    min_valid_fraction : float
        A window with a smaller fraction of valid points gives NaN.
    flat_rms_m : float
        A window whose levelled heights have a smaller rms is flat: ``mu = 0``.
    estimators : tuple of str
        Subset of :data:`ESTIMATORS`; the others' columns are NaN.
    tg_C : float
        Glass transition of the model rubber (thesis 30 C; WLF does not hold
        below it and :func:`~roadtex.friction.rubber.shifted` warns).
    reference_temperature_C : float
        Temperature of the rubber's master curve.
    rubber_model : {"zener", "prony"}
    rubber_params : dict
        ``from_config`` mapping of :class:`~roadtex.friction.rubber.Zener` or
        :class:`~roadtex.friction.rubber.Prony`; empty: for "prony"
        :data:`DEFAULT_PRONY_PARAMS` (for "zener" ``tau_s`` is required).
    poisson_ratio : float
        Rubber Poisson ratio (0.5, incompressible).
    lambda_min_steps : float
        Shortest Klueppel wavelength in scan steps (2, Nyquist).
    n_omega, n_projection : int
        Klueppel numerics (:class:`~roadtex.friction.hysteresis.HysteresisParams`).
    persson_gamma : float
        ``S = gamma + (1 - gamma) P^2``; 1 is Persson's 2001 form.
    n_q, n_phi : int
        Persson numerics (:class:`~roadtex.friction.persson.PerssonParams`).
    """

    drag_step_m: float = DRAG_STEP_M
    block_length_m: float = TREAD_BLOCK_LENGTH_M
    block_width_m: float = TREAD_BLOCK_WIDTH_M
    y_centre_m: float | None = None
    cut_fraction_of_rms: float | None = DEFAULT_CUT_FRACTION_OF_RMS
    area_correction: str = DEFAULT_AREA_CORRECTION
    psd_bins: int | None = None
    psd_window: str | None = "hann"
    fill_max_gap_points: int | None = DEFAULT_MAX_GAP_POINTS
    min_valid_fraction: float = DEFAULT_MIN_VALID_FRACTION
    flat_rms_m: float = DEFAULT_FLAT_RMS_M
    estimators: tuple = ESTIMATORS
    tg_C: float = THESIS_TG_C
    reference_temperature_C: float = DEFAULT_RUBBER_REFERENCE_C
    rubber_model: str = "prony"
    rubber_params: dict = dataclasses.field(default_factory=dict)
    poisson_ratio: float = 0.5
    lambda_min_steps: float = DEFAULT_LAMBDA_MIN_STEPS
    n_omega: int = HysteresisParams.n_omega
    n_projection: int = HysteresisParams.n_projection
    persson_gamma: float = PerssonParams.gamma
    n_q: int = PerssonParams.n_q
    n_phi: int = PerssonParams.n_phi

    def __post_init__(self):
        for name in ("drag_step_m", "block_length_m", "block_width_m", "flat_rms_m", "lambda_min_steps"):
            v = getattr(self, name)
            if not (_is_number(v) and v > 0):
                raise ValueError(f"estimate parameter {name} must be a positive number, got {v!r}")
        for name in ("y_centre_m", "cut_fraction_of_rms"):
            v = getattr(self, name)
            if v is not None and not _is_number(v):
                raise ValueError(f"estimate parameter {name} must be a finite number or None, got {v!r}")
        if self.area_correction not in AREA_CORRECTIONS:
            raise ValueError(f"estimate parameter area_correction must be one of {AREA_CORRECTIONS}, "
                             f"got {self.area_correction!r}")
        for name in ("psd_bins", "fill_max_gap_points"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"estimate parameter {name} must be a positive integer or None, got {v!r}")
        if not (_is_number(self.min_valid_fraction) and 0 < self.min_valid_fraction <= 1):
            raise ValueError(f"estimate parameter min_valid_fraction must lie in (0, 1], got "
                             f"{self.min_valid_fraction!r}")
        estimators = (self.estimators,) if isinstance(self.estimators, str) else tuple(self.estimators)
        unknown = [e for e in estimators if e not in ESTIMATORS]
        if unknown or not estimators:
            raise ValueError(f"estimate parameter estimators must be a non-empty subset of {ESTIMATORS}, "
                             f"got {self.estimators!r}")
        object.__setattr__(self, "estimators", estimators)
        for name in ("tg_C", "reference_temperature_C"):
            if not _is_number(getattr(self, name)):
                raise ValueError(f"estimate parameter {name} must be a finite number, got {getattr(self, name)!r}")
        if self.rubber_model not in RUBBER_MODELS:
            raise ValueError(f"estimate parameter rubber_model must be one of {RUBBER_MODELS}, "
                             f"got {self.rubber_model!r}")
        if not isinstance(self.rubber_params, Mapping):
            raise TypeError(f"estimate parameter rubber_params must be a mapping, got "
                             f"{type(self.rubber_params).__name__}")
        # A private copy: the caller's mapping must not change a frozen parameter set.
        object.__setattr__(self, "rubber_params", dict(self.rubber_params))
        if not (_is_number(self.poisson_ratio) and 0 <= self.poisson_ratio < 1):
            raise ValueError(f"estimate parameter poisson_ratio must lie in [0, 1), got {self.poisson_ratio!r}")
        # The sub-models validate their own numerics; build them once here so a bad
        # value fails at configuration time, not after the first window.
        self.persson_params()

    @classmethod
    def from_config(cls, config: Mapping) -> EstimateParams:
        """Parameters from a mapping; missing keys keep the defaults, unknown keys raise.

        ``estimators`` may be a list; ``rubber_params`` a nested mapping.
        """
        config = dict(config) if isinstance(config, Mapping) else config
        if isinstance(config, dict) and isinstance(config.get("estimators"), list):
            config["estimators"] = tuple(config["estimators"])
        return from_mapping(cls, config, "friction estimate")

    def build_rubber(self):
        """The model rubber at :attr:`reference_temperature_C` (Zener or Prony)."""
        if self.rubber_model == "zener":
            return Zener.from_config(dict(self.rubber_params))
        return Prony.from_config(dict(self.rubber_params) or dict(DEFAULT_PRONY_PARAMS))

    def hysteresis_params(self, scan_step_m: float) -> HysteresisParams:
        """Klueppel band and numerics for a scan with step ``scan_step_m``."""
        return HysteresisParams(xi_m=self.block_length_m, lambda_min_m=self.lambda_min_steps * scan_step_m,
                                poisson_ratio=self.poisson_ratio, n_omega=self.n_omega,
                                n_projection=self.n_projection)

    def persson_params(self) -> PerssonParams:
        """Persson options; the band is the window PSD's own (``q0``, ``q1`` None)."""
        return PerssonParams(poisson_ratio=self.poisson_ratio, gamma=self.persson_gamma, n_q=self.n_q,
                             n_phi=self.n_phi)


# ---------------------------------------------------------------------------
# helpers
# ---------------------------------------------------------------------------


def nominal_pressure_Pa(fz_N, contact_area_m2):
    """Nominal contact pressure ``sigma0 = F_z / A`` in Pa.

    Parameters
    ----------
    fz_N : float or array_like
        Normal force on the block, N (> 0).
    contact_area_m2 : float or array_like
        Nominal contact area, m^2 (> 0): the imprint area at the block's
        vertical displacement (thesis Figure 31), not the block's face.

    Returns
    -------
    float or ndarray
    """
    fz = np.asarray(fz_N, dtype=np.float64)
    area = np.asarray(contact_area_m2, dtype=np.float64)
    if not np.all(np.isfinite(fz) & (fz > 0)):
        raise ValueError(f"fz_N must be positive and finite, got {fz_N!r}")
    if not np.all(np.isfinite(area) & (area > 0)):
        raise ValueError(f"contact_area_m2 must be positive and finite, got {contact_area_m2!r}")
    out = fz / area
    return float(out) if out.ndim == 0 else out


class _MemoModulus:
    """``modulus(omega)`` of a rubber, remembered for the last few frequency arrays.

    Every window of a scan has the same shape, hence the same PSD nodes, the
    same Persson ``q`` grid and the same Klueppel band: the modulus arrays are
    per-call constants and are computed once instead of once per window.
    """

    def __init__(self, rubber):
        self.rubber = rubber
        self._cache: dict = {}
        self.hits = 0
        self.misses = 0

    def modulus(self, omega_rad_s):
        w = np.ascontiguousarray(omega_rad_s, dtype=np.float64)
        key = (w.shape, w.tobytes())
        hit = self._cache.get(key)
        if hit is not None:
            self.hits += 1
            return hit
        self.misses += 1
        value = np.asarray(self.rubber.modulus(w), dtype=complex)
        value.setflags(write=False)
        if len(self._cache) >= _MODULUS_CACHE_SIZE:
            self._cache.pop(next(iter(self._cache)))
        self._cache[key] = value
        return value


def _rubber_at(rubber, temperature_C, params: EstimateParams):
    """The rubber at ``temperature_C`` (None: the master curve as is) and the shift's record."""
    if temperature_C is None:
        return rubber, {"log10_aT": 0.0, "aT": 1.0, "shifted": False}
    if not _is_number(temperature_C):
        raise ValueError(f"temperature_C must be a finite number or None, got {temperature_C!r}")
    material, info = shifted(rubber, float(temperature_C), params.reference_temperature_C, Tg_C=params.tg_C)
    return material, {**info, "shifted": True}


class _PlaneRemover:
    """Least-squares plane removal with the normal equations solved once per window shape.

    Gives the residual of :func:`~roadtex.friction.scan.level`; for a window
    without holes the pseudo-inverse of the plane's design matrix is a
    per-call constant (every window has the same shape and steps), so each
    window costs two matrix-vector products instead of a least-squares solve.
    Windows with holes fall back to :func:`~roadtex.friction.scan.level`.
    """

    def __init__(self):
        self._cache: dict = {}

    def residual(self, window: MicroScan) -> np.ndarray:
        z = np.asarray(window.z_m, dtype=np.float64)
        if not np.isfinite(z).all():
            return level(window)[0].z_m
        key = (z.shape, window.dx_m, window.dy_m)
        if key not in self._cache:
            nx, ny = z.shape
            # Centred coordinates, as in level(), keep the system well conditioned.
            xc = (np.arange(nx) - 0.5 * (nx - 1)) * window.dx_m
            yc = (np.arange(ny) - 0.5 * (ny - 1)) * window.dy_m
            X, Y = np.meshgrid(xc, yc, indexing="ij")
            design = np.column_stack([np.ones(z.size), X.ravel(), Y.ravel()])
            self._cache[key] = (design, np.linalg.pinv(design))
        design, pinv = self._cache[key]
        flat = z.ravel()
        return (flat - design @ (pinv @ flat)).reshape(z.shape)


# ---------------------------------------------------------------------------
# window spectra: everything of a window that does not depend on speed or load
# ---------------------------------------------------------------------------

#: Status of a window in :class:`WindowSpectra`.
WINDOW_OK, WINDOW_FLAT, WINDOW_TOO_FEW_POINTS, WINDOW_PSD_FAILED = 0, 1, 2, 3
_STATUS_REASON = {WINDOW_TOO_FEW_POINTS: "too_few_valid_points", WINDOW_PSD_FAILED: "psd_failed"}
#: :class:`EstimateParams` fields that shape the window spectra; an estimate from
#: stored spectra must use the same values.
SPECTRA_FIELDS = ("drag_step_m", "block_length_m", "block_width_m", "y_centre_m", "cut_fraction_of_rms",
                  "area_correction", "psd_bins", "psd_window", "fill_max_gap_points", "min_valid_fraction",
                  "flat_rms_m", "lambda_min_steps", "n_omega", "n_projection")
#: Name of the file format of :meth:`WindowSpectra.save`.
SPECTRA_FORMAT = "roadtex_window_spectra_npz"
SPECTRA_FORMAT_VERSION = 1
_SUMMIT_FIELDS = ("summit_density_per_m2", "summit_radius_m", "summit_height_rms_m")


@dataclasses.dataclass(frozen=True)
class WindowSpectra:
    """Top-topography spectra of every block position along a scan.

    Speed, load, temperature and rubber do not enter: a surface and
    resolution is processed once, then estimated at every displacement and
    speed (:func:`estimate_from_spectra`).

    Attributes
    ----------
    x_m : ndarray, shape (n,)
        Window centres along the drag line, m.
    status : ndarray of int, shape (n,)
        ``WINDOW_OK``, ``WINDOW_FLAT`` (no texture, ``mu = 0``),
        ``WINDOW_TOO_FEW_POINTS`` or ``WINDOW_PSD_FAILED``.
    valid_fraction, rms_top_m : ndarray, shape (n,)
        Valid points of the window; rms of its top topography, m (NaN when
        not computed).
    q_radpm : ndarray, shape (m,)
        Radial PSD nodes shared by all windows (same shape and step), rad/m.
    C_m4 : ndarray, shape (n, m)
        Isotropic top PSD per window, m^4; 0 where a ring is empty, NaN rows
        for windows that are not ``WINDOW_OK``.
    qx_radpm : ndarray, shape (k,)
        :func:`~roadtex.friction.hysteresis.klueppel_wavenumbers` of the band.
    C1_m3 : ndarray, shape (n, k)
        Profile PSD along the drag direction at ``qx_radpm`` per window, m^3.
    summits : ndarray, shape (n, 3)
        Greenwood-Williamson summit density (m^-2), radius (m) and height rms
        (m) of the window (McCool, from the PSD); NaN where the spectrum is too
        narrow for GW.
    dx_m, dy_m : float
        Scan steps, m.
    params : dict
        The :data:`SPECTRA_FIELDS` of the :class:`EstimateParams` used.
    """

    x_m: np.ndarray
    status: np.ndarray
    valid_fraction: np.ndarray
    rms_top_m: np.ndarray
    q_radpm: np.ndarray
    C_m4: np.ndarray
    qx_radpm: np.ndarray
    C1_m3: np.ndarray
    summits: np.ndarray
    dx_m: float
    dy_m: float
    params: dict

    def __len__(self) -> int:
        return int(self.x_m.size)

    def save(self, path) -> None:
        """Write the spectra as an NPZ file (format :data:`SPECTRA_FORMAT`; see docs/formats.md)."""
        meta = {"format": SPECTRA_FORMAT, "version": SPECTRA_FORMAT_VERSION, "dx_m": self.dx_m, "dy_m": self.dy_m,
                "params": self.params}
        with open(path, "wb") as fh:
            np.savez(fh, x_m=self.x_m, status=self.status, valid_fraction=self.valid_fraction,
                     rms_top_m=self.rms_top_m, q_radpm=self.q_radpm, C_m4=self.C_m4, qx_radpm=self.qx_radpm,
                     C1_m3=self.C1_m3, summits=self.summits, meta=np.array(json.dumps(meta, sort_keys=True)))

    @classmethod
    def load(cls, path) -> WindowSpectra:
        """Read :meth:`save`'s file; :class:`~roadtex.errors.InputError` naming the field when malformed."""
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {k: data[k] for k in data.files}
        except (OSError, ValueError) as err:
            raise InputError(path, "file", f"not a readable NPZ file ({err})") from err
        fields = ("x_m", "status", "valid_fraction", "rms_top_m", "q_radpm", "C_m4", "qx_radpm", "C1_m3",
                  "summits", "meta")
        missing = [f for f in fields if f not in arrays]
        if missing:
            raise InputError(path, missing[0], f"missing array (a {SPECTRA_FORMAT} file holds {list(fields)})")
        try:
            meta = json.loads(str(arrays.pop("meta")))
        except json.JSONDecodeError as err:
            raise InputError(path, "meta", f"not JSON ({err})") from err
        if not isinstance(meta, dict):
            raise InputError(path, "meta", f"must be a JSON object, got {type(meta).__name__}")
        if meta.get("format") != SPECTRA_FORMAT or meta.get("version") != SPECTRA_FORMAT_VERSION:
            raise InputError(path, "meta.format", f"expected {SPECTRA_FORMAT} version {SPECTRA_FORMAT_VERSION}, "
                                                  f"got {meta.get('format')!r} version {meta.get('version')!r}")
        n, m, k = arrays["x_m"].size, arrays["q_radpm"].size, arrays["qx_radpm"].size
        shapes = {"status": (n,), "valid_fraction": (n,), "rms_top_m": (n,), "C_m4": (n, m), "C1_m3": (n, k),
                  "summits": (n, len(_SUMMIT_FIELDS))}
        for name, shape in shapes.items():
            if arrays[name].shape != shape:
                raise InputError(path, name, f"shape {arrays[name].shape}, expected {shape} "
                                             f"({n} windows, {m} PSD nodes, {k} Klueppel nodes)")
        if n == 0 or np.any(np.diff(arrays["x_m"]) <= 0):
            raise InputError(path, "x_m", "window centres must be a non-empty, strictly increasing array")
        known = (WINDOW_OK, WINDOW_FLAT, WINDOW_TOO_FEW_POINTS, WINDOW_PSD_FAILED)
        if not np.isin(arrays["status"], known).all():
            raise InputError(path, "status", f"window status codes must be among {known}")
        for key in ("dx_m", "dy_m"):
            v = meta.get(key)
            if not (_is_number(v) and v > 0):
                raise InputError(path, f"meta.{key}", f"must be a positive number, got {v!r}")
        if not isinstance(meta.get("params"), dict) or set(meta["params"]) != set(SPECTRA_FIELDS):
            raise InputError(path, "meta.params", f"must hold exactly the spectra parameters {list(SPECTRA_FIELDS)}")
        return cls(dx_m=float(meta["dx_m"]), dy_m=float(meta["dy_m"]), params=dict(meta["params"]),
                   **{k: v for k, v in arrays.items()})


def _spectra_params(params: EstimateParams) -> dict:
    return {f: getattr(params, f) for f in SPECTRA_FIELDS}


def _window_spectrum(window: MicroScan, params: EstimateParams, planes: _PlaneRemover, q_expected, qx, h_params):
    """``(status, rms_top, C, C1, summits)`` of one window."""
    nan_summits = np.full(len(_SUMMIT_FIELDS), np.nan)
    if window.valid_fraction < params.min_valid_fraction:
        return WINDOW_TOO_FEW_POINTS, np.nan, None, None, nan_summits
    try:
        z_levelled = planes.residual(window)
    except ValueError:
        return WINDOW_PSD_FAILED, np.nan, None, None, nan_summits
    valid = np.isfinite(z_levelled)
    if float(np.sqrt(np.mean(z_levelled[valid] ** 2))) < params.flat_rms_m:
        return WINDOW_FLAT, 0.0, None, None, nan_summits
    if params.cut_fraction_of_rms is None:
        z_top = z_levelled[valid]
    else:
        z_top = top_topography(z_levelled, params.cut_fraction_of_rms)[0][valid]
    rms_top = float(np.std(z_top))
    try:
        q, C = top_psd(window, params.cut_fraction_of_rms, params.psd_bins, spacing="log",
                       window=params.psd_window, area_correction=params.area_correction,
                       max_missing_fraction=1.0 - params.min_valid_fraction)
        if q_expected is not None and (q.shape != q_expected.shape or not np.allclose(q, q_expected, rtol=1e-12)):
            raise ValueError("PSD nodes differ between windows of one scan")
        keep = C > 0  # log-log interpolation needs positive nodes; an empty ring carries nothing
        if keep.sum() < 2:
            raise ValueError("fewer than two positive PSD nodes")
    except ValueError:
        return WINDOW_PSD_FAILED, rms_top, None, None, nan_summits
    C1 = profile_psd_from_isotropic(qx, q[keep], C[keep], h_params.n_projection)
    try:
        s = SummitStatistics.from_psd(q[keep], C[keep])
        summits = np.array([getattr(s, f) for f in _SUMMIT_FIELDS])
    except ValueError:
        summits = nan_summits
    return WINDOW_OK, rms_top, (q, np.where(keep, C, 0.0)), C1, summits


def window_spectra(scan: MicroScan, params: EstimateParams = EstimateParams()) -> WindowSpectra:
    """Top PSD, projected profile spectrum and GW summits of every block position along a scan.

    Parameters
    ----------
    scan : MicroScan
        The strip under the drag line (x along the drag direction), heights
        in m; dropouts NaN. Each window is levelled on its own and short
        dropouts are bridged here (``params.fill_max_gap_points``).
    params : EstimateParams, optional
        Only :data:`SPECTRA_FIELDS` matter here.

    Returns
    -------
    WindowSpectra

    Raises
    ------
    ValueError
        For a footprint that does not fit in the scan.
    """
    if not isinstance(scan, MicroScan):
        raise TypeError(f"scan must be a MicroScan, got {type(scan).__name__}")
    if params.fill_max_gap_points is not None and np.isnan(scan.z_m).any():
        scan, _ = fill_holes(scan, params.fill_max_gap_points)
    h_params = params.hysteresis_params(scan.dx_m)
    qx = klueppel_wavenumbers(h_params)
    planes = _PlaneRemover()
    q_nodes = None
    xs, status, valid, rms, C_rows, C1_rows, summit_rows = [], [], [], [], [], [], []
    for x_centre, window in windows_along(scan, params.block_length_m, params.block_width_m, params.drag_step_m,
                                          params.y_centre_m):
        st, rms_top, psd, C1, summits = _window_spectrum(window, params, planes, q_nodes, qx, h_params)
        if psd is not None and q_nodes is None:
            q_nodes = psd[0]
        xs.append(float(x_centre))
        status.append(st)
        valid.append(window.valid_fraction)
        rms.append(rms_top)
        C_rows.append(None if psd is None else psd[1])
        C1_rows.append(C1)
        summit_rows.append(summits)
    if q_nodes is None:
        q_nodes = np.zeros(0)
    C_m4 = np.array([np.full(q_nodes.size, np.nan) if c is None else c for c in C_rows]).reshape(len(xs), -1)
    C1_m3 = np.array([np.full(qx.size, np.nan) if c is None else c for c in C1_rows]).reshape(len(xs), -1)
    return WindowSpectra(
        x_m=np.asarray(xs), status=np.asarray(status, dtype=np.int8), valid_fraction=np.asarray(valid),
        rms_top_m=np.asarray(rms), q_radpm=q_nodes, C_m4=C_m4, qx_radpm=qx, C1_m3=C1_m3,
        summits=np.asarray(summit_rows).reshape(len(xs), len(_SUMMIT_FIELDS)), dx_m=float(scan.dx_m),
        dy_m=float(scan.dy_m), params=_spectra_params(params))


# ---------------------------------------------------------------------------
# the estimate along a scan
# ---------------------------------------------------------------------------


def _check_spectra_params(spectra: WindowSpectra, params: EstimateParams) -> None:
    wanted = _spectra_params(params)
    differ = {k: (spectra.params.get(k), v) for k, v in wanted.items() if spectra.params.get(k) != v}
    if differ:
        text = ", ".join(f"{k}: spectra {a!r}, estimate {b!r}" for k, (a, b) in sorted(differ.items()))
        raise ValueError(f"the window spectra were computed with other parameters than this estimate ({text})")


def estimate_from_spectra(spectra: WindowSpectra, speed_m_s: float, sigma0_Pa: float, temperature_C: float | None,
                          rubber=None, params: EstimateParams = EstimateParams(), extension=None) -> pd.DataFrame:
    """Friction estimates at every window of :func:`window_spectra`.

    Parameters are those of :func:`estimate_along_scan`, with the scan
    replaced by its window spectra (made with the same
    :data:`SPECTRA_FIELDS` of ``params``, else ValueError), and
    ``extension``, an optional
    :class:`~roadtex.friction.psd_extension.PsdExtension`: each window's PSD
    is continued self-affinely below the scan's resolution and both
    estimators integrate up to its ``lambda_min_m`` (the Klueppel profile
    spectrum is then projected from the continued PSD; the Greenwood-Williamson
    summits stay the measured ones: the load-bearing asperities are the
    scanned ones). The diagnosis's sub-resolution candidate uses it.
    """
    if not isinstance(spectra, WindowSpectra):
        raise TypeError(f"spectra must be WindowSpectra, got {type(spectra).__name__}")
    _check_spectra_params(spectra, params)
    if not (_is_number(speed_m_s) and speed_m_s > 0):
        raise ValueError(f"speed_m_s must be a positive number, got {speed_m_s!r}")
    if not (_is_number(sigma0_Pa) and sigma0_Pa > 0):
        raise ValueError(f"sigma0_Pa must be a positive number, got {sigma0_Pa!r}")
    material = params.build_rubber() if rubber is None else rubber
    if not callable(getattr(material, "modulus", None)):
        raise TypeError("rubber must have a modulus(omega_rad_s) method")
    at_temperature, wlf = _rubber_at(material, temperature_C, params)
    memo = _MemoModulus(at_temperature)
    h_params = params.hysteresis_params(spectra.dx_m)
    p_params = params.persson_params()
    v, sigma0 = float(speed_m_s), float(sigma0_Pa)

    reasons = {r: 0 for r in NAN_REASONS}
    n = len(spectra)
    nan = np.full(n, np.nan)
    out = {"mu_klueppel": nan.copy(), "mu_persson": nan.copy(), "z_p_m": nan.copy()}
    for i in range(n):
        st = int(spectra.status[i])
        if st == WINDOW_FLAT:
            # No texture: a hysteresis-only model dissipates nothing.
            out["z_p_m"][i] = 0.0
            for e in params.estimators:
                out[f"mu_{e}"][i] = 0.0
            continue
        if st != WINDOW_OK:
            reasons[_STATUS_REASON[st]] += 1
            continue
        keep = spectra.C_m4[i] > 0
        q, C = spectra.q_radpm[keep], spectra.C_m4[i][keep]
        profile, band = spectra.C1_m3[i], h_params
        if extension is not None:
            try:
                q, C, _ = extension.extend(q, C)
            except ValueError:
                reasons["psd_failed"] += 1
                continue
            profile, band = None, dataclasses.replace(h_params, lambda_min_m=extension.lambda_min_m)
        if "klueppel" in params.estimators:
            try:
                if not np.all(np.isfinite(spectra.summits[i])):
                    raise ValueError("spectrum too narrow for Greenwood-Williamson summits")
                summits = SummitStatistics(*(float(s) for s in spectra.summits[i]))
                res = hysteresis_friction(q, C, memo, v, sigma0, summits=summits, params=band,
                                          profile_psd_m3=profile)
                if not math.isfinite(res.mu):
                    raise ValueError("non-finite mu")
                out["mu_klueppel"][i], out["z_p_m"][i] = res.mu, res.z_p_m
            except ValueError:
                reasons["klueppel_failed"] += 1
        if "persson" in params.estimators:
            try:
                mu = persson_friction(q, C, memo, v, sigma0, params=p_params).mu
                if not math.isfinite(mu):
                    raise ValueError("non-finite mu")
                out["mu_persson"][i] = mu
            except ValueError:
                reasons["persson_failed"] += 1
    frame = pd.DataFrame({"x_m": spectra.x_m, **out, "rms_top_m": spectra.rms_top_m,
                          "window_valid_fraction": spectra.valid_fraction}, columns=list(ESTIMATE_COLUMNS))
    frame.attrs.update(
        nan_reasons=reasons, flat_windows=int(np.sum(spectra.status == WINDOW_FLAT)), n_windows=n,
        speed_m_s=v, sigma0_Pa=sigma0, temperature_C=None if temperature_C is None else float(temperature_C),
        wlf=wlf, dx_m=float(spectra.dx_m), dy_m=float(spectra.dy_m), estimators=list(params.estimators),
        modulus_evaluations=memo.misses, params=dataclasses.asdict(params),
    )
    return frame


def estimate_along_scan(scan: MicroScan, speed_m_s: float, sigma0_Pa: float, temperature_C: float | None,
                        rubber=None, params: EstimateParams = EstimateParams()) -> pd.DataFrame:
    """Friction estimates every ``params.drag_step_m`` along the drag line of a scan.

    :func:`window_spectra` then :func:`estimate_from_spectra`; a study at
    several speeds or loads should compute the spectra once.

    Parameters
    ----------
    scan : MicroScan
        The strip under the drag line (x along the drag direction), heights
        in m; dropouts NaN. Level and fill it or not: each window is levelled
        on its own and short dropouts are bridged here
        (``params.fill_max_gap_points``).
    speed_m_s : float
        Sliding speed, m/s (thesis 1-12 m/min, 0.017-0.2 m/s).
    sigma0_Pa : float
        Nominal pressure (:func:`nominal_pressure_Pa`), Pa.
    temperature_C : float or None
        Rubber temperature (measured, or ambient plus flash heating); the
        master curve is shifted to it from ``params.reference_temperature_C``
        with the universal WLF about ``params.tg_C + 50 K``. None uses the
        master curve unshifted.
    rubber : object, optional
        Master curve at ``params.reference_temperature_C``, any object with
        ``modulus(omega_rad_s) -> complex`` in Pa; default
        :meth:`EstimateParams.build_rubber`.
    params : EstimateParams, optional

    Returns
    -------
    DataFrame
        Columns :data:`ESTIMATE_COLUMNS`: ``x_m`` (window centre, m),
        ``mu_klueppel``, ``mu_persson`` (dimensionless; NaN for an estimator
        not run or a window that failed), ``z_p_m`` (GW mean penetration of
        the Klueppel estimate, m), ``rms_top_m`` (rms of the window's top
        topography, m), ``window_valid_fraction``. ``attrs`` holds
        ``nan_reasons`` (count per :data:`NAN_REASONS`), ``flat_windows``,
        ``n_windows``, ``speed_m_s``, ``sigma0_Pa``, ``temperature_C``,
        ``wlf`` (the shift: ``log10_aT``, ``aT``, ``below_Tg``,
        ``dlog10_aT_dT_per_K``...), ``dx_m``, ``dy_m``, ``estimators`` and
        ``params``.

    Raises
    ------
    ValueError
        For a non-positive speed or pressure, or a footprint that does not
        fit in the scan.
    """
    if not (_is_number(speed_m_s) and speed_m_s > 0):
        raise ValueError(f"speed_m_s must be a positive number, got {speed_m_s!r}")
    if not (_is_number(sigma0_Pa) and sigma0_Pa > 0):
        raise ValueError(f"sigma0_Pa must be a positive number, got {sigma0_Pa!r}")
    return estimate_from_spectra(window_spectra(scan, params), speed_m_s, sigma0_Pa, temperature_C, rubber, params)

# ---------------------------------------------------------------------------
# the experimental trend line
# ---------------------------------------------------------------------------


def _log_error(df, index: int, field: str, problem: str):
    path = df.attrs.get("path") if isinstance(df, pd.DataFrame) else None
    if path:
        return InputError(path, field, problem)
    return ValueError(f"log {index}: {field}: {problem}")


def experimental_trend(logs: Sequence, x_grid_m, min_fz_N: float = force_table.DEFAULT_MIN_FZ_N
                       ) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per-speed experimental ``mu`` on positions and the thesis's trend line (mean over speeds).

    For each log: steady sliding (:func:`~roadtex.friction.force_table.sliding_window`),
    then ``mu = Fx / Fz`` averaged in bins of CNC position centred on
    ``x_grid_m`` (:func:`~roadtex.friction.force_table.mu_on_positions`).
    Repeats at one speed are averaged first, so every speed weighs the same
    in the trend line (:func:`~roadtex.friction.force_table.trend_line`),
    "the average of the various speeds" of the thesis (section 4.2.2).

    Parameters
    ----------
    logs : sequence of (DataFrame, float)
        Force-table logs (:func:`~roadtex.friction.force_table.read_force_log`)
        with their stated speed in m/s.
    x_grid_m : array_like
        Position grid (bin centres), m, strictly increasing; use the 1 mm grid
        of the estimate.
    min_fz_N : float, optional
        ``mu`` is undefined where ``Fz`` is not above it.

    Returns
    -------
    per_speed : DataFrame
        Long form, columns ``speed_m_s``, ``x_m``, ``mu_experimental``,
        ``n_runs``; speeds ascending.
    trend : DataFrame
        Columns ``x_m``, ``mu_trend`` (NaN where no speed has a value) and
        ``n_speeds`` (speeds with a value at that position).

    Raises
    ------
    ValueError or roadtex.errors.InputError
        No logs, a malformed entry, a bad grid, a log without steady sliding,
        or a log whose cruise speed differs from its stated speed by more than
        :data:`SPEED_LABEL_TOLERANCE` (InputError naming the file when the log
        came from one).
    """
    if isinstance(logs, (pd.DataFrame, str)) or not isinstance(logs, Sequence) or len(logs) == 0:
        raise ValueError("experimental_trend needs a non-empty list of (log DataFrame, speed_m_s) pairs")
    x = np.asarray(x_grid_m, dtype=np.float64)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)) or np.any(np.diff(x) <= 0):
        raise ValueError("x_grid_m must be a non-empty, finite, strictly increasing 1-D array")
    curves: dict[float, list[np.ndarray]] = {}
    for i, item in enumerate(logs):
        if not (isinstance(item, (tuple, list)) and len(item) == 2 and isinstance(item[0], pd.DataFrame)):
            raise ValueError(f"log {i}: expected a (DataFrame, speed_m_s) pair, got {type(item).__name__}")
        df, speed = item
        if not (_is_number(speed) and speed > 0):
            raise _log_error(df, i, "speed_m_s", f"stated speed must be a positive number, got {speed!r}")
        try:
            window = force_table.sliding_window(df, min_fz_N=min_fz_N)
        except ValueError as err:
            raise _log_error(df, i, "fx_N/fz_N", f"no steady sliding found: {err}") from err
        if abs(window.speed_m_s - speed) > SPEED_LABEL_TOLERANCE * speed:
            raise _log_error(df, i, "x_m", f"cruise speed {window.speed_m_s:.6g} m/s differs from the stated "
                                           f"{speed:.6g} m/s by more than {SPEED_LABEL_TOLERANCE:.0%}")
        mu = force_table.mu_on_positions(df, x, window=window, min_fz_N=min_fz_N)
        curves.setdefault(float(speed), []).append(mu)
    speeds = sorted(curves)
    per_speed_curves = [force_table.trend_line(curves[v]) for v in speeds]
    per_speed = pd.concat([
        pd.DataFrame({"speed_m_s": v, "x_m": x, "mu_experimental": c, "n_runs": len(curves[v])})
        for v, c in zip(speeds, per_speed_curves)
    ], ignore_index=True)
    trend = pd.DataFrame({"x_m": x, "mu_trend": force_table.trend_line(per_speed_curves),
                          "n_speeds": np.isfinite(np.vstack(per_speed_curves)).sum(axis=0)})
    trend.attrs.update(speeds_m_s=speeds, min_fz_N=float(min_fz_N))
    return per_speed, trend
