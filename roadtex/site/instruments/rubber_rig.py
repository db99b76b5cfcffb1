"""The virtual force table: the hysteresis test of a tread block and its paint imprints.

Hysteresis test (thesis section 3.1.2)
--------------------------------------
The block, fixed to the CNC tool holder, is pressed ``compression_m``
(2 mm) onto the concrete and the holder is moved ``+-amplitude_m`` (3 mm)
along x without the block sliding, at each CNC feed speed (1-12 m/min). The
site's "true" rubber is richer than any estimator's Zener:

* a Prony series in Young's modulus (:class:`roadtex.friction.rubber.Prony`),
  sheared: shear modulus ``G = E / (2 (1 + nu))`` and stiffness
  ``k(omega) = G(omega) A(d) / (h - d)`` with ``A(d)`` the contact area
  (below) and ``h - d`` the compressed thickness;
* a rate-independent, friction-like hysteresis: a Jenkins element (a spring
  ``friction_stiffness_N_m`` in series with a slider of strength
  ``friction_force_N``), which opens the loop by ``2 friction_force_N``
  whatever the speed (micro-slip at the bonded edges);
* load-cell noise, a zero offset per run, and the CNC's position resolution.

The log starts once the loop has settled: every term is in its periodic
steady state, computed in closed form, so there is no integration error.
Motion is ``"triangular"`` (constant feed, instant reversals, as a CNC feed
move) or ``"sinusoidal"`` (peak speed equal to the feed).

Effective damping
-----------------
:meth:`RubberRigSpec.effective_damping_N_s_m` is what a perfect loop reading
``c = dF(x = 0) / (2 v)`` returns for the noise-free true model, the sum of:

* viscoelastic: sinusoidal ``k''(omega) / omega`` with ``omega = v / amplitude``;
  triangular ``sum_j k_j tau_j [1 - (1 + tanh(a_j)) exp(-a_j)]`` with
  ``a_j = amplitude / (v tau_j)`` (the periodic state of each Maxwell branch
  at mid-stroke; ``k_j`` its stiffness);
* friction-like: ``friction_force_N / v``.

Imprints (thesis section 3.1.3)
-------------------------------
The painted block pressed ``d`` onto paper leaves a rectangle of area
``A(d) = A_face (1 - exp(-d / contact_saturation_m))``: the face is slightly
crowned, so contact starts at its centre and spreads to the edges, saturating
at the full face ``A_face``. Both sides scale by ``sqrt(A(d) / A_face)``.
The photograph shows the imprint in dark paint on white paper with a scale
line of ``scale_line_length_m`` (50 mm) drawn above it, rendered with exact
pixel coverage, blurred by the phone camera and with grain noise.

Files: ``hysteresis_csv`` (read by
:func:`roadtex.friction.rubber.read_hysteresis_log`) and 8-bit PNG imprints
(read by :func:`roadtex.friction.imprint.contact_area_m2`).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from scipy import ndimage

from roadtex.atomic import write_atomic
from roadtex.friction.rubber import LOG_COLUMNS, Prony, loop_damping_N_s_m
from roadtex.params import from_mapping

# Thesis section 3.1.2: CNC feed speeds of the hysteresis test, 1-12 m/min.
THESIS_SPEEDS_M_MIN = tuple(float(v) for v in range(1, 13))
M_MIN_TO_M_S = 1.0 / 60.0
MOTIONS = ("triangular", "sinusoidal")
# Layout of the imprint photograph, as fractions of its height: the imprint's centre
# and the scale line above it; the margin keeps both clear of the image border.
IMPRINT_CENTRE_ROW_FRACTION = 0.6
SCALE_LINE_ROW_FRACTION = 0.12
PHOTO_MARGIN_PX = 20


def default_true_rubber() -> Prony:
    """The site's tread compound: a power-law Prony series, 3 MPa to 1 GPa over 1 ns to 10 s.

    Its loss tangent is about 0.4 and its storage modulus 8-15 MPa at the
    rig's 1-11 Hz (estimate for a passenger-car tread at room temperature).
    """
    return Prony.broad(E_glassy_Pa=1.0e9, E_rubbery_Pa=3.0e6, tau_min_s=1.0e-9, tau_max_s=10.0, n=31)


@dataclasses.dataclass(frozen=True)
class RubberRigSpec:
    """Force table, tread block and true rubber of the hysteresis test and imprints.

    Attributes
    ----------
    rubber : Prony
        The true compound (:func:`default_true_rubber`).
    poisson_ratio : float
        0.5 (rubber is nearly incompressible).
    block_length_m, block_width_m, block_thickness_m : float
        32 mm (thesis: lateral length in contact), 20 mm and 10 mm (estimates).
    compression_m : float
        2 mm (thesis).
    amplitude_m : float
        3 mm (thesis: +-3 mm).
    speeds_m_min : tuple of float
        1..12 m/min (thesis).
    motion : str
        ``"triangular"`` or ``"sinusoidal"``.
    n_cycles : int
        Logged cycles per speed, 5 (estimate).
    sample_rate_Hz : float
        Force-table logging rate, 500 Hz (estimate).
    load_cell_noise_N : float
        Noise rms per force channel, 1.5 N (estimate for a multi-kN table).
    load_cell_offset_sd_N : float
        Zero offset per run and channel, 5 N (estimate).
    position_resolution_m : float
        CNC position read-out step, 1 um (estimate).
    friction_force_N : float
        Strength of the rate-independent hysteresis, 5 N (estimate, about
        1 % of the peak shear force).
    friction_stiffness_N_m : float
        Its spring, 2e5 N/m (saturates within 0.05 mm of a reversal).
    contact_saturation_m : float
        Length scale of ``A(d)``, 0.7 mm (estimate: 94 % of the face at 2 mm).
    """

    rubber: Prony = dataclasses.field(default_factory=default_true_rubber)
    poisson_ratio: float = 0.5
    block_length_m: float = 0.032
    block_width_m: float = 0.020
    block_thickness_m: float = 0.010
    compression_m: float = 0.002
    amplitude_m: float = 0.003
    speeds_m_min: tuple = THESIS_SPEEDS_M_MIN
    motion: str = "triangular"
    n_cycles: int = 5
    sample_rate_Hz: float = 500.0
    load_cell_noise_N: float = 1.5
    load_cell_offset_sd_N: float = 5.0
    position_resolution_m: float = 1.0e-6
    friction_force_N: float = 5.0
    friction_stiffness_N_m: float = 2.0e5
    contact_saturation_m: float = 0.7e-3

    def __post_init__(self):
        if not isinstance(self.rubber, Prony):
            raise ValueError("RubberRigSpec parameter rubber must be a Prony series")
        for name in ("block_length_m", "block_width_m", "block_thickness_m", "compression_m", "amplitude_m",
                     "sample_rate_Hz", "position_resolution_m", "friction_stiffness_N_m",
                     "contact_saturation_m"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ValueError(f"rubber rig parameter {name} must be a positive number, got {v!r}")
        for name in ("load_cell_noise_N", "load_cell_offset_sd_N", "friction_force_N"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"rubber rig parameter {name} must be a number >= 0, got {v!r}")
        if not 0 <= self.poisson_ratio < 0.5 + 1e-12:
            raise ValueError(f"rubber rig parameter poisson_ratio must lie in [0, 0.5], got {self.poisson_ratio}")
        if self.compression_m >= self.block_thickness_m:
            raise ValueError("rubber rig parameter compression_m must be less than block_thickness_m")
        if self.motion not in MOTIONS:
            raise ValueError(f"rubber rig parameter motion must be one of {MOTIONS}, got {self.motion!r}")
        if not (isinstance(self.n_cycles, int) and self.n_cycles >= 1):
            raise ValueError(f"rubber rig parameter n_cycles must be an integer >= 1, got {self.n_cycles!r}")
        speeds = tuple(float(v) for v in self.speeds_m_min)
        if not speeds or any(not math.isfinite(v) or v <= 0 for v in speeds):
            raise ValueError("rubber rig parameter speeds_m_min must be positive numbers")
        object.__setattr__(self, "speeds_m_min", speeds)

    @classmethod
    def from_config(cls, config: dict) -> RubberRigSpec:
        """From a mapping; ``rubber`` may be a Prony mapping (:meth:`Prony.from_config`).

        Raises
        ------
        ValueError
            Naming an unknown key.
        """
        if isinstance(config, dict) and isinstance(config.get("rubber"), dict):
            config = {**config, "rubber": Prony.from_config(config["rubber"])}
        return from_mapping(cls, config, "rubber rig")

    @property
    def face_area_m2(self) -> float:
        return self.block_length_m * self.block_width_m

    def contact_area_m2(self, displacement_m: float) -> float:
        """True contact area ``A(d) = A_face (1 - exp(-d / contact_saturation_m))``."""
        if displacement_m < 0:
            raise ValueError("displacement_m must be >= 0")
        return self.face_area_m2 * -math.expm1(-displacement_m / self.contact_saturation_m)

    @property
    def shear_factor_m(self) -> float:
        """``k / E``: ``A(d) / ((h - d) 2 (1 + nu))``, in m."""
        h = self.block_thickness_m - self.compression_m
        return self.contact_area_m2(self.compression_m) / (h * 2.0 * (1.0 + self.poisson_ratio))

    def shear_stiffness_N_m(self, omega_rad_s):
        """Complex shear stiffness ``k*(omega)`` of the compressed block, N/m."""
        return self.shear_factor_m * self.rubber.modulus(omega_rad_s)

    def effective_damping_N_s_m(self, speed_m_s: float) -> dict:
        """The true model's loop damping at a feed speed (see the module doc).

        Returns
        -------
        dict
            ``viscoelastic_N_s_m``, ``friction_N_s_m`` and their sum ``total_N_s_m``.
        """
        v = float(speed_m_s)
        visc = float(loop_damping_N_s_m(self.rubber, self.shear_factor_m, self.amplitude_m, v, self.motion))
        fric = self.friction_force_N / v
        return {"viscoelastic_N_s_m": visc, "friction_N_s_m": fric, "total_N_s_m": visc + fric}


def _motion(spec: RubberRigSpec, v: float, t: np.ndarray):
    """Position, direction (+1 up, -1 down) and time since the stroke began, from x = -A going up."""
    A = spec.amplitude_m
    if spec.motion == "triangular":
        half = 2.0 * A / v
        k = np.floor(t / half)
        s = t - k * half
        up = (k % 2) == 0
        x = np.where(up, -A + v * s, A - v * s)
        return x, np.where(up, 1.0, -1.0), s
    omega = v / A
    x = -A * np.cos(omega * t)
    return x, np.where(np.sin(omega * t) >= 0, 1.0, -1.0), None


def _maxwell_force(spec: RubberRigSpec, v: float, t: np.ndarray, direction, s) -> np.ndarray:
    """Steady-state force of the elastic and Maxwell terms."""
    A = spec.amplitude_m
    E_k = np.asarray(spec.rubber.E_k_Pa)
    tau = np.asarray(spec.rubber.tau_k_s)
    if spec.motion == "sinusoidal":
        omega = v / A
        # x = -A cos(omega t) = Re(-A exp(i omega t)); linear response k*(omega) x.
        return np.real(spec.shear_stiffness_N_m(omega) * (-A) * np.exp(1j * omega * t))
    x = np.where(direction > 0, -A + v * s, A - v * s)
    k_j = spec.shear_factor_m * E_k
    # Branch force relaxes towards +-k_j v tau_j on each stroke; P_j is its periodic
    # value at a reversal (see the module doc).
    target = direction[:, None] * k_j * v * tau
    P = k_j * v * tau * np.tanh(A / (v * tau))
    start = -direction[:, None] * P
    branches = target + (start - target) * np.exp(-s[:, None] / tau)
    return spec.shear_factor_m * spec.rubber.E_inf_Pa * x + branches.sum(axis=1)


def _jenkins_force(spec: RubberRigSpec, x: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Rate-independent element, saturated at the reversal before each stroke."""
    A, F, k = spec.amplitude_m, spec.friction_force_N, spec.friction_stiffness_N_m
    up = np.minimum(-F + k * (x + A), F)
    down = np.maximum(F - k * (A - x), -F)
    return np.where(direction > 0, up, down)


def hysteresis_log(spec: RubberRigSpec, speed_m_min: float, rng: np.random.Generator) -> pd.DataFrame:
    """The force table's log of one run at a CNC feed speed.

    Returns
    -------
    pandas.DataFrame
        Columns ``time_s``, ``x_m``, ``fx_N``, ``fz_N`` (compression
        positive) at ``sample_rate_Hz`` over ``n_cycles`` cycles.
    """
    v = float(speed_m_min) * M_MIN_TO_M_S
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"speed_m_min must be positive, got {speed_m_min!r}")
    period = 4.0 * spec.amplitude_m / v
    n = int(math.floor(spec.n_cycles * period * spec.sample_rate_Hz)) + 1
    t = np.arange(n) / spec.sample_rate_Hz
    x, direction, s = _motion(spec, v, t)
    fx = _maxwell_force(spec, v, t, direction, s) + _jenkins_force(spec, x, direction)
    # The compression was applied long before the log: the normal force has relaxed.
    fz0 = (spec.rubber.E_inf_Pa * spec.contact_area_m2(spec.compression_m) * spec.compression_m
           / spec.block_thickness_m)
    offsets = rng.standard_normal(2) * spec.load_cell_offset_sd_N
    noise = rng.standard_normal((2, n)) * spec.load_cell_noise_N
    step = spec.position_resolution_m
    return pd.DataFrame({
        LOG_COLUMNS[0]: t,
        LOG_COLUMNS[1]: np.round(x / step) * step,
        LOG_COLUMNS[2]: fx + offsets[0] + noise[0],
        LOG_COLUMNS[3]: fz0 + offsets[1] + noise[1],
    }, columns=list(LOG_COLUMNS))


def _atomic(path: Path, write) -> Path:
    return write_atomic(path, write)


def write_hysteresis_csv(df: pd.DataFrame, path) -> Path:
    """Write a log as ``hysteresis_csv`` (header row, no index), atomically."""
    missing = [c for c in LOG_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"log lacks column {missing[0]!r}")
    # Precision well below the resolution (1 um) and the noise (1.5 N).
    text = df[list(LOG_COLUMNS)].to_csv(index=False, float_format="%.7g").encode()
    return _atomic(Path(path), lambda fh: fh.write(text))


@dataclasses.dataclass(frozen=True)
class ImprintPhotoSpec:
    """The photograph of an imprint.

    Attributes
    ----------
    m_per_px : float
        0.1 mm per pixel (estimate: a phone photo of the sheet).
    image_shape_px : tuple of int
        (rows, columns), (600, 800).
    scale_line_length_m : float
        50 mm (estimate; the thesis does not give it).
    scale_line_width_m : float
        0.5 mm (a pen line).
    paper_grey, ink_grey : float
        Grey levels of paper and paint, 230 and 40 (estimates).
    grain_sd : float
        Pixel noise of the photograph, 6 grey levels (estimate).
    blur_sigma_px : float
        Camera blur, 0.8 px (estimate).
    """

    m_per_px: float = 1.0e-4
    image_shape_px: tuple = (600, 800)
    scale_line_length_m: float = 0.050
    scale_line_width_m: float = 0.0005
    paper_grey: float = 230.0
    ink_grey: float = 40.0
    grain_sd: float = 6.0
    blur_sigma_px: float = 0.8

    @classmethod
    def from_config(cls, config: dict) -> ImprintPhotoSpec:
        """From a mapping; unknown keys raise ``ValueError`` naming them."""
        return from_mapping(cls, config, "imprint photo")


def _coverage_1d(n: int, lo_px: float, hi_px: float) -> np.ndarray:
    """Fraction of each pixel [i, i + 1) inside [lo, hi)."""
    edges = np.arange(n, dtype=np.float64)
    return np.clip(np.minimum(edges + 1, hi_px) - np.maximum(edges, lo_px), 0.0, 1.0)


def _rectangle(shape, r0, r1, c0, c1) -> np.ndarray:
    return np.outer(_coverage_1d(shape[0], r0, r1), _coverage_1d(shape[1], c0, c1))


def imprint_photo(spec: RubberRigSpec, displacement_m: float, rng: np.random.Generator,
                  photo: ImprintPhotoSpec = ImprintPhotoSpec()) -> tuple[np.ndarray, dict]:
    """Photograph of the imprint at a vertical displacement.

    Returns
    -------
    numpy.ndarray
        8-bit grey image.
    dict
        Ground truth: ``area_m2`` (``A(d)``), ``m_per_px``, ``scale_line_length_m``.
    """
    rows, cols = photo.image_shape_px
    area = spec.contact_area_m2(displacement_m)
    side = math.sqrt(area / spec.face_area_m2)
    L_px = spec.block_length_m * side / photo.m_per_px
    W_px = spec.block_width_m * side / photo.m_per_px
    line_px = photo.scale_line_length_m / photo.m_per_px
    line_w_px = photo.scale_line_width_m / photo.m_per_px
    room_rows = 2.0 * (1.0 - IMPRINT_CENTRE_ROW_FRACTION) * rows - PHOTO_MARGIN_PX
    if max(L_px, line_px) > cols - PHOTO_MARGIN_PX or W_px > room_rows:
        raise ValueError("imprint photo too small for the block and scale line at this scale")
    # Sub-pixel origins drawn per photo, so edges do not always fall on pixel boundaries.
    jitter = rng.uniform(0.0, 1.0, 2)
    rc, cc = IMPRINT_CENTRE_ROW_FRACTION * rows + jitter[0], 0.5 * cols + jitter[1]
    ink = _rectangle((rows, cols), rc - W_px / 2, rc + W_px / 2, cc - L_px / 2, cc + L_px / 2)
    lr = SCALE_LINE_ROW_FRACTION * rows + jitter[0]
    ink += _rectangle((rows, cols), lr - line_w_px / 2, lr + line_w_px / 2, cc - line_px / 2, cc + line_px / 2)
    grey = photo.paper_grey - (photo.paper_grey - photo.ink_grey) * np.clip(ink, 0.0, 1.0)
    if photo.blur_sigma_px > 0:
        grey = ndimage.gaussian_filter(grey, photo.blur_sigma_px, mode="nearest")
    grey = grey + photo.grain_sd * rng.standard_normal(grey.shape)
    image = np.clip(np.rint(grey), 0, 255).astype(np.uint8)
    return image, {"area_m2": area, "m_per_px": photo.m_per_px, "scale_line_length_m": photo.scale_line_length_m}


def write_imprint_png(image: np.ndarray, path) -> Path:
    """Write an imprint photograph as an 8-bit PNG, atomically."""
    img = np.asarray(image)
    if img.dtype != np.uint8 or img.ndim != 2:
        raise ValueError("an imprint photo is a 2-D uint8 image")
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise OSError(f"PNG encoding failed for {path}")
    return _atomic(Path(path), lambda fh: fh.write(buf.tobytes()))
