"""The virtual force table: tread-block drag tests on the concrete block and the paving.

Thesis section 3.2: a tread block, pressed a vertical displacement ``d``
(1, 2, 3 mm on the concrete; 2, 3 mm on the paving) onto the surface, is
dragged by the CNC at 1-12 m/min over a six-component force table, and
``mu = Fx / Fz``. This module is the measured world. It is deliberately
richer than the pipeline's estimator, so that the estimator has something
honest to be wrong about: the true rubber, the true surface at a resolution
far finer than the laser scan, a contact that follows the topography, flash
heating, static friction, stick-slip and the table's own dynamics.

Geometry
--------
The block (``block_length_m`` 32 mm along the drag direction x, the
thesis's contact length; ``block_width_m`` 20 mm across; ``block_thickness_m``
10 mm tall) is dragged along the centre line of the micro-texture scan strips
of :func:`roadtex.site.instruments.laser_scanner.scan_targets`: the block's
centre runs from the strip's start plus half a block to its end minus half a
block (concrete: 250 - 32 = 218 mm; paving: 200 - 32 = 168 mm over two setts
and their joint), rounded down to whole millimetres. ``x_m`` in the log is
the block centre's CNC position in the section's frame.

Contact and normal force
------------------------
The face is slightly crowned: a face point whose "area rank" (the fraction of
the face inside the centred rectangle through it) is ``rho`` stands
``-face_crown_m * ln(1 - rho)`` back from the centre, so on a flat surface the
contact area is ``A (1 - exp(-d / face_crown_m))``, the imprint law of
:mod:`roadtex.site.instruments.rubber_rig` (same block, same 0.7 mm). The
surface the block *bears on* is the section's form at the block's scale,
``Section.heights(x, y, block_length / 2)`` (texture waves shorter than the
block left out: those are Persson's), on a ``contact_step_m`` grid. At each
1 mm station the CNC holds the face ``d`` below its first touch there (the
z path an operator programs from the scan; with the effect ``partial_contact``
the face is tilted, ``edge_drop_m``, and its first touch moves forward); every face cell is a Winkler
column of stiffness ``E_c / h`` per unit area, so with the interference
``delta`` (positive in contact)::

    F_N = (E_c / h) int delta_+ dA,    contact fraction = area(delta > 0) / A,
    E_c = E(t_dwell) (1 + 2 k S^2),    S = L W / (2 h (L + W))

(Gent and Lindley 1959's compression modulus of a bonded block,
``E(t_dwell)`` the true rubber's relaxation modulus after the block has been
pressed ``dwell_s``). On the paving the joint and the arrises under the
footprint take contact away and ``F_N`` drops with it.

Kinetic friction (truth)
------------------------
Adhesion-free, hysteresis-only Persson friction
(:func:`roadtex.friction.persson.persson_friction`) with the *true* surface:
the section's heights at ``true_step_m`` (0.02 mm; the laser's 0.12 mm
resolution limit is one of the effects the study finds) minus the form,
under the block footprint at every 1 mm station, with the nominal pressure
``sigma0 = F_N / (contact fraction * A)`` of that station. The PSD of each
footprint is the radially averaged, Hann-windowed one of
:func:`roadtex.surface.psd.area_psd_radial` (mean removed, log bins, the
joint masked out with a raised-cosine ramp of ``psd_mask_ramp_m``),
computed once per surface with a batched equivalent of that function. Temperature enters through WLF with the true ``Tg``
(``rubber_Tg_C``): ``E(omega, T) = E_ref(omega aT)``, so ``mu`` depends on
``v`` and ``T`` only through ``v aT(T)``; per station ``mu`` is tabulated
once per displacement against ``log10(v aT)`` every ``table_step_decades``
and interpolated with a cubic spline in ``log mu`` (and linearly between
stations).

Flash heating
-------------
The contact temperature is ``T = T_ambient - cold(s) + dT`` with ``dT`` from
:func:`roadtex.friction.persson.flash_temperature_rise_K` at the running mean
heat flux ``mu sigma0 v`` since the CNC started (exact for a constant flux)
and ``cold(s)`` the warm-up deficit after a sliding distance ``s``
(``warmup_deficit_K``, 0 unless the effect ``rubber_warmup`` is on);
``mu`` and ``T`` are solved together by fixed-point iteration. The longer and
faster the run, the hotter, so ``mu`` falls along a 12 m/min run. The tread's
temperatures for the thermal camera: ``T_before_C`` is ambient less the
deficit (the block otherwise cools to ambient between runs); ``T_after_C``
is ambient less the deficit left at the end plus the face average (contact
fraction times the contact's rise) ``camera_delay_s`` after the CNC stops,
by switching the flux off (superposition).

Adhesion
--------
Off by default (the truth is hysteresis only); with ``adhesion_mu > 0`` a
Grosch-like term over the reduced speed is added to the kinetic ``mu``
(:meth:`DragTestSpec.adhesion`).

Static friction, break-away and stick-slip
------------------------------------------
A 1-DOF block on the CNC's compliant drive: the block's first shear mode
(modal mass half the block's mass) on the series of the drive
(``cnc_stiffness_N_m``) and the block's complex shear stiffness
``G*(omega) A_c / (h - d)`` at its own natural frequency (Kelvin-Voigt: the
loss part gives the damping), integrated at ``steps_per_period`` steps per
period. After the dwell the interface sticks until the drive force exceeds
``(mu_k + static_excess) F_N`` (the static peak: ``Fx`` ramps with the shear
stiffness from zero), then slides with the kinetic force; whenever the
block's velocity returns to zero it sticks again until the drive exceeds
``(mu_k + restick_excess) F_N``.

With ``restick_excess > 0`` this is the classic self-excited stick-slip. For
this block it runs at the block's natural frequency of 2-3 kHz (its shear
stiffness at such frequencies is high), which the table and the DAQ filter
out of a 1 kHz log, and it grows with the load instead of shrinking: not what
the thesis saw, so the default is 0 (the block only rings after the
break-away). The oscillation the thesis saw is a documented stochastic
process instead: while sliding, the kinetic force is ``mu_k (1 + a xi(s))
F_N`` with ``xi`` a unit Ornstein-Uhlenbeck process in the block's position
``s`` (correlation length ``fluctuation_length_m``, the renewal of the
contact spots) and::

    a = fluctuation_rms (F_N / F_ref)^(-1/2) ln(1 + l / (v t_c)) / ln(1 + l / (v_ref t_c))

with ``F_ref = fluctuation_reference_load_N``, ``l = fluctuation_length_m``,
``t_c = ageing_time_s`` and ``v_ref = fluctuation_reference_speed_m_s``. The
load factor: the relative fluctuation of a force shared by ``N`` independent
contact spots goes as ``N^(-1/2)``, and ``N`` grows in proportion to the load
(real contact area proportional to load: Greenwood-Williamson, Persson). The
speed factor: a spot's static strength grows with the logarithm of its
lifetime ``l / v`` (Dieterich's ageing, 1972), so slower feeds build larger
excesses. The oscillation is large at 1 mm and small at 3 mm, larger where the
joint unloads the block, and smaller at higher feeds (thesis Figs. 43, 44).

During sliding the kinetic ``mu_k`` is Persson's at the commanded feed (not
at the instantaneous slip speed of the ringing).

Measurement
-----------
The interface forces act on the sample on the table; the table top rings
(``table_resonance_Hz``, ``table_damping_ratio``: a second-order response of
all six channels), then the DAQ's anti-alias Butterworth
(``daq_filter_order``, ``daq_cutoff_fraction`` of the log rate) and
sampling at ``sample_rate_Hz``. The table's axes are yawed by
``table_yaw_deg`` from the drag line; moments are about the table centre,
``table_depth_m`` below the mean surface under the middle of the drag line,
from the force applied at the contact's centre of pressure (force on the
table ``(Fx, Fy, -Fz)``, z up). Load cells add a zero offset per run and
channel and white noise; the CNC position is read to
``position_resolution_m``. The CNC is at rest for ``pre_roll_s``,
accelerates at ``cnc_acceleration_m_s2``, cruises, decelerates to stop at the
end of the drag and rests for ``post_roll_s``.

Random draws, in order, from the caller's generator: 6 offsets, then
``(n_samples, 6)`` noise normals, then the normals of ``xi`` (one per
``fluctuation_length_m / 8`` of drag), then one normal per re-stick in time
order (only with ``restick_scatter > 0`` and ``restick_excess > 0``). A run
is a deterministic function of the generator's state.

Files
-----
``force_table_csv`` (:func:`write_force_log`, read by
:func:`roadtex.friction.force_table.read_force_log`) and a per-sample
record of the true state (:func:`write_drag_truth`, same CSV conventions).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import fft as sp_fft
from scipy import interpolate, ndimage, signal

from roadtex.atomic import write_atomic
from roadtex.friction.force_table import COLUMN_FORMATS, LOG_COLUMNS
from roadtex.friction.persson import (
    EFFUSIVITY_CONCRETE_W_S05_PER_M2_K,
    EFFUSIVITY_TREAD_RUBBER_W_S05_PER_M2_K,
    PerssonParams,
    flash_temperature_rise_K,
    persson_friction_batch,
)
from roadtex.friction.rubber import WLF_TS_OFFSET_K, Prony, wlf_log10_aT
from roadtex.friction.scan import DRAG_STEP_M
from roadtex.site.instruments.laser_scanner import (
    ScanTarget,
    ScanTargetsSpec,
    scan_targets,
)
from roadtex.site.instruments.rubber_rig import (
    THESIS_SPEEDS_M_MIN,
    RubberRigSpec,
    default_true_rubber,
)
from roadtex.site.sections import JOINT, GridSampler, Section
from roadtex.surface.psd import DEFAULT_LOG_BINS_PER_DECADE

__all__ = [
    "CONCRETE_DISPLACEMENTS_M", "PAVING_DISPLACEMENTS_M", "SURFACES", "TRUTH_COLUMNS", "DragLine", "DragRun",
    "DragRunResult", "DragSurface", "DragTestSpec", "LoadedDrag", "drag_lines", "drag_runs", "iter_drag_tests",
    "run_rng", "simulate_drag", "write_drag_truth", "write_force_log",
]

M_MIN_TO_M_S = 1.0 / 60.0
#: Surfaces of the drag tests.
SURFACES = ("concrete", "paving")
#: Thesis section 3.2: vertical displacements on the concrete block and on the paving.
CONCRETE_DISPLACEMENTS_M = (1e-3, 2e-3, 3e-3)
PAVING_DISPLACEMENTS_M = (2e-3, 3e-3)
#: Effusivity sqrt(k rho c) of granite, W s^0.5 m^-2 K^-1, from k = 2.8 W/(m K),
#: rho = 2650 kg/m^3, c = 790 J/(kg K) (handbook values; estimate).
EFFUSIVITY_GRANITE_W_S05_PER_M2_K = 2400.0
#: Surfaces of sections that are natural granite; everything else (the concrete
#: block, the paving replica cast in concrete) takes the concrete effusivity.
GRANITE_SURFACES = ("granite_paving",)
#: Gent and Lindley (1959), E_c = E (1 + 2 k S^2): k falls from about 0.9 for soft
#: to about 0.55 for hard compounds; 0.6 for a tread of about 60-65 Shore A (estimate).
COMPRESSION_K = 0.6
#: Filled tread compounds weigh 1.1-1.2 g/cm^3 (estimate).
TREAD_DENSITY_KG_M3 = 1150.0
#: Modal mass of the first shear mode of a layer fixed on top, free below
#: (shape sin(pi z / 2 h)): half the layer's mass.
SHEAR_MODE_MASS_FRACTION = 0.5
#: The block's natural frequency and its frequency-dependent stiffness are solved
#: together by fixed-point iteration; the modulus varies slowly, 30 passes converge.
_FREQUENCY_ITERATIONS = 30
#: mu and the flash temperature are solved together; the shift changes mu by a few per
#: cent per kelvin at most, so 8 passes are converged far below the noise.
_THERMAL_ITERATIONS = 8
#: Points per chunk when the section is evaluated on the fine grid (bounds temporaries).
_CHUNK_POINTS = 400_000
#: Slack when counting grid steps in a length (rounding of whole multiples).
_COUNT_SLACK = 1e-9
#: Columns of the per-sample record of the true state (see simulate_drag).
TRUTH_COLUMNS = ("time_s", "x_m", "slider_x_m", "mu_true", "mu_interface", "temperature_C", "contact_fraction",
                 "sigma0_Pa", "fx_true_N", "fz_true_N", "stuck")
#: DragTestSpec fields used only when a run is simulated (LoadedDrag.with_run_spec).
RUN_TIME_FIELDS = frozenset({
    "repeats", "sample_rate_Hz", "pre_roll_s", "post_roll_s", "cnc_acceleration_m_s2", "position_resolution_m",
    "table_resonance_Hz", "table_damping_ratio", "daq_cutoff_fraction", "daq_filter_order", "table_yaw_deg",
    "table_depth_m", "load_cell_noise_N", "moment_noise_N_m", "load_cell_offset_sd_N", "moment_offset_sd_N_m",
    "static_excess", "restick_excess", "restick_scatter", "fluctuation_rms", "fluctuation_reference_load_N",
    "fluctuation_length_m", "fluctuation_reference_speed_m_s", "ageing_time_s", "effusivity_rubber_W_s05_per_m2_K",
    "effusivity_concrete_W_s05_per_m2_K", "effusivity_granite_W_s05_per_m2_K", "camera_delay_s", "flash_heating",
    "steps_per_period", "warmup_length_m", "adhesion_mu", "adhesion_log10_peak_m_s", "adhesion_width_decades",
})
#: Nodes of the friction fluctuation per correlation length (an AR(1) discretisation
#: of the OU process, linearly interpolated between nodes).
FLUCTUATION_STEPS_PER_LENGTH = 8


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _is_whole(ratio: float) -> bool:
    return abs(ratio - round(ratio)) < 1e-6 * max(1.0, abs(ratio))


@dataclasses.dataclass(frozen=True)
class DragTestSpec:
    """The drag tests: tread block, true rubber, CNC, force table and campaign.

    Attributes
    ----------
    rubber : Prony
        The site's true compound at ``rubber_reference_C``
        (:func:`roadtex.site.instruments.rubber_rig.default_true_rubber`: the
        same block as in the hysteresis test).
    rubber_reference_C : float
        Temperature of the compound's master curve, 20 C (estimate: the rig's
        room temperature).
    rubber_Tg_C : float
        True glass transition for WLF, -25 C (estimate; treads are usually
        below -20 C, notes/friction.md; the thesis assumed 30 C).
    rubber_density_kg_m3 : float
        1150 (:data:`TREAD_DENSITY_KG_M3`).
    poisson_ratio : float
        0.5.
    compression_k : float
        Gent-Lindley factor, 0.6 (:data:`COMPRESSION_K`).
    block_length_m, block_width_m, block_thickness_m : float
        32 mm along the drag (thesis), 20 mm, 10 mm (as the hysteresis rig).
    face_crown_m : float
        Crown of the face, 0.7 mm (the rig's imprint law).
    dwell_s : float
        Time the block is pressed before the CNC starts, 5 s (estimate).
    concrete_displacements_m, paving_displacements_m : tuple of float
        1, 2, 3 mm and 2, 3 mm (thesis).
    speeds_m_min : tuple of float
        1..12 m/min (thesis).
    repeats : int
        Runs per displacement and speed, 1.
    scan_targets : ScanTargetsSpec
        Where the strips (and the drag lines) are.
    sample_rate_Hz : float
        Log rate, 1 kHz (estimate; the thesis does not state it).
    pre_roll_s, post_roll_s : float
        Logging with the CNC at rest before and after the drag, 0.2 s each.
    cnc_acceleration_m_s2 : float
        2 m/s^2 (estimate for a gantry CNC's feed moves).
    cnc_stiffness_N_m : float
        Drive and tool-holder compliance along x, 2e6 N/m (estimate).
    position_resolution_m : float
        CNC read-out step, 1 um (as the hysteresis rig).
    table_resonance_Hz, table_damping_ratio : float
        Table top with the sample on S-type load cells, 200 Hz and 0.1
        (estimates).
    daq_cutoff_fraction : float
        Anti-alias cut-off as a fraction of the log rate, 0.4.
    daq_filter_order : int
        Butterworth order, 4.
    table_yaw_deg : float
        Misalignment of the table's x axis from the drag line, 0.5 deg.
    table_depth_m : float
        Table centre below the sample surface, 60 mm (sample thickness, estimate).
    load_cell_noise_N, moment_noise_N_m : float
        White noise rms per channel, 1.5 N (as the hysteresis rig) and 0.02 N m.
    load_cell_offset_sd_N, moment_offset_sd_N_m : float
        Residual zero offsets after taring, per run and channel, 0.5 N and
        0.01 N m (estimates).
    static_excess : float
        ``mu_s - mu_k`` of the first stick after the dwell, 0.08 (estimate;
        the thesis's "slightly above").
    restick_excess : float
        Mean ``mu_s - mu_k`` of a re-stick, 0 (see the module docstring).
    restick_scatter : float
        Log-normal sigma of the per-event excess, 0.3 (estimate).
    fluctuation_rms : float
        Relative rms of the friction fluctuation at the reference load, 0.15
        (estimate: the thesis's large oscillation at 1 mm).
    fluctuation_reference_load_N : float
        150 N (about the block pressed 1 mm on the concrete).
    fluctuation_length_m : float
        Correlation length of the fluctuation, 0.5 mm (estimate: contact
        spots of tread rubber on concrete are tenths of a millimetre).
    fluctuation_reference_speed_m_s : float
        Feed of ``fluctuation_rms``, 1 m/min.
    ageing_time_s : float
        Cut-off time of the logarithmic ageing, 1 ms (estimate).
    ambient_C : float
        20 C.
    effusivity_rubber_W_s05_per_m2_K, effusivity_concrete_W_s05_per_m2_K : float
        700 and 1700 (notes/friction.md).
    effusivity_granite_W_s05_per_m2_K : float
        2400 (:data:`EFFUSIVITY_GRANITE_W_S05_PER_M2_K`).
    camera_delay_s : float
        From the CNC stopping to the thermal image, 1 s (estimate).
    flash_heating : bool
        False holds the rubber at ambient (for studies).
    true_step_m : float
        Resolution of the true surface for Persson, 0.02 mm; 1 mm must be a
        whole number of steps.
    contact_step_m : float
        Grid of the Winkler contact, 0.25 mm; 1 mm must be a whole number.
    persson : PerssonParams
        Numerics of the truth (``n_q=81, n_phi=16``: within 0.05 % of
        Persson's defaults on these spectra).
    table_step_decades : float
        Spacing of the ``log10(v aT)`` table, 0.5 (the spline reproduces a
        direct evaluation to better than 1e-5 here).
    max_rise_K : float
        Hottest contact the table covers above ambient, 60 K; hotter is
        clamped with a warning.
    steps_per_period : int
        Integration steps per natural period of the block, 30.
    min_psd_valid_fraction : float
        A footprint with less non-joint area takes its neighbour's PSD, 0.1.
    psd_mask_ramp_m : float
        The joint is masked out of a footprint's PSD with a raised-cosine
        ramp this wide, 2 mm: a sharp mask edge under the Hann window would
        leak a ``q^-2`` tail over the steeper texture spectrum and inflate
        ``mu`` (0 gives the binary mask of ``area_psd_radial``).
    warmup_deficit_K, warmup_length_m : float
        Cold rubber (the thesis's "rubber being cold and taking the first
        paving block to warm up"; effect ``rubber_warmup``): the tread starts
        every run ``warmup_deficit_K`` below ambient (the before frame shows
        it) and the deficit decays as ``exp(-s / warmup_length_m)`` with the
        sliding distance ``s`` (the contact layer heated by the friction
        work, which per unit distance does not depend on the feed). 0 K: no
        deficit.
    adhesion_mu, adhesion_log10_peak_m_s, adhesion_width_decades : float
        An adhesion contribution added to the hysteresis ``mu`` (effect
        ``adhesion``): ``adhesion_mu exp(-((log10(v aT) - peak) / width)^2 / 2)``,
        a Gaussian over the reduced speed in the manner of Grosch's (1963)
        adhesion master curves, its peak 1 mm/s and its width 1.5 decades
        (estimates). The real contact area, and with it the adhesive force,
        is proportional to the load (Persson), so the term does not depend
        on the pressure. 0: none (the default: hysteresis only).
    edge_drop_m : float
        Partial contact (effect ``partial_contact``): the block sits tilted
        about its width axis in the CNC's holder, its trailing edge (the
        rear, ``u = -L/2``) ``edge_drop_m`` further from the surface than
        its leading edge (negative: the leading edge stands back). The CNC
        still holds the face ``d`` below its first touch, so where the drop
        exceeds the displacement only the leading part of the face touches:
        less contact, less normal force at the same ``d``, a higher pressure
        and a hotter contact under the same face-average temperature, and
        the centre of pressure moved towards the touching edge. The imprints
        are taken on the rubber rig's own fixture and stay aligned. 0: the
        face parallel to the surface (the default).
    """

    rubber: Prony = dataclasses.field(default_factory=default_true_rubber)
    rubber_reference_C: float = 20.0
    rubber_Tg_C: float = -25.0
    rubber_density_kg_m3: float = TREAD_DENSITY_KG_M3
    poisson_ratio: float = 0.5
    compression_k: float = COMPRESSION_K
    block_length_m: float = RubberRigSpec.block_length_m
    block_width_m: float = RubberRigSpec.block_width_m
    block_thickness_m: float = RubberRigSpec.block_thickness_m
    face_crown_m: float = RubberRigSpec.contact_saturation_m
    dwell_s: float = 5.0
    concrete_displacements_m: tuple = CONCRETE_DISPLACEMENTS_M
    paving_displacements_m: tuple = PAVING_DISPLACEMENTS_M
    speeds_m_min: tuple = THESIS_SPEEDS_M_MIN
    repeats: int = 1
    scan_targets: ScanTargetsSpec = dataclasses.field(default_factory=ScanTargetsSpec)
    sample_rate_Hz: float = 1000.0
    pre_roll_s: float = 0.2
    post_roll_s: float = 0.2
    cnc_acceleration_m_s2: float = 2.0
    cnc_stiffness_N_m: float = 2.0e6
    position_resolution_m: float = 1.0e-6
    table_resonance_Hz: float = 200.0
    table_damping_ratio: float = 0.1
    daq_cutoff_fraction: float = 0.4
    daq_filter_order: int = 4
    table_yaw_deg: float = 0.5
    table_depth_m: float = 0.060
    load_cell_noise_N: float = 1.5
    moment_noise_N_m: float = 0.02
    load_cell_offset_sd_N: float = 0.5
    moment_offset_sd_N_m: float = 0.01
    static_excess: float = 0.08
    restick_excess: float = 0.0
    restick_scatter: float = 0.3
    fluctuation_rms: float = 0.15
    fluctuation_reference_load_N: float = 150.0
    fluctuation_length_m: float = 0.5e-3
    fluctuation_reference_speed_m_s: float = 1.0 / 60.0
    ageing_time_s: float = 1.0e-3
    ambient_C: float = 20.0
    effusivity_rubber_W_s05_per_m2_K: float = EFFUSIVITY_TREAD_RUBBER_W_S05_PER_M2_K
    effusivity_concrete_W_s05_per_m2_K: float = EFFUSIVITY_CONCRETE_W_S05_PER_M2_K
    effusivity_granite_W_s05_per_m2_K: float = EFFUSIVITY_GRANITE_W_S05_PER_M2_K
    camera_delay_s: float = 1.0
    flash_heating: bool = True
    true_step_m: float = 0.02e-3
    contact_step_m: float = 0.25e-3
    persson: PerssonParams = dataclasses.field(default_factory=lambda: PerssonParams(n_q=81, n_phi=16))
    table_step_decades: float = 0.5
    max_rise_K: float = 60.0
    steps_per_period: int = 30
    min_psd_valid_fraction: float = 0.1
    psd_mask_ramp_m: float = 2.0e-3
    warmup_deficit_K: float = 0.0
    warmup_length_m: float = 0.04
    adhesion_mu: float = 0.0
    adhesion_log10_peak_m_s: float = -3.0
    adhesion_width_decades: float = 1.5
    edge_drop_m: float = 0.0

    def __post_init__(self):
        if not isinstance(self.rubber, Prony):
            raise ValueError("drag test parameter rubber must be a Prony series")
        if not isinstance(self.persson, PerssonParams):
            raise ValueError("drag test parameter persson must be PerssonParams")
        if not isinstance(self.scan_targets, ScanTargetsSpec):
            raise ValueError("drag test parameter scan_targets must be a ScanTargetsSpec")
        positive = ("rubber_density_kg_m3", "block_length_m", "block_width_m", "block_thickness_m", "sample_rate_Hz",
                    "cnc_acceleration_m_s2", "cnc_stiffness_N_m", "table_resonance_Hz", "table_damping_ratio",
                    "daq_cutoff_fraction", "fluctuation_reference_load_N", "fluctuation_length_m",
                    "fluctuation_reference_speed_m_s", "ageing_time_s",
                    "effusivity_rubber_W_s05_per_m2_K",
                    "effusivity_concrete_W_s05_per_m2_K", "effusivity_granite_W_s05_per_m2_K", "true_step_m",
                    "contact_step_m", "table_step_decades", "max_rise_K", "warmup_length_m",
                    "adhesion_width_decades")
        for name in positive:
            v = getattr(self, name)
            if not (_is_number(v) and v > 0):
                raise ValueError(f"drag test parameter {name} must be a positive number, got {v!r}")
        non_negative = ("compression_k", "face_crown_m", "dwell_s", "pre_roll_s", "post_roll_s",
                        "position_resolution_m", "table_depth_m", "load_cell_noise_N", "moment_noise_N_m",
                        "load_cell_offset_sd_N", "moment_offset_sd_N_m", "static_excess", "restick_excess",
                        "restick_scatter", "fluctuation_rms", "camera_delay_s", "min_psd_valid_fraction",
                        "psd_mask_ramp_m", "warmup_deficit_K", "adhesion_mu")
        for name in non_negative:
            v = getattr(self, name)
            if not (_is_number(v) and v >= 0):
                raise ValueError(f"drag test parameter {name} must be a number >= 0, got {v!r}")
        for name in ("rubber_reference_C", "rubber_Tg_C", "ambient_C", "table_yaw_deg", "adhesion_log10_peak_m_s",
                     "edge_drop_m"):
            if not _is_number(getattr(self, name)):
                raise ValueError(f"drag test parameter {name} must be a finite number, got {getattr(self, name)!r}")
        if not 0 <= self.poisson_ratio <= 0.5:
            raise ValueError(f"drag test parameter poisson_ratio must lie in [0, 0.5], got {self.poisson_ratio!r}")
        if not self.daq_cutoff_fraction < 0.5:
            raise ValueError("drag test parameter daq_cutoff_fraction must be below 0.5 (Nyquist)")
        if not self.table_damping_ratio < 1:
            raise ValueError("drag test parameter table_damping_ratio must be below 1 (a resonance)")
        for name in ("repeats", "daq_filter_order", "steps_per_period"):
            v = getattr(self, name)
            if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= 1):
                raise ValueError(f"drag test parameter {name} must be an integer >= 1, got {v!r}")
        if not isinstance(self.flash_heating, bool):
            raise ValueError(f"drag test parameter flash_heating must be true or false, got {self.flash_heating!r}")
        for name in ("concrete_displacements_m", "paving_displacements_m", "speeds_m_min"):
            values = getattr(self, name)
            if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
                raise ValueError(f"drag test parameter {name} must be a list of numbers, got {values!r}")
            values = tuple(values)
            if any(not (_is_number(v) and v > 0) for v in values):
                raise ValueError(f"drag test parameter {name} must hold positive numbers, got {values!r}")
            object.__setattr__(self, name, tuple(float(v) for v in values))
        for d in self.concrete_displacements_m + self.paving_displacements_m:
            if d >= self.block_thickness_m:
                raise ValueError(f"a displacement of {d} m does not fit a {self.block_thickness_m} m block")
        for name in ("true_step_m", "contact_step_m"):
            step = getattr(self, name)
            if not _is_whole(DRAG_STEP_M / step) or not _is_whole(self.block_length_m / step):
                raise ValueError(f"drag test parameter {name} = {step} m must divide 1 mm and the block length")
        if self.rubber_Tg_C >= self.rubber_reference_C:
            raise ValueError("drag test parameter rubber_Tg_C must lie below rubber_reference_C (WLF)")
        if self.ambient_C <= self.rubber_Tg_C:
            raise ValueError("drag test parameter ambient_C must lie above rubber_Tg_C (WLF holds above Tg)")
        if self.ambient_C - self.warmup_deficit_K <= self.rubber_Tg_C:
            raise ValueError("drag test parameter warmup_deficit_K puts the cold rubber at or below rubber_Tg_C "
                             "(WLF holds above Tg)")

    @classmethod
    def from_config(cls, config: dict) -> DragTestSpec:
        """A spec from a mapping; missing keys keep the defaults.

        ``rubber`` may be a Prony mapping (:meth:`Prony.from_config`),
        ``persson`` a :class:`PerssonParams` mapping and ``scan_targets`` a
        :class:`ScanTargetsSpec` mapping.

        Raises
        ------
        ValueError
            Naming an unknown key or a bad value.
        """
        if not isinstance(config, dict):
            raise ValueError(f"drag test configuration must be a mapping, got {type(config).__name__}")
        fields = {f.name: f for f in dataclasses.fields(cls)}
        for key in config:
            if key not in fields:
                raise ValueError(f"unknown drag test parameter {key!r}; expected one of {sorted(fields)}")
        values = dict(config)
        if isinstance(values.get("rubber"), dict):
            values["rubber"] = Prony.from_config(values["rubber"])
        if isinstance(values.get("persson"), dict):
            values["persson"] = PerssonParams.from_config(values["persson"])
        if isinstance(values.get("scan_targets"), dict):
            values["scan_targets"] = ScanTargetsSpec.from_config(values["scan_targets"])
        for key, value in values.items():
            if fields[key].type == "float" and isinstance(value, int) and not isinstance(value, bool):
                values[key] = float(value)
            elif fields[key].type == "int" and isinstance(value, float) and value.is_integer():
                values[key] = int(value)
        return cls(**values)

    def noise_free(self) -> DragTestSpec:
        """The same tests without load-cell noise, offsets, re-stick excess and friction fluctuation.

        The static peak, the break-away and the table's ringing stay.
        """
        return dataclasses.replace(self, load_cell_noise_N=0.0, moment_noise_N_m=0.0, load_cell_offset_sd_N=0.0,
                                   moment_offset_sd_N_m=0.0, restick_excess=0.0, fluctuation_rms=0.0)

    @property
    def face_area_m2(self) -> float:
        return self.block_length_m * self.block_width_m

    @property
    def shape_factor(self) -> float:
        """Loaded over free area of the block, ``L W / (2 h (L + W))``."""
        L, W, h = self.block_length_m, self.block_width_m, self.block_thickness_m
        return L * W / (2.0 * h * (L + W))

    @property
    def compression_modulus_Pa(self) -> float:
        """``E_c = E(dwell) (1 + 2 k S^2)`` (Gent and Lindley 1959)."""
        E = float(self.rubber.relaxation_modulus(self.dwell_s))
        return E * (1.0 + 2.0 * self.compression_k * self.shape_factor ** 2)

    def log10_aT(self, T_C):
        """WLF shift of the true rubber from its reference temperature (universal constants, true Tg)."""
        Ts = self.rubber_Tg_C + WLF_TS_OFFSET_K
        return wlf_log10_aT(T_C, Ts) - wlf_log10_aT(self.rubber_reference_C, Ts)

    def adhesion(self, log10_v_red):
        """The adhesion term of the kinetic ``mu`` at ``log10(v aT)`` (v in m/s)."""
        u = (np.asarray(log10_v_red, dtype=np.float64) - self.adhesion_log10_peak_m_s) / self.adhesion_width_decades
        return self.adhesion_mu * np.exp(-0.5 * u * u)

    def cold(self, sliding_m):
        """The warm-up deficit of the rubber, K, after sliding ``sliding_m``."""
        s = np.clip(np.asarray(sliding_m, dtype=np.float64), 0.0, None)
        return self.warmup_deficit_K * np.exp(-s / self.warmup_length_m)


# ---------------------------------------------------------------------------
# drag lines and the run list
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class DragLine:
    """Where the block's centre runs on a surface.

    Attributes
    ----------
    surface : str
        ``"concrete"`` or ``"paving"``.
    section : str
        Section name.
    x_start_m, x_end_m : float
        First and last station of the block centre (a whole number of mm apart).
    y_m : float
        Lateral position of the line.
    counterface : str
        ``"concrete"`` or ``"granite"`` (thermal effusivity).
    strip : ScanTarget
        The scanned strip the line runs along.
    """

    surface: str
    section: str
    x_start_m: float
    x_end_m: float
    y_m: float
    counterface: str
    strip: ScanTarget

    @property
    def n_stations(self) -> int:
        return int(round((self.x_end_m - self.x_start_m) / DRAG_STEP_M)) + 1

    @property
    def x_station_m(self) -> np.ndarray:
        return self.x_start_m + np.arange(self.n_stations) * DRAG_STEP_M

    @property
    def length_m(self) -> float:
        return self.x_end_m - self.x_start_m


def _line_on(surface: str, section: Section, strip: ScanTarget, spec: DragTestSpec) -> DragLine:
    L, W = spec.block_length_m, spec.block_width_m
    if strip.width_m + _COUNT_SLACK < W or strip.length_m <= L:
        raise ValueError(f"the {surface} strip ({strip.length_m} m x {strip.width_m} m) is too small for a "
                         f"{L} m x {W} m block")
    n_steps = int(math.floor((strip.length_m - L) / DRAG_STEP_M + _COUNT_SLACK))
    x0 = strip.x0_m + 0.5 * L
    counterface = "granite" if section.surface_name in GRANITE_SURFACES else "concrete"
    return DragLine(surface, section.name, float(x0), float(x0 + n_steps * DRAG_STEP_M),
                    float(strip.y0_m + 0.5 * strip.width_m), counterface, strip)


def drag_lines(sections: dict[str, Section], spec: DragTestSpec) -> dict[str, DragLine]:
    """The drag lines on the concrete block and the paving (along the scan strips)."""
    targets = scan_targets(sections, spec.scan_targets)
    return {
        "concrete": _line_on("concrete", sections[targets["concrete_block"].section], targets["concrete_block"], spec),
        "paving": _line_on("paving", sections[targets["paving_joint"].section], targets["paving_joint"], spec),
    }


@dataclasses.dataclass(frozen=True)
class DragRun:
    """One drag test of the campaign.

    Attributes
    ----------
    index : int
        Position in :func:`drag_runs` (seeds the run, see :func:`run_rng`).
    run_id : str
        E.g. ``concrete_d1mm_v01mpm`` (``_r2`` appended when repeated).
    surface : str
    displacement_m, speed_m_min : float
    repeat : int
        1-based.
    file_name : str
        Path of the log relative to the campaign folder, ``force_table/<run_id>.csv``.
    """

    index: int
    run_id: str
    surface: str
    displacement_m: float
    speed_m_min: float
    repeat: int
    file_name: str


def _label(value: float) -> str:
    # 1 -> "1", 1.5 -> "1p5": file-name safe.
    if _is_whole(value):
        return str(int(round(value)))
    return f"{value:g}".replace(".", "p")


def drag_runs(spec: DragTestSpec) -> list[DragRun]:
    """All runs: concrete then paving, by displacement, speed and repeat."""
    runs = []
    for surface, displacements in (("concrete", spec.concrete_displacements_m),
                                   ("paving", spec.paving_displacements_m)):
        for d in displacements:
            for v in spec.speeds_m_min:
                for r in range(1, spec.repeats + 1):
                    speed = f"{int(round(v)):02d}" if _is_whole(v) else _label(v)
                    run_id = f"{surface}_d{_label(d * 1e3)}mm_v{speed}mpm" + (f"_r{r}" if spec.repeats > 1 else "")
                    runs.append(DragRun(len(runs), run_id, surface, d, v, r, f"force_table/{run_id}.csv"))
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ValueError("drag test displacements or speeds repeat: run ids are not unique")
    return runs


def run_rng(seed: int, run: DragRun) -> np.random.Generator:
    """The generator of one run: child ``run.index`` of ``SeedSequence(seed)``."""
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(run.index,)))


# ---------------------------------------------------------------------------
# surface: true texture spectra and the form under the footprint
# ---------------------------------------------------------------------------


class _RadialPSD:
    """:func:`roadtex.surface.psd.area_psd_radial` for many windows of one shape.

    Same as ``area_psd_radial(z, dx, dy, window="hann", spacing="log",
    detrend="mean")`` with NaN where ``weight`` is 0 (for a 0/1 weight), but
    with the wavevector bins computed once and a real FFT (each half-plane
    pixel but the self-conjugate columns stands for two). A weight between 0
    and 1 apodises the mask: it multiplies the taper, enters the weighted mean
    and the power correction as the binary mask does.
    """

    def __init__(self, nx: int, ny: int, dx: float, dy: float):
        self.nx, self.ny, self.dx, self.dy = nx, ny, dx, dy
        self.taper = np.outer(signal.get_window("hann", nx), signal.get_window("hann", ny))
        qx = 2.0 * np.pi * np.fft.fftfreq(nx, dx)
        qy = 2.0 * np.pi * np.fft.rfftfreq(ny, dy)
        qabs = np.hypot(qx[:, None], qy[None, :])
        weight = np.full(qy.size, 2.0)
        weight[0] = 1.0
        if ny % 2 == 0:
            weight[-1] = 1.0
        weight = np.broadcast_to(weight, qabs.shape)
        q_max = np.pi * min(1.0 / dx, 1.0 / dy)
        dq = min(2.0 * np.pi / (nx * dx), 2.0 * np.pi / (ny * dy))
        # The bins of area_psd_radial's log spacing.
        count = int(np.ceil(np.log10(q_max / dq) * DEFAULT_LOG_BINS_PER_DECADE))
        edges = np.geomspace(0.5 * dq, q_max, count + 1)
        sel = (qabs > edges[0]) & (qabs <= edges[-1]) & (qabs > 0)
        self.sel = sel
        self.idx = np.searchsorted(edges, qabs[sel], side="left") - 1
        self.w = weight[sel]
        self.nb = edges.size - 1
        counts = np.bincount(self.idx, weights=self.w, minlength=self.nb)
        sum_q = np.bincount(self.idx, weights=self.w * qabs[sel], minlength=self.nb)
        self.nonempty = counts > 0
        self.counts = counts[self.nonempty]
        self.q_radpm = sum_q[self.nonempty] / self.counts

    def __call__(self, z: np.ndarray, weight: np.ndarray) -> np.ndarray:
        z = np.asarray(z, dtype=np.float64)
        weight = np.asarray(weight, dtype=np.float64)
        valid = weight > 0
        resid = np.where(valid, z - np.average(z, weights=weight), 0.0)
        taper = self.taper * weight
        power = np.mean(taper ** 2)
        F = sp_fft.rfft2(resid * taper, workers=-1)
        C_map = self.dx * self.dy * (F.real ** 2 + F.imag ** 2) / (self.nx * self.ny * power * (2.0 * np.pi) ** 2)
        sum_C = np.bincount(self.idx, weights=C_map[self.sel] * self.w, minlength=self.nb)
        return sum_C[self.nonempty] / self.counts


def _mask_weight(valid: np.ndarray, step_m: float, ramp_m: float) -> np.ndarray:
    """0 outside ``valid``, rising as a raised cosine over ``ramp_m`` from its edge to 1."""
    if ramp_m <= 0 or valid.all():
        return valid.astype(np.float64)
    distance_m = ndimage.distance_transform_edt(valid) * step_m
    return np.where(distance_m >= ramp_m, 1.0, 0.5 * (1.0 - np.cos(np.pi * distance_m / ramp_m))) * valid


def _face_gap_m(spec: DragTestSpec, u_m: np.ndarray, v_m: np.ndarray) -> np.ndarray:
    """Crown of the face, gap behind its centre ``-s ln(1 - rho)`` (module docstring), plus the tilt of
    ``edge_drop_m`` (rising towards the trailing edge; a constant part is taken up by the first touch)."""
    rho = np.maximum(np.abs(2.0 * u_m[:, None] / spec.block_length_m),
                     np.abs(2.0 * v_m[None, :] / spec.block_width_m)) ** 2
    tilt = -spec.edge_drop_m * u_m[:, None] / spec.block_length_m
    return -spec.face_crown_m * np.log1p(-rho) + tilt


@dataclasses.dataclass(frozen=True, eq=False)
class DragSurface:
    """True texture spectra and the form of a surface along its drag line.

    Build with :meth:`prepare` (the expensive part: the true surface at
    ``true_step_m`` and one PSD per 1 mm station), then :meth:`loaded` for
    each displacement.

    Attributes
    ----------
    line : DragLine
    spec : DragTestSpec
    q_radpm : ndarray
        Wavevectors of the footprint PSDs, rad/m.
    C_m4 : ndarray, shape (n_stations, n_q)
        PSD of the true texture under the footprint at each station.
    psd_valid_fraction : ndarray
        Non-joint share of each footprint.
    z_form_m : ndarray
        The form on the contact grid, rows along x.
    u_m, v_m : ndarray
        Offsets of those cells from the block centre.
    """

    line: DragLine
    spec: DragTestSpec
    q_radpm: np.ndarray
    C_m4: np.ndarray
    psd_valid_fraction: np.ndarray
    z_form_m: np.ndarray
    u_m: np.ndarray
    v_m: np.ndarray

    @property
    def x_station_m(self) -> np.ndarray:
        return self.line.x_station_m

    @property
    def face_gap_m(self) -> np.ndarray:
        """Crown and tilt of the face on the contact grid of one footprint (from the spec: a surface
        given another spec's tilt takes it; the grid is the prepared block's, so a spec with another
        block is refused)."""
        cs = self.spec.contact_step_m
        if (abs(self.u_m.size * cs - self.spec.block_length_m) > 1e-9
                or abs(self.v_m.size * cs - self.spec.block_width_m) > 1e-9):
            raise ValueError("the spec's block or contact step differs from the prepared surface's: prepare it again")
        return _face_gap_m(self.spec, self.u_m, self.v_m)

    @classmethod
    def prepare(cls, section: Section, line: DragLine, spec: DragTestSpec) -> DragSurface:
        """Evaluate the true surface along the line and the PSD at every station."""
        if section.name != line.section:
            raise ValueError(f"the line belongs to section {line.section!r}, not {section.name!r}")
        L, W = spec.block_length_m, spec.block_width_m
        form_step = 0.5 * L  # keeps waves of at least the block length: the form it bears on
        n_st = line.n_stations

        # Form on the contact grid (cell centres).
        cs = spec.contact_step_m
        per_mm, nu, nv = int(round(DRAG_STEP_M / cs)), int(round(L / cs)), int(round(W / cs))
        u = (np.arange(nu) + 0.5) * cs - 0.5 * L
        v = (np.arange(nv) + 0.5) * cs - 0.5 * W
        xc = line.x_start_m + np.arange((n_st - 1) * per_mm + nu) * cs + u[0]
        yc = line.y_m + v
        xx, yy = np.meshgrid(xc, yc, indexing="ij")
        z_form = section.evaluate(xx, yy, form_step, sampler=GridSampler(xc, yc))[0]

        # True texture (surface minus form) and labels on the fine grid, in chunks of rows.
        ts = spec.true_step_m
        r, nwx, nwy = int(round(DRAG_STEP_M / ts)), int(round(L / ts)), int(round(W / ts))
        xf = line.x_start_m - 0.5 * L + (np.arange((n_st - 1) * r + nwx) + 0.5) * ts
        yf = line.y_m - 0.5 * W + (np.arange(nwy) + 0.5) * ts
        texture = np.empty((xf.size, yf.size), dtype=np.float32)
        valid = np.empty((xf.size, yf.size), dtype=bool)
        rows = max(1, _CHUNK_POINTS // yf.size)
        for i0 in range(0, xf.size, rows):
            xs = xf[i0:i0 + rows]
            sampler = GridSampler(xs, yf)
            gx, gy = np.meshgrid(xs, yf, indexing="ij")
            fine, labels = section.evaluate(gx, gy, ts, sampler=sampler)
            form = section.evaluate(gx, gy, form_step, sampler=sampler)[0]
            texture[i0:i0 + rows] = fine - form
            valid[i0:i0 + rows] = labels != JOINT

        weight = _mask_weight(valid, ts, spec.psd_mask_ramp_m)
        psd = _RadialPSD(nwx, nwy, ts, ts)
        C = np.full((n_st, psd.q_radpm.size), np.nan)
        frac = np.empty(n_st)
        for i in range(n_st):
            rows_i = slice(i * r, i * r + nwx)
            frac[i] = valid[rows_i].mean()
            if frac[i] >= spec.min_psd_valid_fraction and np.any(weight[rows_i] > 0):
                C[i] = psd(texture[rows_i], weight[rows_i])
        good = np.flatnonzero(np.isfinite(C[:, 0]))
        if good.size == 0:
            raise ValueError(f"no footprint on {line.section} has enough non-joint area for a PSD")
        # A footprint almost all joint borrows its nearest neighbour's texture statistics.
        nearest = good[np.argmin(np.abs(np.arange(n_st)[:, None] - good[None, :]), axis=1)]
        C = C[nearest]
        # validate_psd needs C > 0 (log-log interpolation); a masked bin can round to 0.
        floor = 1e-12 * np.max(C, axis=1, keepdims=True)
        C = np.maximum(C, floor)
        return cls(line, spec, psd.q_radpm, C, frac, z_form, u, v)

    def loaded(self, displacement_m: float) -> LoadedDrag:
        """Contact, normal force and the friction table at a vertical displacement."""
        return LoadedDrag.build(self, displacement_m)


@dataclasses.dataclass(frozen=True, eq=False)
class LoadedDrag:
    """A surface with the block pressed ``displacement_m``: per-station contact and friction.

    Attributes
    ----------
    surface : DragSurface
    displacement_m : float
    contact_fraction : ndarray
        Share of the face in contact at each station.
    fz_N : ndarray
        Normal force at each station.
    sigma0_Pa : ndarray
        Mean pressure on the contact, ``fz / (fraction * A)``.
    cp_u_m, cp_v_m, cp_z_m : ndarray
        Centre of pressure: offsets from the block centre and surface height.
    log10_v_red : ndarray
        Nodes of the friction table, ``log10(v aT)`` with v in m/s.
    mu_table : ndarray, shape (n_stations, n_v)
        Persson's ``mu`` at each station and node.
    stiffness_N_m, damping_N_s_m, mass_kg, natural_frequency_Hz : float
        The 1-DOF block on the drive.
    """

    surface: DragSurface
    displacement_m: float
    contact_fraction: np.ndarray
    fz_N: np.ndarray
    sigma0_Pa: np.ndarray
    cp_u_m: np.ndarray
    cp_v_m: np.ndarray
    cp_z_m: np.ndarray
    log10_v_red: np.ndarray
    mu_table: np.ndarray
    stiffness_N_m: float
    damping_N_s_m: float
    mass_kg: float
    natural_frequency_Hz: float
    _spline: interpolate.CubicSpline = dataclasses.field(repr=False)

    @property
    def spec(self) -> DragTestSpec:
        return self.surface.spec

    @property
    def line(self) -> DragLine:
        return self.surface.line

    @property
    def x_station_m(self) -> np.ndarray:
        return self.surface.x_station_m

    @classmethod
    def build(cls, surface: DragSurface, displacement_m: float) -> LoadedDrag:
        spec, line = surface.spec, surface.line
        d = float(displacement_m)
        if not (_is_number(d) and 0 < d < spec.block_thickness_m):
            raise ValueError(f"displacement_m must lie in (0, {spec.block_thickness_m}) m, got {displacement_m!r}")
        cs = spec.contact_step_m
        per_mm, nu = int(round(DRAG_STEP_M / cs)), surface.u_m.size
        nv = surface.v_m.size
        windows = np.lib.stride_tricks.sliding_window_view(surface.z_form_m, (nu, nv))[::per_mm, 0]
        g = windows - surface.face_gap_m
        # The CNC holds the face d below its first touch at each station.
        delta = g - (g.max(axis=(1, 2)) - d)[:, None, None]
        press = np.clip(delta, 0.0, None)
        cell = cs * cs
        winkler = press.sum(axis=(1, 2)) * cell  # int delta_+ dA, m^3
        fraction = (delta > 0).mean(axis=(1, 2))
        Ec = spec.compression_modulus_Pa
        fz = Ec / spec.block_thickness_m * winkler
        sigma0 = fz / (fraction * spec.face_area_m2)
        weight = press.sum(axis=(1, 2))
        cp_u = (press.sum(axis=2) @ surface.u_m) / weight
        cp_v = (press.sum(axis=1) @ surface.v_m) / weight
        cp_z = (press * windows).sum(axis=(1, 2)) / weight

        lv, mu, spline = _friction_table(surface, sigma0)
        k, c, m, f_n = _block_dynamics(spec, d, float(fraction.mean()))
        return cls(surface, d, fraction, fz, sigma0, cp_u, cp_v, cp_z, lv, mu, k, c, m, f_n, spline)

    def at_pressure(self, factor: float) -> LoadedDrag:
        """The same contact with Persson's table at ``factor`` times every station's pressure (a model
        whose pressure is wrong by that factor; the diagnosis trials' estimate).

        A model only: its ``sigma0_Pa`` is no longer ``fz / (fraction A)``, so
        a run simulated with it would heat at the scaled pressure; the
        measured world is built with :meth:`build`.
        """
        if not (_is_number(factor) and factor > 0):
            raise ValueError(f"a pressure factor must be a positive number, got {factor!r}")
        sigma0 = self.sigma0_Pa * float(factor)
        lv, mu, spline = _friction_table(self.surface, sigma0)
        return dataclasses.replace(self, sigma0_Pa=sigma0, log10_v_red=lv, mu_table=mu, _spline=spline)

    def with_run_spec(self, spec: DragTestSpec) -> LoadedDrag:
        """The same contact and friction table, simulated with another spec's run-time parameters.

        Raises
        ------
        ValueError
            If ``spec`` differs in a parameter the contact, the table or the
            block dynamics were built from.
        """
        changed = [f.name for f in dataclasses.fields(DragTestSpec)
                   if f.name not in RUN_TIME_FIELDS and getattr(spec, f.name) != getattr(self.spec, f.name)]
        if changed:
            raise ValueError(f"with_run_spec: {changed[0]!r} shapes the prepared surface; prepare it again")
        return dataclasses.replace(self, surface=dataclasses.replace(self.surface, spec=spec))

    def mu(self, x_m, log10_v_red) -> np.ndarray:
        """Persson's ``mu`` at block positions and ``log10(v aT)`` (clamped to the table)."""
        x = np.asarray(x_m, dtype=np.float64)
        lv = np.clip(np.asarray(log10_v_red, dtype=np.float64), self.log10_v_red[0], self.log10_v_red[-1])
        x, lv = np.broadcast_arrays(x, lv)
        pos = np.clip((x - self.line.x_start_m) / DRAG_STEP_M, 0.0, self.line.n_stations - 1)
        i0 = np.minimum(np.floor(pos).astype(np.int64), self.line.n_stations - 2) if self.line.n_stations > 1 \
            else np.zeros(pos.shape, dtype=np.int64)
        w = pos - i0
        c = self._spline.c  # (4, n_v - 1, n_stations)
        nodes = self.log10_v_red
        k = np.clip(np.searchsorted(nodes, lv, side="right") - 1, 0, nodes.size - 2)
        t = lv - nodes[k]

        def at(i):
            return ((c[0, k, i] * t + c[1, k, i]) * t + c[2, k, i]) * t + c[3, k, i]

        if self.line.n_stations == 1:
            return np.exp(at(i0))
        return np.exp((1.0 - w) * at(i0) + w * at(i0 + 1))

    def at_stations(self, values: np.ndarray, x_m) -> np.ndarray:
        """Linear interpolation of a per-station array at block positions (clamped)."""
        return np.interp(x_m, self.x_station_m, values)


def _friction_table(surface: DragSurface, sigma0_Pa: np.ndarray):
    """Persson's ``mu`` per station over ``log10(v aT)``: the slowest feed at the hottest contact to the
    fastest feed at the coldest rubber (ambient less any warm-up deficit); nodes, table and spline."""
    spec, line = surface.spec, surface.line
    speeds = np.asarray(spec.speeds_m_min) * M_MIN_TO_M_S
    lo = math.log10(speeds.min()) + float(spec.log10_aT(spec.ambient_C + spec.max_rise_K))
    hi = math.log10(speeds.max()) + float(spec.log10_aT(spec.ambient_C - spec.warmup_deficit_K))
    step = spec.table_step_decades
    n_v = max(4, int(math.ceil((hi - lo) / step - _COUNT_SLACK)) + 1)
    lv = lo + np.arange(n_v) * step
    mu = np.empty((line.n_stations, n_v))
    for k in range(n_v):
        mu[:, k] = persson_friction_batch(surface.q_radpm, surface.C_m4, spec.rubber, 10.0 ** lv[k], sigma0_Pa,
                                          params=spec.persson)
    if not np.all(mu > 0):
        raise ValueError("Persson's mu came out non-positive: check the rubber and the texture")
    return lv, mu, interpolate.CubicSpline(lv, np.log(mu).T, axis=0)


def _block_dynamics(spec: DragTestSpec, d: float, mean_fraction: float) -> tuple[float, float, float, float]:
    """Stiffness, damping, modal mass and natural frequency of the block on the drive."""
    mass = SHEAR_MODE_MASS_FRACTION * spec.rubber_density_kg_m3 * spec.face_area_m2 * spec.block_thickness_m
    geometry = mean_fraction * spec.face_area_m2 / ((spec.block_thickness_m - d) * 2.0 * (1.0 + spec.poisson_ratio))

    def stiffness(omega):
        k_block = geometry * complex(spec.rubber.modulus(np.asarray([omega]))[0])
        return 1.0 / (1.0 / spec.cnc_stiffness_N_m + 1.0 / k_block)

    omega = math.sqrt(geometry * float(spec.rubber.relaxation_modulus(0.0)) / mass)
    for _ in range(_FREQUENCY_ITERATIONS):
        omega = math.sqrt(stiffness(omega).real / mass)
    k = stiffness(omega)
    return float(k.real), float(k.imag / omega), float(mass), float(omega / (2.0 * math.pi))


# ---------------------------------------------------------------------------
# one run
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True, eq=False)
class DragRunResult:
    """A simulated drag test.

    Attributes
    ----------
    log : pandas.DataFrame
        What the force table logs (:data:`roadtex.friction.force_table.LOG_COLUMNS`).
    truth : pandas.DataFrame
        The true state per log sample (:data:`TRUTH_COLUMNS`): CNC and block
        positions, Persson's kinetic ``mu_true`` and the fluctuating
        ``mu_interface`` actually applied while sliding, contact temperature,
        contact fraction, nominal pressure, the interface forces before the
        table and DAQ, and whether the block sticks.
    T_before_C, T_after_C : float
        Face-average tread temperature before the run and at the thermal
        image after it.
    info : dict
        Run parameters and diagnostics.
    """

    log: pd.DataFrame
    truth: pd.DataFrame
    T_before_C: float
    T_after_C: float
    info: dict


def _cnc_motion(t: np.ndarray, t0: float, x0: float, length: float, v: float, a: float):
    """Position and speed of a trapezoidal feed move from ``x0`` starting at ``t0``."""
    if length <= 0:
        return np.full(t.shape, x0), np.zeros(t.shape), 0.0
    d_acc = v * v / (2.0 * a)
    if 2.0 * d_acc > length:  # too short to reach the feed: a triangular move
        v, d_acc = math.sqrt(a * length), 0.5 * length
    t_acc = v / a
    t_cruise = (length - 2.0 * d_acc) / v
    total = 2.0 * t_acc + t_cruise
    tau = np.clip(t - t0, 0.0, total)
    t_dec = tau - t_acc - t_cruise
    x = np.where(tau < t_acc, 0.5 * a * tau ** 2,
                 np.where(tau < t_acc + t_cruise, d_acc + v * (tau - t_acc),
                          length - 0.5 * a * np.clip(total - tau, 0.0, None) ** 2))
    speed = np.where(tau < t_acc, a * tau, np.where(tau < t_acc + t_cruise, v, np.clip(v - a * t_dec, 0.0, None)))
    speed = np.where((t - t0 <= 0) | (t - t0 >= total), 0.0, speed)
    return x0 + x, speed, total


def _ou_process(normals: np.ndarray, rho: float) -> np.ndarray:
    """Unit-variance AR(1) ``xi[j] = rho xi[j-1] + sqrt(1 - rho^2) n[j]`` with ``xi[0] = n[0]`` (stationary)."""
    gain = math.sqrt(1.0 - rho * rho)
    # lfilter's transposed direct form: y[0] = gain n[0] + zi, so this zi makes y[0] = n[0].
    out, _ = signal.lfilter([gain], [1.0, -rho], normals, zi=[(1.0 - gain) * normals[0]])
    return out


def _slide(X, Xd, Fk, FN, spec: DragTestSpec, k: float, c: float, m: float, dt: float, x0: float,
           rng: np.random.Generator):
    """Integrate the 1-DOF block (semi-implicit Euler); returns block position, interface force, stuck flags."""
    n = len(X)
    s, u = x0, 0.0
    stuck = True
    excess = spec.static_excess
    ss_scale = spec.restick_excess
    ss_sigma = spec.restick_scatter
    pos = [0.0] * n
    force = [0.0] * n
    flag = [False] * n
    events = 0
    for i in range(n):
        spring = k * (X[i] - s)
        if stuck:
            drive = spring + c * Xd[i]
            if abs(drive) <= Fk[i] + excess * FN[i]:
                pos[i], force[i], flag[i] = s, drive, True
                continue
            stuck = False
            u_dir = 1.0 if drive > 0 else -1.0
        else:
            u_dir = 1.0 if u > 0 else -1.0
        friction = u_dir * Fk[i]
        u_new = u + (spring + c * (Xd[i] - u) - friction) / m * dt
        if u_new * u_dir <= 0.0:
            # The block's velocity returned to zero: it sticks, with fresh contact spots.
            u_new = 0.0
            stuck = True
            events += 1
            if ss_scale > 0 and ss_sigma > 0:
                excess = ss_scale * math.exp(ss_sigma * float(rng.standard_normal()) - 0.5 * ss_sigma * ss_sigma)
            else:
                excess = ss_scale
        s += u_new * dt
        u = u_new
        pos[i], force[i], flag[i] = s, friction, stuck
    return np.asarray(pos), np.asarray(force), np.asarray(flag), events


def simulate_drag(loaded: LoadedDrag, speed_m_min: float, rng: np.random.Generator) -> DragRunResult:
    """One drag test: the force table's log, the true state and the tread temperatures.

    Parameters
    ----------
    loaded : LoadedDrag
        Surface and displacement (:meth:`DragSurface.loaded`).
    speed_m_min : float
        CNC feed, m/min (the thesis's unit).
    rng : numpy.random.Generator
        Offsets, noise and stick-slip (draw order in the module docstring).

    Returns
    -------
    DragRunResult
    """
    if not (_is_number(speed_m_min) and speed_m_min > 0):
        raise ValueError(f"speed_m_min must be a positive number, got {speed_m_min!r}")
    spec, line = loaded.spec, loaded.line
    V = float(speed_m_min) * M_MIN_TO_M_S
    rate = spec.sample_rate_Hz
    t0 = spec.pre_roll_s
    _, _, move_s = _cnc_motion(np.zeros(1), t0, line.x_start_m, line.length_m, V, spec.cnc_acceleration_m_s2)
    n_log = int(math.floor((t0 + move_s + spec.post_roll_s) * rate + _COUNT_SLACK)) + 1
    t = np.arange(n_log) / rate
    X, Xd, _ = _cnc_motion(t, t0, line.x_start_m, line.length_m, V, spec.cnc_acceleration_m_s2)
    k, c, m = loaded.stiffness_N_m, loaded.damping_N_s_m, loaded.mass_kg
    e_counter = (spec.effusivity_granite_W_s05_per_m2_K if line.counterface == "granite"
                 else spec.effusivity_concrete_W_s05_per_m2_K)

    # Kinetic mu, temperature and the quasi-static block position, solved together.
    t_on = np.clip(t - t0, 0.0, move_s)
    t_off = np.clip(t - t0 - move_s, 0.0, None)
    x_blk = X.copy()
    cold = spec.cold(X - line.x_start_m)
    T = spec.ambient_C - cold
    lv_feed = math.log10(V)
    # The table spans the slowest feed at the hottest contact to the fastest at the coldest rubber.
    fastest = loaded.log10_v_red[-1] - float(spec.log10_aT(spec.ambient_C - spec.warmup_deficit_K))
    slowest = loaded.log10_v_red[0] - float(spec.log10_aT(spec.ambient_C + spec.max_rise_K))
    if not slowest - 1e-9 <= lv_feed <= fastest + 1e-9:
        raise ValueError(f"a feed of {speed_m_min} m/min lies outside the friction table (speeds_m_min "
                         f"{min(spec.speeds_m_min)}-{max(spec.speeds_m_min)} m/min)")
    max_lv = float(spec.log10_aT(spec.ambient_C + spec.max_rise_K))
    def kinetic(T):
        lv = lv_feed + spec.log10_aT(np.minimum(T, spec.ambient_C + spec.max_rise_K))
        return loaded.mu(x_blk, lv) + spec.adhesion(lv)

    for _ in range(_THERMAL_ITERATIONS):
        mu = kinetic(T)
        fz = loaded.at_stations(loaded.fz_N, x_blk)
        x_blk = np.maximum(line.x_start_m, X - mu * fz / k)
        if not spec.flash_heating:
            continue
        sigma0 = loaded.at_stations(loaded.sigma0_Pa, x_blk)
        flux = mu * sigma0 * Xd  # W/m^2 on the contact
        energy = np.concatenate([[0.0], np.cumsum(0.5 * (flux[1:] + flux[:-1]) * np.diff(t))])
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_flux = np.where(t_on > 0, energy / np.maximum(t_on, 1e-300), 0.0)
        # flash_temperature_rise_K takes the flux as mu * sigma0 * v: pass the mean flux with
        # unit pressure and speed. Switching it off after the move is a superposition.
        rise = (flash_temperature_rise_K(mean_flux, 1.0, 1.0, t_on + t_off, spec.effusivity_rubber_W_s05_per_m2_K,
                                         e_counter)
                - flash_temperature_rise_K(mean_flux, 1.0, 1.0, t_off, spec.effusivity_rubber_W_s05_per_m2_K,
                                           e_counter))
        T = spec.ambient_C + rise - cold
    if float(spec.log10_aT(T.max())) < max_lv - 1e-12:
        warnings.warn(f"contact temperature {T.max():.1f} C exceeds the friction table's ambient + "
                      f"{spec.max_rise_K} K: mu is clamped there", UserWarning, stacklevel=2)
    mu = kinetic(T)
    fz = loaded.at_stations(loaded.fz_N, x_blk)
    sigma0 = loaded.at_stations(loaded.sigma0_Pa, x_blk)
    fraction = loaded.at_stations(loaded.contact_fraction, x_blk)

    # Block dynamics at an integer multiple of the log rate.
    omega_n = 2.0 * math.pi * loaded.natural_frequency_Hz
    over = max(1, int(math.ceil(spec.steps_per_period * omega_n / (2.0 * math.pi) / rate)))
    fs = rate * over
    n_int = (n_log - 1) * over + 1
    ti = np.arange(n_int) / fs
    Xi, Xdi, _ = _cnc_motion(ti, t0, line.x_start_m, line.length_m, V, spec.cnc_acceleration_m_s2)
    fz_i = np.interp(ti, t, fz)
    xb_i = np.interp(ti, t, x_blk)
    offsets = rng.standard_normal(6)
    noise = rng.standard_normal((n_log, 6))
    # Friction fluctuation: a unit OU process in block position, scaled by the load.
    fluct_step = FLUCTUATION_STEPS_PER_LENGTH
    dx_f = spec.fluctuation_length_m / fluct_step
    x_f = line.x_start_m + np.arange(int(math.ceil(line.length_m / dx_f)) + 2) * dx_f
    xi = _ou_process(rng.standard_normal(x_f.size), math.exp(-1.0 / fluct_step))
    ageing = (math.log1p(spec.fluctuation_length_m / (V * spec.ageing_time_s))
              / math.log1p(spec.fluctuation_length_m / (spec.fluctuation_reference_speed_m_s * spec.ageing_time_s)))
    amp = spec.fluctuation_rms * ageing * np.sqrt(spec.fluctuation_reference_load_N / np.maximum(fz, 1e-9))
    mu_iface = mu * np.clip(1.0 + amp * np.interp(x_blk, x_f, xi), 0.0, None)
    mu_ii = np.interp(ti, t, mu_iface)
    pos, fx_i, stuck_i, events = _slide(Xi.tolist(), Xdi.tolist(), (mu_ii * fz_i).tolist(), fz_i.tolist(),
                                        spec, k, c, m, 1.0 / fs, line.x_start_m, rng)

    # Forces and moments on the table (z up: the block pushes down with fz).
    x_cp = pos + loaded.at_stations(loaded.cp_u_m, xb_i)
    y_cp = line.y_m + loaded.at_stations(loaded.cp_v_m, xb_i)
    z_cp = loaded.at_stations(loaded.cp_z_m, xb_i)
    centre = (0.5 * (line.x_start_m + line.x_end_m), line.y_m,
              float(np.mean(loaded.cp_z_m)) - spec.table_depth_m)
    rx, ry, rz = x_cp - centre[0], y_cp - centre[1], z_cp - centre[2]
    Fz_up = -fz_i
    channels = np.vstack([fx_i, np.zeros(n_int), fz_i, ry * Fz_up, rz * fx_i - rx * Fz_up, -ry * fx_i])

    # Table top resonance, then the DAQ's anti-alias filter, then sampling.
    w_t = 2.0 * math.pi * spec.table_resonance_Hz
    b, a = signal.bilinear([w_t ** 2], [1.0, 2.0 * spec.table_damping_ratio * w_t, w_t ** 2], fs=fs)
    channels, _ = signal.lfilter(b, a, channels, axis=-1, zi=signal.lfilter_zi(b, a)[None, :] * channels[:, :1])
    sos = signal.butter(spec.daq_filter_order, spec.daq_cutoff_fraction * rate, fs=fs, output="sos")
    channels, _ = signal.sosfilt(sos, channels, axis=-1,
                                 zi=signal.sosfilt_zi(sos)[:, None, :] * channels[None, :, :1])
    sampled = channels[:, ::over]
    yaw = math.radians(spec.table_yaw_deg)
    cos_y, sin_y = math.cos(yaw), math.sin(yaw)

    def rotate(ax, ay):
        return cos_y * ax + sin_y * ay, -sin_y * ax + cos_y * ay

    fx_m, fy_m = rotate(sampled[0], sampled[1])
    mx_m, my_m = rotate(sampled[3], sampled[4])
    sd = np.array([spec.load_cell_noise_N] * 3 + [spec.moment_noise_N_m] * 3)
    off = offsets * np.array([spec.load_cell_offset_sd_N] * 3 + [spec.moment_offset_sd_N_m] * 3)
    values = np.vstack([fx_m, fy_m, sampled[2], mx_m, my_m, sampled[5]]).T + off + noise * sd
    step = spec.position_resolution_m
    x_read = np.round(X / step) * step if step > 0 else X
    log = pd.DataFrame({"time_s": t, "x_m": x_read, **{name: values[:, j] for j, name in enumerate(LOG_COLUMNS[2:])}},
                       columns=list(LOG_COLUMNS))

    truth = pd.DataFrame({
        "time_s": t, "x_m": X, "slider_x_m": pos[::over], "mu_true": mu, "mu_interface": mu_iface,
        "temperature_C": T,
        "contact_fraction": fraction, "sigma0_Pa": sigma0, "fx_true_N": fx_i[::over], "fz_true_N": fz,
        "stuck": stuck_i[::over],
    }, columns=list(TRUTH_COLUMNS))

    # Thermal image: face average (contact share of the face) camera_delay_s after the stop.
    moving = Xd > 0
    mean_fraction = float(fraction[moving].mean()) if moving.any() else float(fraction.mean())
    T_before = spec.ambient_C - float(spec.cold(0.0))
    T_after = spec.ambient_C - float(spec.cold(line.length_m))
    if spec.flash_heating and move_s > 0:
        total_flux = float(mean_flux[-1])  # the mean flux over the whole move (t_on = move_s at the end)
        rise_img = (flash_temperature_rise_K(total_flux, 1.0, 1.0, move_s + spec.camera_delay_s,
                                             spec.effusivity_rubber_W_s05_per_m2_K, e_counter)
                    - flash_temperature_rise_K(total_flux, 1.0, 1.0, spec.camera_delay_s,
                                               spec.effusivity_rubber_W_s05_per_m2_K, e_counter))
        T_after += mean_fraction * rise_img
    info = {
        "surface": line.surface, "section": line.section, "displacement_m": loaded.displacement_m,
        "speed_m_min": float(speed_m_min), "sample_rate_Hz": rate, "internal_rate_Hz": fs,
        "move_s": move_s, "stick_events": int(events), "stiffness_N_m": k, "damping_N_s_m": c, "mass_kg": m,
        "natural_frequency_Hz": loaded.natural_frequency_Hz, "mean_contact_fraction": mean_fraction,
        "max_temperature_C": float(T.max()),
    }
    return DragRunResult(log, truth, T_before, float(T_after), info)


def iter_drag_tests(sections: dict[str, Section], spec: DragTestSpec, seed: int, runs=None):
    """Simulate runs (default all of :func:`drag_runs`), sharing the per-surface work.

    Yields
    ------
    DragRun, DragRunResult
    """
    lines = drag_lines(sections, spec)
    surfaces: dict[str, DragSurface] = {}
    loads: dict[tuple[str, float], LoadedDrag] = {}
    for run in (drag_runs(spec) if runs is None else runs):
        if run.surface not in surfaces:
            line = lines[run.surface]
            surfaces[run.surface] = DragSurface.prepare(sections[line.section], line, spec)
        key = (run.surface, run.displacement_m)
        if key not in loads:
            loads[key] = surfaces[run.surface].loaded(run.displacement_m)
        yield run, simulate_drag(loads[key], run.speed_m_min, run_rng(seed, run))


# ---------------------------------------------------------------------------
# writers
# ---------------------------------------------------------------------------


def _atomic_write_text(path: Path, text: str) -> Path:
    return write_atomic(path, lambda fh: fh.write(text), binary=False)


def _csv_text(df: pd.DataFrame, columns, formats: dict) -> str:
    lines = [",".join(columns)]
    cols = []
    for name in columns:
        values = df[name].to_numpy()
        fmt = formats.get(name)
        if values.dtype == bool:
            cols.append(np.where(values, "1", "0"))
        else:
            cols.append(np.char.mod(fmt or "%.7g", values.astype(np.float64)))
    lines.extend(",".join(row) for row in zip(*cols))
    return "\n".join(lines) + "\n"


def write_force_log(df: pd.DataFrame, path) -> Path:
    """Write a log as ``force_table_csv`` (header row, the columns and precisions of
    :mod:`roadtex.friction.force_table`), atomically, mode 0666 less the umask."""
    missing = [c for c in LOG_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"log lacks column {missing[0]!r}")
    values = df[list(LOG_COLUMNS)].to_numpy(dtype=np.float64)
    if not np.all(np.isfinite(values)):
        raise ValueError("log values must be finite")
    return _atomic_write_text(Path(path), _csv_text(df, LOG_COLUMNS, COLUMN_FORMATS))


def write_drag_truth(df: pd.DataFrame, path) -> Path:
    """Write the per-sample true state (:data:`TRUTH_COLUMNS`) as CSV, 7 significant digits
    (``time_s`` and ``x_m`` as in the log, ``stuck`` as 0/1), atomically."""
    missing = [c for c in TRUTH_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"truth record lacks column {missing[0]!r}")
    formats = {"time_s": COLUMN_FORMATS["time_s"], "x_m": COLUMN_FORMATS["x_m"], "slider_x_m": COLUMN_FORMATS["x_m"]}
    return _atomic_write_text(Path(path), _csv_text(df, TRUTH_COLUMNS, formats))
