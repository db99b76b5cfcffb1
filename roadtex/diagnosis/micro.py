"""The micro diagnosis: tread-block drag tests against the friction estimate on scan position.

A case is one drag run (surface, displacement, speed): the force table's
``mu`` in 1 mm bins of the block position against the estimate at the same
positions (:func:`micro_cases`). Training and held-out cases are split by
speed (every other speed by default): a cause fitted at some feeds must
predict the others.

The estimate depends on the feed ``v`` and the rubber temperature ``T`` only
through the reduced speed ``v aT(T)``, so every candidate that changes the
rubber's temperature or its WLF shift is evaluated exactly, not linearised,
from one table per case: the estimate re-run with the master curve shifted
by ``delta`` decades of frequency on a grid of ``delta``
(:func:`shift_table`, :class:`ShiftTable`). The extended prediction of a case
is::

    mu(x) = s * (v aT / v_ref)^n * R(x; lambda_min) * mu_est(x; delta(x))
            + a * exp(-((log10(v aT(x)) - p) / w)^2 / 2)

with ``delta(x) = log10 aT(T(x); Tg) - log10 aT(T_est; Tg_model)`` (plus an
optional shift of the whole master curve) and ``R`` the sub-resolution
ratio. Its state (``s``, ``n``, ``Tg``, the warm-up length, ``a``, ``p``,
``lambda_min``, the edge drop of a tilted block and the master curve's
shift; :data:`BASE_STATE`) is carried in the case
(:func:`predict`); each candidate fits its own part with the rest held:

========================== ============================================== ==========================
candidate                  extension                                      parameter
========================== ============================================== ==========================
``baseline_refit``         the rubber's loss scaled and its log-log slope ``loss_scale`` (closed form),
                           changed (mis-calibration of a loss taken from  ``loss_slope`` (grid)
                           the loop's damping at 5-70 rad/s)
``flash_temperature``      WLF shift with a fitted glass transition: the  ``tg_C`` (grid + parabola)
                           error grows with the measured temperature
``rubber_warmup``          the rubber warms from the before frame's       ``warmup_length_mm``
                           temperature to the after frame's as            (log grid + parabola)
                           ``exp(-s / L)`` in the sliding distance ``s``
``adhesion``               a Grosch-like adhesion term over the reduced   ``adhesion_mu`` (closed form),
                           speed, added to the hysteresis estimate        peak ``p`` (grid)
``fine_texture``           the window spectra continued self-affinely     ``lambda_min_mm``
                           below the scanner's resolution with the        (log grid + parabola)
                           surface's tail (texture the laser cannot see)
``partial_contact``        the block tilted on the force table: the load  ``edge_drop_mm``
                           rests on less of the face than the imprint's   (grid + parabola)
                           area, so the contact's pressure and its rise
                           over the before frame are larger by the ratio
                           ``r`` of the aligned to the tilted contact
                           (:class:`~roadtex.friction.tilted_face.TiltedFace`)
========================== ============================================== ==========================

With a tilt the prediction takes the temperature ``(r - 1) (T_after -
T_before)`` hotter and the estimate at the pressure ``r sigma0`` (the record's pressure table: the
estimate's ratio at pressure factors). The pressure and sub-resolution ratios
are taken at the prediction's own shift (:class:`RatioTable`, computed when
first needed), so the extended estimate keeps its own sensitivity to the
temperature.

Nothing here knows the virtual bench: it reads the friction stage's
artefacts (docs/formats.md) and the friction library's estimator.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from roadtex.diagnosis.engine import Candidate, Case, _correlation_inflation, _scale, diagnose
from roadtex.diagnosis.signatures import parabola_vertex
from roadtex.friction.rubber import WLF_TS_OFFSET_K, ShiftedModulus, wlf_log10_aT
from roadtex.friction.tilted_face import TiltedFace

__all__ = ["Adhesion", "FineTexture", "FlashTemperature", "LossScale", "MicroRecord", "PartialContact", "RatioTable",
           "RubberWarmup", "ShiftTable", "cop_share",
           "extended_predictions", "micro_candidates", "micro_cases", "predict", "read_micro_extended",
           "read_micro_report", "run_micro_diagnosis", "shift_table", "training_speeds"]

#: The state of an unextended case (see :func:`predict`).
BASE_STATE = {"loss_scale": 1.0, "tg_C": None, "warmup_length_m": None, "adhesion_mu": 0.0,
              "adhesion_log10_peak_m_s": None, "adhesion_width_decades": None, "fine_lambda_m": None,
              "master_shift_decades": 0.0, "loss_slope": 0.0, "log10_reference_speed_m_s": 0.0,
              "edge_drop_m": None}
#: Label of a case's samples within the configured start region (warm-up, the thesis's first block).
START = "start"
REST = "rest"


@dataclasses.dataclass(frozen=True)
class ShiftTable:
    """The estimate of one case along x at shifts of the master curve.

    Attributes
    ----------
    delta : ndarray, shape (n,)
        Extra shift of the reduced frequency, decades (increasing, evenly spaced).
    mu : ndarray, shape (n, n_x)
        The estimate at each shift; ``delta = 0`` is the study's estimate.
    """

    delta: np.ndarray
    mu: np.ndarray

    def __post_init__(self):
        d = np.asarray(self.delta, dtype=np.float64)
        mu = np.asarray(self.mu, dtype=np.float64)
        if d.ndim != 1 or d.size < 2 or not np.all(np.diff(d) > 0):
            raise ValueError("a shift table needs at least two increasing shifts")
        if mu.ndim != 2 or mu.shape[0] != d.size:
            raise ValueError("a shift table needs one row of mu per shift")
        object.__setattr__(self, "delta", d)
        object.__setattr__(self, "mu", mu)

    def __call__(self, delta) -> np.ndarray:
        """The estimate at a shift per position (linear in ``log mu`` between nodes; clamped to the table)."""
        n_x = self.mu.shape[1]
        k, w = _bracket(self.delta, np.broadcast_to(np.asarray(delta, dtype=np.float64), (n_x,)))
        cols = np.arange(n_x)
        # log-linear where both ends are positive (mu changes by decades over a decade of shift), else linear.
        return _log_blend(self.mu[k, cols], self.mu[k + 1, cols], w)

    def clamped(self, delta) -> bool:
        """Whether any requested shift lies outside the table."""
        d = np.asarray(delta, dtype=np.float64)
        return bool(np.any(d < self.delta[0] - 1e-12) or np.any(d > self.delta[-1] + 1e-12))


class RatioTable:
    """A factor on the estimate along x at nodes of a parameter, at any shift of the master curve.

    The sub-resolution and pressure candidates multiply the estimate by the
    ratio of the estimate with their change (the spectra continued to a
    shortest wavelength, the pressure raised by a factor) to the estimate
    itself, both at the same shift of the master curve. The ratio depends on
    the shift: the rubber's loss weighs the added short waves or the deeper
    contact differently at each reduced speed (on the study's concrete the
    continuation to 0.018 mm multiplies the estimate by 3.5 one decade warm
    of the study's temperature, 2.8 at it and 2.7 one decade cold). Taken at
    the study's shift for every shift, the extended estimate would keep the
    unextended one's sensitivity to temperature, which is what the warm-up,
    Tg and tilt candidates fit.

    Parameters
    ----------
    zero : ShiftTable
        The ratio at the study's shift (0), one row per node; its ``delta``
        are the nodes (``log10`` of the parameter).
    shifts : array_like, optional
        The shifts (decades, increasing, 0 among them) the ratio is known at
        away from 0; log-linear between them, clamped to their ends.
    row : callable, optional
        ``row(k, j) -> ratio along x`` at node ``k`` and shift ``shifts[j]``,
        called once per pair when a prediction first needs it (a candidate
        that changes the temperature needs the two nodes its parameter lies
        between, at the shifts its temperatures span); ``zero`` gives the
        rows at shift 0. None: the ratio does not depend on the shift.
    """

    def __init__(self, zero: ShiftTable, shifts=None, row=None):
        self.zero, self.row, self.shifts = zero, row, None
        self._rows: dict[tuple[int, int], np.ndarray] = {}
        if row is not None:
            d = np.asarray(shifts, dtype=np.float64)
            at_zero = np.flatnonzero(np.isclose(d, 0.0, rtol=0.0, atol=1e-12))
            if d.ndim != 1 or d.size < 2 or not np.all(np.diff(d) > 0) or at_zero.size != 1:
                raise ValueError("a ratio table's shifts must be at least two increasing values with 0 among them")
            self.shifts, self._zero_index = d, int(at_zero[0])

    @property
    def delta(self) -> np.ndarray:
        """The parameter's nodes (``log10``), as a :class:`ShiftTable`'s ``delta``."""
        return self.zero.delta

    @property
    def evaluated(self) -> int:
        """How many (node, shift) rows away from shift 0 have been computed."""
        return len(self._rows)

    def clamped(self, value) -> bool:
        """Whether the parameter lies outside the nodes."""
        return self.zero.clamped(value)

    def _at(self, k: int, j: int) -> np.ndarray:
        if j == self._zero_index:
            return self.zero.mu[k]
        if (k, j) not in self._rows:
            row = np.asarray(self.row(k, j), dtype=np.float64)
            if row.shape != self.zero.mu.shape[1:]:
                raise ValueError(f"a ratio table's row has shape {row.shape}, expected {self.zero.mu.shape[1:]}")
            self._rows[(k, j)] = row
        return self._rows[(k, j)]

    def _node(self, k: int, d: np.ndarray) -> np.ndarray:
        """The ratio at node ``k`` at the shifts ``d`` (one per position)."""
        j, u = _bracket(self.shifts, d)
        lo, hi = np.empty(d.size), np.empty(d.size)
        for jj in np.unique(j):
            at = j == jj
            lo[at] = self._at(k, int(jj))[at]
            # A shift on a node needs no row above it.
            hi[at] = self._at(k, int(jj) + 1)[at] if np.any(u[at] > 0) else lo[at]
        return _log_blend(lo, hi, u)

    def __call__(self, value: float, delta=0.0) -> np.ndarray:
        """The ratio along x at the parameter ``value`` (``log10``, clamped to the nodes) and the shift
        ``delta`` (scalar or one per position, clamped to the shifts): log-linear in both."""
        n_x = self.zero.mu.shape[1]
        d = np.broadcast_to(np.asarray(delta, dtype=np.float64), (n_x,))
        if self.row is None or not np.any(np.abs(d) > 1e-12):
            return self.zero(value)
        ks, ws = _bracket(self.zero.delta, np.array([float(value)]))
        k, w = int(ks[0]), float(ws[0])
        a = self._node(k, d)
        b = self._node(k + 1, d) if w > 0 else a
        return _log_blend(a, b, np.full(n_x, w))


def _bracket(nodes: np.ndarray, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each value (clamped to the nodes) the lower node's index and the weight of the upper one."""
    v = np.clip(values, nodes[0], nodes[-1])
    k = np.clip(np.searchsorted(nodes, v, side="right") - 1, 0, nodes.size - 2)
    return k, (v - nodes[k]) / (nodes[k + 1] - nodes[k])


def _log_blend(a: np.ndarray, b: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``a`` to ``b`` at weights ``w``: log-linear where both are positive, else linear."""
    out = (1.0 - w) * a + w * b
    pos = (a > 0) & (b > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        out[pos] = np.exp((1.0 - w[pos]) * np.log(a[pos]) + w[pos] * np.log(b[pos]))
    return out


def shift_table(estimate, deltas) -> ShiftTable:
    """Evaluate ``estimate(rubber_shift)`` at each shift.

    Parameters
    ----------
    estimate : callable
        ``estimate(shift) -> mu along x`` for a master curve shifted by
        ``shift`` decades (a function of
        :class:`~roadtex.friction.rubber.ShiftedModulus`; see
        :func:`estimate_function`).
    deltas : sequence of float
    """
    deltas = np.asarray(deltas, dtype=np.float64)
    return ShiftTable(deltas, np.vstack([np.asarray(estimate(float(d)), dtype=np.float64) for d in deltas]))


def estimate_function(spectra, conditions: Mapping, params, rubber, extension=None):
    """``shift -> mu along the windows`` of the configured estimator at a measured condition.

    ``conditions`` holds ``speed_m_s``, ``sigma0_Pa`` and ``temperature_C``
    (an estimate's sidecar ``conditions``); ``params`` are the estimate's
    :class:`~roadtex.friction.estimate.EstimateParams` (one estimator),
    ``rubber`` its material at the reference temperature; ``extension`` an
    optional :class:`~roadtex.friction.psd_extension.PsdExtension` (the
    spectra continued below the scan's resolution). WLF warnings (below Tg)
    are the estimate's own and are not repeated here.
    """
    from roadtex.friction.estimate import estimate_from_spectra

    (estimator,) = params.estimators

    def run(shift: float) -> np.ndarray:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            est = estimate_from_spectra(spectra, conditions["speed_m_s"], conditions["sigma0_Pa"],
                                        conditions["temperature_C"], ShiftedModulus(rubber, shift), params,
                                        extension=extension)
        return est[f"mu_{estimator}"].to_numpy()

    return run


@dataclasses.dataclass
class MicroRecord:
    """One drag run and its estimate on the estimate's window positions.

    Attributes
    ----------
    surface : str
    displacement_mm, speed_m_min : float
    x_m : ndarray
        Window centres (block positions in the scan's frame).
    measured : ndarray
        The run's ``mu`` at ``x_m`` (NaN where not sliding).
    table : ShiftTable
        The estimate at shifts of the master curve (``delta = 0``: as estimated).
    T_estimate_C, T_before_C, T_after_C : float
        The estimate's rubber temperature and the thermal frames'.
    fine : RatioTable or None
        The ratio of the estimate with the PSD continued below the scan's
        resolution to the estimate, along x, at ``log10`` of the continued
        spectrum's shortest wavelength (m) on a grid
        (:class:`~roadtex.friction.psd_extension.PsdExtension`), at any shift
        of the master curve; None: the sub-resolution candidate is not
        evaluated. A :class:`ShiftTable` (the ratio at the study's shift) is
        taken as a ratio that does not depend on the shift.
    pressure : RatioTable or None
        The ratio of the estimate at ``10^p`` times its pressure to the
        estimate, along x, at ``p`` on a grid (decades), at any shift; with
        ``face`` the partial-contact candidate's inputs. None: not
        evaluated. A :class:`ShiftTable` as for ``fine``.
    face : TiltedFace or None
        The block face's contact law from the imprints.
    load_N : float or None
        The run's mean normal force in steady sliding (the estimate's
        conditions): the loads at several displacements bound the tilt.
    cop_share : float or None
        The runs' mean centre of pressure ahead of the block centre in
        steady sliding, over the block's half-length (the force table's
        moments; None without the table's origin): a tilt moves it towards
        the touching edge (:meth:`~roadtex.friction.tilted_face.TiltedFace.pressure_centre`).
    """

    surface: str
    displacement_mm: float
    speed_m_min: float
    x_m: np.ndarray
    measured: np.ndarray
    table: ShiftTable
    T_estimate_C: float
    T_before_C: float
    T_after_C: float
    fine: RatioTable | None = None
    pressure: RatioTable | None = None
    face: TiltedFace | None = None
    load_N: float | None = None
    cop_share: float | None = None

    def __post_init__(self):
        for name in ("fine", "pressure"):
            if isinstance(getattr(self, name), ShiftTable):
                setattr(self, name, RatioTable(getattr(self, name)))

    @property
    def case_id(self) -> str:
        return f"{self.surface}_d{self.displacement_mm:g}mm_v{self.speed_m_min:g}mpm"


def cop_share(offset_mm: float | None, block_length_m: float) -> float | None:
    """A run's centre-of-pressure offset (mm, ahead of the block centre) over the block's
    half-length, as :class:`MicroRecord` carries it; None for no offset (no table origin) or NaN."""
    if offset_mm is None or not math.isfinite(float(offset_mm)):
        return None
    return float(offset_mm) * 1e-3 / (0.5 * float(block_length_m))


def training_speeds(speeds, chosen=None) -> list[float]:
    """The training speeds: ``chosen``, or every other speed from the slowest (the rest are held out)."""
    speeds = sorted({float(v) for v in speeds})
    if chosen is None:
        return speeds[::2]
    chosen = sorted({float(v) for v in chosen})
    missing = [v for v in chosen if not any(math.isclose(v, s, rel_tol=1e-9) for s in speeds)]
    if missing:
        raise ValueError(f"diagnosis.micro.training_speeds_m_min {missing} are not speeds of the drag tests "
                         f"({speeds})")
    return chosen


def micro_cases(records: Sequence[MicroRecord], cfg: Mapping, model: Mapping) -> list[Case]:
    """The cases of the micro diagnosis.

    Parameters
    ----------
    records : sequence of MicroRecord
    cfg : mapping
        ``config["diagnosis"]["micro"]``.
    model : mapping
        ``tg_C`` and ``reference_temperature_C`` of the estimate's rubber.
    """
    train = training_speeds([r.speed_m_min for r in records], cfg.get("training_speeds_m_min"))
    start_m = float(cfg["start_region_mm"]) * 1e-3
    cases = []
    for r in records:
        x = np.asarray(r.x_m, dtype=np.float64)
        measured = np.asarray(r.measured, dtype=np.float64)
        sliding = x - x[0]
        labels = np.where(sliding < start_m, START, REST)
        meta = {"record": r, "x_m": x, "sliding_m": sliding, "speed_m_s": r.speed_m_min / 60.0,
                "model_tg_C": float(model["tg_C"]), "reference_C": float(model["reference_temperature_C"]),
                "state": dict(BASE_STATE), "surface": r.surface, "displacement_mm": r.displacement_mm,
                "speed_m_min": r.speed_m_min}
        training = any(math.isclose(r.speed_m_min, v, rel_tol=1e-9) for v in train)
        case = Case(r.case_id, training, float(np.median(np.diff(x))) if x.size > 1 else 1e-3, measured,
                    r.table(0.0), labels=labels, meta=meta)
        cases.append(case)
    return cases


def _log10_aT(T_C, tg_C: float, reference_C: float):
    Ts = tg_C + WLF_TS_OFFSET_K
    return wlf_log10_aT(T_C, Ts) - wlf_log10_aT(reference_C, Ts)


def _contact_ratio(case: Case, state: Mapping) -> float:
    """Aligned over tilted contact fraction of the case's block (1 without a tilt)."""
    e = state["edge_drop_m"]
    if e is None:
        return 1.0
    return case.meta["record"].face.pressure_ratio(case.meta["displacement_mm"] * 1e-3, e)


def _temperature(case: Case, state: Mapping) -> np.ndarray:
    r: MicroRecord = case.meta["record"]
    n = case.measured.size
    L = state["warmup_length_m"]
    if L is None:
        T = np.full(n, r.T_estimate_C)
    else:
        T = r.T_after_C - (r.T_after_C - r.T_before_C) * np.exp(-case.meta["sliding_m"] / L)
    if state["edge_drop_m"] is None:
        return T
    # The same face average over a smaller contact: the contact ran hotter than the frames' rise says, by
    # (r - 1) times that rise, whatever temperature the estimate took (with a cold start the frames'
    # difference also holds the recovered deficit: an approximation).
    return T + (_contact_ratio(case, state) - 1.0) * (r.T_after_C - r.T_before_C)


def _shifts(case: Case, state: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """The reduced-speed shift of the state's rubber at its temperatures, and the same relative to the
    estimate's (the shift table's axis), decades."""
    r: MicroRecord = case.meta["record"]
    tg_model, ref = case.meta["model_tg_C"], case.meta["reference_C"]
    tg = tg_model if state["tg_C"] is None else state["tg_C"]
    shift = _log10_aT(_temperature(case, state), tg, ref) + state["master_shift_decades"]
    return shift, shift - _log10_aT(r.T_estimate_C, tg_model, ref)


def _parts(case: Case, state: Mapping) -> tuple[np.ndarray, np.ndarray]:
    """The hysteresis estimate (before the loss scale) and the adhesion shape (per unit ``adhesion_mu``)."""
    r: MicroRecord = case.meta["record"]
    shift, table_shift = _shifts(case, state)
    hysteresis = r.table(table_shift)
    if state["loss_slope"]:
        # A loss modulus steeper or flatter by n in log-log multiplies the estimate by about (v aT)^n.
        log_red = math.log10(case.meta["speed_m_s"]) + shift
        hysteresis = hysteresis * 10.0 ** (state["loss_slope"] * (log_red - state["log10_reference_speed_m_s"]))
    if state["fine_lambda_m"] is not None:
        # The continuation's ratio at the same shift (RatioTable): the extended estimate's own temperature sensitivity.
        hysteresis = hysteresis * r.fine(math.log10(state["fine_lambda_m"]), table_shift)
    if state["edge_drop_m"] is not None:
        hysteresis = hysteresis * r.pressure(math.log10(_contact_ratio(case, state)), table_shift)
    peak = state["adhesion_log10_peak_m_s"]
    if peak is None:
        return hysteresis, np.zeros_like(hysteresis)
    u = (math.log10(case.meta["speed_m_s"]) + shift - peak) / state["adhesion_width_decades"]
    return hysteresis, np.exp(-0.5 * u * u)


def predict(case: Case, state: Mapping) -> np.ndarray:
    """The extended prediction of a case for an extension state (keys of :data:`BASE_STATE`)."""
    hysteresis, shape = _parts(case, state)
    return state["loss_scale"] * hysteresis + state["adhesion_mu"] * shape


def _usable(case: Case, pred: np.ndarray) -> np.ndarray:
    return np.isfinite(case.measured) & np.isfinite(pred)


def _sse(cases: Sequence[Case], states: Sequence[Mapping]) -> tuple[float, int]:
    total, n = 0.0, 0
    for c, s in zip(cases, states):
        p = predict(c, s)
        use = _usable(c, p)
        r = c.measured[use] - p[use]
        total += float(r @ r)
        n += int(use.sum())
    return total, n


def _grid_fit(cases: Sequence[Case], grid: np.ndarray, states_at, transform=None) -> dict:
    """Minimise the training sum of squares over a 1-D grid, refine by a parabola, standard error from
    its curvature (inflated for the residual's correlation).

    ``states_at(value)`` gives every case's state at a parameter value;
    ``transform`` maps grid values to the fitted parameter's own scale
    (the parabola is fitted in grid units).
    """
    sse = np.array([_sse(cases, states_at(v))[0] for v in grid])
    if not np.any(np.isfinite(sse)):
        raise ValueError("no grid value gives a finite prediction")
    k = int(np.nanargmin(sse))
    best, se, at_edge = float(grid[k]), float("nan"), k in (0, grid.size - 1)
    if not at_edge:
        x3 = grid[k - 1: k + 2]
        vertex, a = parabola_vertex(x3, sse[k - 1: k + 2])
        if a > 0:
            best = vertex
            sse_best, n = _sse(cases, states_at(best))
            # Var(theta) = s^2 / a for SSE ~ a (theta - theta0)^2 + const, with s^2 = SSE / (n - 1).
            var = sse_best / max(n - 1, 1) / a
            h = 0.5 * (x3[2] - x3[0])
            resid, slope = [], []
            for c, s_lo, s_hi, s0 in zip(cases, states_at(best - h / 2), states_at(best + h / 2), states_at(best)):
                p0, dp = predict(c, s0), (predict(c, s_hi) - predict(c, s_lo)) / h
                use = _usable(c, p0) & np.isfinite(dp)
                resid.append((c.measured - p0)[use])
                slope.append(dp[use])
            var *= _correlation_inflation(np.concatenate(resid), np.concatenate(slope))
            se = math.sqrt(max(var, 0.0))
    out = {"value": best, "se": se, "at_edge": at_edge}
    if transform is not None:
        out["value_native"] = transform(best)
        # A standard error beyond the searched range is no standard error: report it as unknown.
        ok = math.isfinite(se) and se < float(grid[-1] - grid[0])
        out["se_native"] = abs(transform(best + se) - transform(best)) if ok else float("nan")
    return out


def _pooled_parts(cases: Sequence[Case], change: Mapping) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Pooled over the cases at their state with ``change``: the measurement, the scaled hysteresis
    estimate, the adhesion shape (per unit ``adhesion_mu``) and the state's ``adhesion_mu``, where all
    are finite."""
    m, base, shape, mu_a = [], [], [], []
    for c in cases:
        state = {**c.meta["state"], **change}
        hysteresis, sh = _parts(c, state)
        b = state["loss_scale"] * hysteresis
        use = np.isfinite(c.measured) & np.isfinite(b) & np.isfinite(sh)
        m.append(c.measured[use])
        base.append(b[use])
        shape.append(sh[use])
        mu_a.append(np.full(int(use.sum()), state["adhesion_mu"]))
    if not m or sum(x.size for x in m) < 3:
        raise ValueError("too few samples to fit")
    return tuple(np.concatenate(x) for x in (m, base, shape, mu_a))


class _MicroCandidate(Candidate):
    """A candidate that edits the case's extension state; :meth:`update` carries it to later rounds."""

    def state_change(self, case: Case, params: Mapping) -> dict:  # pragma: no cover - interface
        raise NotImplementedError

    def _state(self, case, params) -> dict:
        """The case's extension state with this candidate's part set to ``params``."""
        return {**case.meta["state"], **self.state_change(case, params)}

    def _clamped(self, case, params) -> str | None:
        # The estimate is tabulated at master-curve shifts of a finite range; beyond it the table holds
        # its end value, so a prediction there is not the estimate's.
        _, d = _shifts(case, self._state(case, params))
        table = case.meta["record"].table
        if table.clamped(d):
            return (f"needs the estimate at master-curve shifts {float(np.min(d)):.2f}..{float(np.max(d)):.2f} "
                    f"decades (case {case.case_id}), beyond the table's {table.delta[0]:g}..{table.delta[-1]:g}: "
                    "not evaluated (widen diagnosis.micro.shift_range_decades)")
        return None

    def apply(self, case, params):
        # A held-out case the table does not cover is not judged on a clamped value: the engine
        # reports the candidate as not evaluated.
        why = self._clamped(case, params)
        if why is not None:
            raise ValueError(why)
        return predict(case, self._state(case, params))

    def update(self, case, params):
        state = self._state(case, params)
        return dataclasses.replace(case, predicted=predict(case, state), meta={**case.meta, "state": state})

    def check(self, cases, params):
        for c in cases:
            why = self._clamped(c, params)
            if why is not None:
                return why
        return self.own_check(cases, params)

    def own_check(self, cases, params) -> str | None:
        return None


class LossScale(_MicroCandidate):
    """Baseline re-fit of the rubber the estimate used: its master curve's level (the loss modulus
    scaled; the estimate is linear in ``E''`` at fixed penetration), its log-log slope (the
    estimate times ``(v aT / v_ref)^n``) and, when asked, its position (shifted in frequency):
    what a loss taken from a hysteresis loop at 5-70 rad/s leaves uncertain at the texture's
    frequencies. The scale in closed form at each slope and shift of a grid. The defaults are
    the configuration's (``loss_scale_range``, ``master_shift_range_decades``,
    ``loss_slope_range``, ``loss_slope_step``)."""

    name = "baseline_refit"
    signature = "residual in the span of the rubber's level and position: proportional to the estimate, " \
                "or following its speed dependence"

    def __init__(self, value_range=(0.05, 20.0), shift_range=(0.0, 0.0), shift_step=0.25,
                 slope_range=(-1.0, 1.0), slope_step=0.05):
        self.range = tuple(float(v) for v in value_range)
        self.shifts = np.arange(float(shift_range[0]), float(shift_range[1]) + 1e-9, float(shift_step))
        self.slopes = np.arange(float(slope_range[0]), float(slope_range[1]) + 1e-9, float(slope_step))
        for name, g in (("master-curve shifts", self.shifts), ("loss slopes", self.slopes)):
            if g.size < 1 or not np.any(np.isclose(g, 0.0)):
                raise ValueError(f"the baseline's {name} must include 0")
        self.slopes[np.isclose(self.slopes, 0.0)] = 0.0

    def _at(self, cases, shift, slope, ref):
        m, base, shape, mu_a = _pooled_parts(cases, {"master_shift_decades": float(shift), "loss_slope": float(slope),
                                                     "log10_reference_speed_m_s": ref})
        m, p = m - mu_a * shape, base
        g, se = _scale(m, p)
        r = m - g * p
        return g, se, float(r @ r)

    def fit(self, cases):
        # The slope pivots about the training runs' middle feed, so the scale stays the level there.
        ref = float(np.mean([math.log10(c.meta["speed_m_s"]) for c in cases]))
        grid = [(d, n) for d in self.shifts for n in self.slopes]
        fits = [self._at(cases, d, n, ref) for d, n in grid]
        k = int(np.argmin([f[2] for f in fits]))
        g, se, _ = fits[k]
        d, n = grid[k]
        s0 = cases[0].meta["state"]["loss_scale"]
        return {"loss_scale": g * s0, "loss_scale_se": se * s0, "master_shift_decades": float(d),
                "loss_slope": float(n), "log10_reference_speed_m_s": ref,
                "at_grid_edge": bool((self.shifts.size > 1 and d in (self.shifts[0], self.shifts[-1]))
                                     or (self.slopes.size > 1 and n in (self.slopes[0], self.slopes[-1])))}

    def state_change(self, case, params):
        return {k: params[k] for k in ("loss_scale", "master_shift_decades", "loss_slope",
                                       "log10_reference_speed_m_s")}

    def own_check(self, cases, params):
        lo, hi = self.range
        s = params["loss_scale"]
        return None if lo <= s <= hi else f"unphysical: loss_scale = {s:.3g} outside [{lo:g}, {hi:g}]"


class FlashTemperature(_MicroCandidate):
    """The rubber's glass transition differs from the model's: the WLF shift at the measured
    (flash) temperature is wrong by an amount that grows with the temperature's distance from the
    master curve's."""

    name = "flash_temperature"
    signature = "residual growing with the measured temperature rise across speeds and displacements"

    def __init__(self, tg_range_C=(-70.0, -15.0), step_K=2.5):
        self.grid = np.arange(float(tg_range_C[0]), float(tg_range_C[1]) + 1e-9, float(step_K))
        if self.grid.size < 3:
            raise ValueError("diagnosis.micro.tg_range_C must span at least two steps")

    def state_change(self, case, params):
        return {"tg_C": params["tg_C"]}

    def reach(self, cases, params):
        return [{"tg_C": float(self.grid[0])}, {"tg_C": float(self.grid[-1])}]

    def fit(self, cases):
        r = _grid_fit(cases, self.grid, lambda v: [{**c.meta["state"], "tg_C": float(v)} for c in cases])
        return {"tg_C": r["value"], "tg_C_se": r["se"], "at_grid_edge": r["at_edge"],
                "model_tg_C": cases[0].meta["model_tg_C"]}

    def own_check(self, cases, params):
        if params["at_grid_edge"]:
            return f"Tg = {params['tg_C']:.3g} C at the edge of the searched range: not identified"
        return None


class RubberWarmup(_MicroCandidate):
    """Cold rubber: the tread warms from the before frame's temperature to the after frame's over
    the first ``L`` of sliding (the thesis's first block), where the estimate used one temperature.

    One exponential carries both a cold start (decaying in sliding distance) and the flash rise
    (growing with time, the after frame's share of ``T_after - T_before``): with a large flash
    rise the fitted length mixes the two. The sliding distance counts from the first window
    centre, the drag's start on a scan cut to the drag line (as the campaign layout has it).
    """

    name = "rubber_warmup"
    signature = "residual at the start of every run, decaying with sliding distance, scaled by the frames' difference"
    region = START

    def __init__(self, length_range_mm=(2.0, 200.0), n_grid=25):
        lo, hi = (math.log(float(v) * 1e-3) for v in length_range_mm)
        self.grid = np.linspace(lo, hi, int(n_grid))

    def state_change(self, case, params):
        return {"warmup_length_m": params["warmup_length_mm"] * 1e-3}

    def reach(self, cases, params):
        # Both ends: which one changes the prediction most depends on the temperature the estimate took.
        return [{"warmup_length_mm": math.exp(float(v)) * 1e3} for v in (self.grid[0], self.grid[-1])]

    def fit(self, cases):
        r = _grid_fit(cases, self.grid,
                      lambda v: [{**c.meta["state"], "warmup_length_m": math.exp(v)} for c in cases],
                      transform=lambda v: math.exp(v) * 1e3)
        deficits = [c.meta["record"].T_after_C - c.meta["record"].T_before_C for c in cases]
        return {"warmup_length_mm": r["value_native"], "warmup_length_mm_se": r["se_native"],
                "at_grid_edge": r["at_edge"], "mean_frame_difference_K": float(np.mean(deficits))}

    def own_check(self, cases, params):
        if params["at_grid_edge"]:
            return f"warm-up length {params['warmup_length_mm']:.3g} mm at the edge of the searched range"
        return None


class Adhesion(_MicroCandidate):
    """An adhesion contribution on top of the hysteresis estimate: a Gaussian over the reduced speed
    (Grosch 1963), amplitude fitted in closed form at each peak of a grid."""

    name = "adhesion"
    signature = "additive residual independent of the texture pattern, varying with the reduced speed"

    def __init__(self, peak_range=(-5.0, -1.0), step_decades=0.25, width_decades=1.5, max_mu=2.0):
        self.grid = np.arange(float(peak_range[0]), float(peak_range[1]) + 1e-9, float(step_decades))
        self.width, self.max_mu = float(width_decades), float(max_mu)

    def state_change(self, case, params):
        return {"adhesion_mu": params["adhesion_mu"], "adhesion_log10_peak_m_s": params["log10_peak_speed_m_s"],
                "adhesion_width_decades": params["width_decades"]}

    def _amplitude(self, cases, peak):
        m, base, p, _ = _pooled_parts(cases, {"adhesion_log10_peak_m_s": float(peak),
                                              "adhesion_width_decades": self.width})
        m = m - base
        a, se = _scale(m, p)
        r = m - a * p
        return a, se, float(r @ r), float(np.mean(a * p))

    def fit(self, cases):
        if not cases or sum(np.isfinite(c.measured).sum() for c in cases) < 3:
            raise ValueError("too few samples to fit")
        fits = [self._amplitude(cases, peak) for peak in self.grid]
        k = int(np.argmin([f[2] for f in fits]))
        a, se, _, mean_term = fits[k]
        return {"adhesion_mu": a, "adhesion_mu_se": se, "log10_peak_speed_m_s": float(self.grid[k]),
                "width_decades": self.width, "mean_adhesion_mu": mean_term, "at_grid_edge": k in (0, self.grid.size - 1)}

    def own_check(self, cases, params):
        a = params["adhesion_mu"]
        if not 0 <= a <= self.max_mu:
            return f"unphysical: adhesion mu {a:.3g} outside [0, {self.max_mu:g}]"
        if params["at_grid_edge"]:
            # With the peak outside the data only the Gaussian's tail is fitted: an offset or a trend of any origin.
            return (f"adhesion peak 10^{params['log10_peak_speed_m_s']:.3g} m/s at the edge of the searched range: "
                    "not identified")
        return None


class FineTexture(_MicroCandidate):
    """Texture below the scanner's resolution: the spectra continued self-affinely down to a fitted
    shortest wavelength, by default with the surface's tail (level and Hurst exponent of the median
    window spectrum; :func:`roadtex.diagnosis.micro_records.fine_extension`), so every window gains
    nearly the same texture and the estimate's pattern along the run is not multiplied."""

    name = "fine_texture"
    signature = "estimate too low everywhere by nearly the same amount, more where the contact reaches the short waves"

    def state_change(self, case, params):
        return {"fine_lambda_m": params["lambda_min_mm"] * 1e-3}

    def reach(self, cases, params):
        tables = [c.meta["record"].fine for c in cases]
        if not tables or any(t is None for t in tables):
            return None
        return [{"lambda_min_mm": 10.0 ** float(v) * 1e3} for v in (tables[0].delta[0], tables[0].delta[-1])]

    def fit(self, cases):
        tables = [c.meta["record"].fine for c in cases]
        if any(t is None for t in tables):
            raise ValueError("the records carry no sub-resolution table")
        grid = tables[0].delta
        r = _grid_fit(cases, grid, lambda v: [{**c.meta["state"], "fine_lambda_m": 10.0 ** float(v)} for c in cases],
                      transform=lambda v: 10.0 ** v * 1e3)
        return {"lambda_min_mm": r["value_native"], "lambda_min_mm_se": r["se_native"], "at_grid_edge": r["at_edge"]}

    def own_check(self, cases, params):
        if params["at_grid_edge"]:
            return f"shortest wavelength {params['lambda_min_mm']:.3g} mm at the edge of the searched range"
        return None


class PartialContact(_MicroCandidate):
    """The tread block tilted on the force table: at small displacements only its leading (or trailing)
    part touches, so the load rests on less than the imprint's area (the estimate's pressure too low)
    and the same face-average temperature hides a hotter contact. One parameter, the edge drop, on a
    grid refined by a parabola; the contact law from the imprints
    (:class:`~roadtex.friction.tilted_face.TiltedFace`)."""

    name = "partial_contact"
    signature = "residual shrinking with the displacement, following the tilted face's lost contact share"

    def __init__(self, edge_drop_range_mm=(0.0, 5.0), step_mm=0.25, load_factor=1.5, load_slack_mm=0.5,
                 cop_factor=1.5, cop_slack_mm=0.25):
        lo, hi = (float(v) for v in edge_drop_range_mm)
        if not 0 <= lo < hi:
            raise ValueError("diagnosis.micro.partial_contact.edge_drop_range_mm must be two increasing lengths >= 0")
        if not float(step_mm) > 0:
            raise ValueError(f"diagnosis.micro.partial_contact.edge_drop_step_mm must be > 0, got {step_mm!r}")
        self.grid = np.arange(lo, hi + 1e-9, float(step_mm))
        if self.grid.size < 3:
            raise ValueError("diagnosis.micro.partial_contact.edge_drop_range_mm must span at least two steps")
        if not (float(load_factor) >= 1 and float(load_slack_mm) >= 0):
            raise ValueError("diagnosis.micro.partial_contact.load_check_factor must be >= 1 and "
                             "load_check_slack_mm >= 0")
        self.load_factor, self.load_slack_mm = float(load_factor), float(load_slack_mm)
        if not (float(cop_factor) >= 1 and float(cop_slack_mm) >= 0):
            raise ValueError("diagnosis.micro.partial_contact.cop_check_factor must be >= 1 and "
                             "cop_check_slack_mm >= 0")
        self.cop_factor, self.cop_slack_mm = float(cop_factor), float(cop_slack_mm)

    def cop_edge_drop_mm(self, cases) -> tuple[float | None, str]:
        """The signed edge drop the measured centres of pressure imply (least squares of each surface's
        mean offsets at its displacements against the face's law), the smallest in size over the
        surfaces (a surface's own form under the block moves the centre too), and what it was read from.
        None when no record carries a centre of pressure."""
        best, parts = None, []
        signed = np.concatenate([-self.grid[::-1], self.grid[self.grid > 0]])
        for surface in sorted({c.meta["surface"] for c in cases}):
            shares: dict = {}
            face = None
            for c in cases:
                r = c.meta["record"]
                if c.meta["surface"] == surface and r.cop_share is not None and math.isfinite(r.cop_share):
                    shares.setdefault(c.meta["displacement_mm"], []).append(float(r.cop_share))
                    face = r.face
            if not shares or face is None:
                continue
            d = sorted(shares)
            measured = np.array([np.mean(shares[k]) for k in d])
            sse = [float(np.sum((np.array([face.pressure_centre(k * 1e-3, e * 1e-3) for k in d]) - measured) ** 2))
                   for e in signed]
            e_cop = float(signed[int(np.argmin(sse))])
            parts.append(f"{surface} {e_cop:.3g} mm from {len(d)} displacements")
            best = e_cop if best is None or abs(e_cop) < abs(best) else best
        return best, "; ".join(parts)

    def load_bound_mm(self, cases) -> tuple[float | None, str]:
        """The edge drop the measured loads imply (least squares of the log load ratios between a surface's
        displacements against the face's law), the smallest over the surfaces (a rough surface's own form
        takes contact like a tilt, never gives it back), and what it was read from."""
        best, parts = None, []
        for surface in sorted({c.meta["surface"] for c in cases}):
            rows = [c for c in cases if c.meta["surface"] == surface and c.meta["record"].load_N is not None]
            loads: dict = {}
            for c in rows:
                loads.setdefault(c.meta["displacement_mm"], []).append(float(c.meta["record"].load_N))
            d = sorted(k for k, v in loads.items() if np.all(np.isfinite(v)) and np.mean(v) > 0)
            if len(d) < 2:
                continue
            measured = np.log([np.mean(loads[k]) for k in d])
            measured -= measured[0]
            face = rows[0].meta["record"].face
            sse = [float(np.sum((np.log(face.load_ratio(np.array(d) * 1e-3, e * 1e-3)) - measured) ** 2))
                   for e in self.grid]
            e_load = float(self.grid[int(np.argmin(sse))])
            parts.append(f"{surface} {e_load:.3g} mm from {len(d)} displacements")
            best = e_load if best is None else min(best, e_load)
        return best, "; ".join(parts)

    def state_change(self, case, params):
        return {"edge_drop_m": params["edge_drop_mm"] * 1e-3}

    def reach(self, cases, params):
        if any(c.meta["record"].face is None or c.meta["record"].pressure is None for c in cases):
            return None
        return [{"edge_drop_mm": float(self.grid[-1])}]

    def _clamped(self, case, params):
        why = super()._clamped(case, params)
        if why is None and case.meta["record"].pressure is not None:
            p = math.log10(_contact_ratio(case, self.state_change(case, params)))
            table = case.meta["record"].pressure
            if table.clamped(p):
                why = (f"needs the estimate at {10.0 ** p:.3g} times its pressure (case {case.case_id}), beyond the "
                       f"pressure table's {10.0 ** table.delta[-1]:.3g}: not evaluated (widen "
                       "diagnosis.micro.partial_contact.max_pressure_factor)")
        return why

    def fit(self, cases):
        if any(c.meta["record"].face is None or c.meta["record"].pressure is None for c in cases):
            raise ValueError("the records carry no contact law or pressure table")
        r = _grid_fit(cases, self.grid, lambda v: [{**c.meta["state"], "edge_drop_m": float(v) * 1e-3} for c in cases],
                      transform=lambda v: v)
        ratios = {c.meta["displacement_mm"]: _contact_ratio(c, {"edge_drop_m": r["value"] * 1e-3}) for c in cases}
        out = {"edge_drop_mm": r["value"], "edge_drop_mm_se": r["se_native"], "at_grid_edge": r["at_edge"],
               "contact_ratio": {f"{d:g}mm": v for d, v in sorted(ratios.items())}}
        e_cop, source = self.cop_edge_drop_mm(cases)
        if e_cop is not None:
            out.update(edge_drop_cop_mm=e_cop, edge_drop_cop_source=source, sign_from=None)
            # The friction residual gives the tilt's size; the centre of pressure, which edge touches, once
            # it is beyond what the block's shear under the friction and the table's offsets move it.
            if abs(e_cop) > self.cop_slack_mm:
                out.update(edge_drop_mm=math.copysign(r["value"], e_cop), sign_from="centre of pressure")
        return out

    def own_check(self, cases, params):
        size = abs(params["edge_drop_mm"])
        if params["at_grid_edge"]:
            if size <= self.grid[0] and self.grid[0] == 0:
                return "no tilt: the best edge drop is 0 (the aligned block)"
            return f"edge drop {size:.3g} mm at the edge of the searched range: not identified"
        e_cop = params.get("edge_drop_cop_mm")
        if e_cop is not None:
            allowed = self.cop_factor * abs(e_cop) + self.cop_slack_mm
            if size > allowed:
                return (f"the centres of pressure measured on the force table allow an edge drop of {abs(e_cop):.3g} "
                        f"mm ({params.get('edge_drop_cop_source')}; up to {allowed:.3g} mm), not {size:.3g} mm: "
                        "the block rests on more of its face than such a tilt leaves")
        bound, source = self.load_bound_mm(cases)
        if bound is None:
            return ("no surface has loads at two displacements: a tilt cannot be told from the estimate's own "
                    "trend with the displacement")
        allowed = self.load_factor * bound + self.load_slack_mm
        if size > allowed:
            return (f"the measured loads allow an edge drop of {bound:.3g} mm ({source}; up to {allowed:.3g} mm), "
                    f"not {size:.3g} mm: the residual's trend with the displacement is not a tilt")
        return None


def micro_candidates(cfg: Mapping, fine: bool = True, contact: bool = True) -> tuple[list[Candidate], Candidate]:
    """Named micro candidates and the baseline re-fit, from ``config["diagnosis"]["micro"]``.

    ``fine`` and ``contact`` include the sub-resolution and partial-contact
    candidates (their records carry the tables they need).

    Raises ValueError when the baseline's master-curve shifts leave the shift table.
    """
    lo, hi = (float(v) for v in cfg["shift_range_decades"])
    s_lo, s_hi = (float(v) for v in cfg["master_shift_range_decades"])
    if not lo <= s_lo <= s_hi <= hi:
        raise ValueError(f"diagnosis.micro.master_shift_range_decades {cfg['master_shift_range_decades']} must lie "
                         f"inside shift_range_decades {cfg['shift_range_decades']}")
    adh = cfg["adhesion"]
    named = [FlashTemperature(cfg["tg_range_C"], cfg["tg_step_K"]),
             RubberWarmup(cfg["warmup_length_range_mm"]),
             Adhesion(adh["peak_range_log10_m_s"], adh["peak_step_decades"], adh["width_decades"], adh["max_mu"])]
    if fine:
        named.append(FineTexture())
    if contact:
        pc = cfg["partial_contact"]
        named.append(PartialContact(pc["edge_drop_range_mm"], pc["edge_drop_step_mm"], pc["load_check_factor"],
                                    pc["load_check_slack_mm"], pc["cop_check_factor"], pc["cop_check_slack_mm"]))
    return named, LossScale(cfg["loss_scale_range"], cfg["master_shift_range_decades"], cfg["shift_step_decades"],
                            cfg["loss_slope_range"], cfg["loss_slope_step"])


def run_micro_diagnosis(records: Sequence[MicroRecord], cfg: Mapping, model: Mapping, *, z: float,
                        min_gain_pct: float, max_causes: int) -> tuple[dict, pd.DataFrame]:
    """Diagnose the drag tests: the report and :func:`extended_predictions` of every case.

    ``model``: ``tg_C``, ``reference_temperature_C``, ``estimator`` and
    ``rubber_model`` of the estimate.
    """
    cases = micro_cases(records, cfg, model)
    named, baseline = micro_candidates(cfg, fine=all(r.fine is not None for r in records),
                                       contact=all(r.pressure is not None and r.face is not None for r in records))
    result, final = diagnose(cases, named, baseline, z=z, min_gain_pct=min_gain_pct, max_causes=max_causes,
                             return_cases=True)
    held = [c for c in cases if not c.training]
    per_case = []
    for c0, c1 in zip(cases, final):
        per_case.append({"case": c0.case_id, "training": c0.training, "surface": c0.meta["surface"],
                         "displacement_mm": c0.meta["displacement_mm"], "speed_m_min": c0.meta["speed_m_min"],
                         "error_before_pct": c0.error_pct(), "error_after_pct": c1.error_pct()})
    report = {"model": dict(model), "training_speeds_m_min": sorted({c.meta["speed_m_min"] for c in cases
                                                                       if c.training}),
              "heldout_speeds_m_min": sorted({c.meta["speed_m_min"] for c in held}),
              **result, "cases": per_case,
              "extension": dict(final[0].meta["state"]) if final else dict(BASE_STATE)}
    return report, extended_predictions(cases, final)


def extended_predictions(cases: Sequence[Case], final: Sequence[Case]) -> pd.DataFrame:
    """Every case's positions, measurement, baseline and extended estimate (one frame)."""
    frames = []
    for c0, c1 in zip(cases, final):
        r: MicroRecord = c0.meta["record"]
        frames.append(pd.DataFrame({
            "surface": r.surface, "displacement_mm": r.displacement_mm, "speed_m_min": r.speed_m_min,
            "training": c0.training, "x_m": r.x_m, "mu_measured": c0.measured, "mu_baseline": c0.predicted,
            "mu_extended": c1.predicted}))
    return pd.concat(frames, ignore_index=True)


MICRO_REPORT_KEYS = ("accepted", "rounds", "cases", "error_before_pct", "error_after_pct", "extension")
EXTENDED_COLUMNS = ("surface", "displacement_mm", "speed_m_min", "training", "x_m", "mu_measured", "mu_baseline",
                    "mu_extended")


def read_micro_report(path) -> dict:
    """A micro diagnosis report (``results/diagnosis/micro.json``), its top-level keys and cases checked."""
    from roadtex.errors import InputError
    from roadtex.tables.records import read_json_records

    report = read_json_records([path], MICRO_REPORT_KEYS, "micro diagnosis report")[0]
    for key in ("accepted", "rounds", "cases"):
        if not isinstance(report[key], list):
            raise InputError(path, key, f"a list, got {type(report[key]).__name__}")
    for k, c in enumerate(report["cases"]):
        missing = [f for f in ("case", "training", "surface", "displacement_mm", "speed_m_min", "error_before_pct",
                               "error_after_pct") if not isinstance(c, dict) or f not in c]
        if missing:
            raise InputError(path, f"cases[{k}].{missing[0]}", "missing; expected the per-case record of "
                             "run_micro_diagnosis")
    return report


def read_micro_extended(path) -> pd.DataFrame:
    """The extended estimates (``results/diagnosis/micro_extended.parquet``), their columns checked."""
    from roadtex.errors import InputError

    try:
        df = pd.read_parquet(path)
    except (OSError, ValueError) as exc:
        raise InputError(path, "file", f"not a readable Parquet table ({exc})") from exc
    missing = [c for c in EXTENDED_COLUMNS if c not in df.columns]
    if missing:
        raise InputError(path, missing[0], f"column missing; expected {', '.join(EXTENDED_COLUMNS)}")
    return df
