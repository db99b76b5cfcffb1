"""The micro diagnosis's records from the friction stage's artefacts (docs/formats.md).

For every estimate at the scan's own resolution: the conditions it ran at
(its JSON sidecar), the run's ``mu`` in 1 mm bins (``positions.parquet``)
interpolated onto the estimate's window centres, the thermal frames'
temperatures, and the shift table of the configured estimator
(:func:`roadtex.diagnosis.micro.shift_table`) re-run from the window spectra.
The table's unshifted row must reproduce the estimate file (checked): the
diagnosis judges the very estimate the tables report.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np
import pandas as pd

from roadtex.diagnosis.micro import MicroRecord, RatioTable, ShiftTable, cop_share, estimate_function, shift_table
from roadtex.errors import InputError
from roadtex.friction.psd_extension import TAILS, PsdExtension
from roadtex.friction.tilted_face import TiltedFace

__all__ = ["contact_face", "fine_extension", "fine_extensions", "fine_nodes", "micro_records", "pressure_nodes",
           "ratio_shift_nodes", "ratio_table", "shift_nodes"]

#: The unshifted row must match the estimate file to this relative tolerance (same code, same inputs).
_REPRODUCE_RTOL = 1e-6


def shift_nodes(cfg: Mapping) -> np.ndarray:
    """The shifts of the table, decades: ``shift_range_decades`` in ``shift_step_decades`` (0 included)."""
    lo, hi = (float(v) for v in cfg["shift_range_decades"])
    step = float(cfg["shift_step_decades"])
    if not (lo < 0 < hi and step > 0):
        raise ValueError("diagnosis.micro.shift_range_decades must bracket 0 and shift_step_decades be > 0")
    n_lo, n_hi = int(math.floor(-lo / step + 1e-9)), int(math.floor(hi / step + 1e-9))
    return np.arange(-n_lo, n_hi + 1) * step


def ratio_shift_nodes(cfg: Mapping, nodes=None) -> np.ndarray:
    """The shifts the sub-resolution and pressure ratios are computed at away from 0, decades: the
    shift table's ``nodes`` (default :func:`shift_nodes`) at multiples of ``ratio_shift_step_decades``,
    so the unextended estimate there is a node of the table, not an interpolation."""
    nodes = shift_nodes(cfg) if nodes is None else np.asarray(nodes, dtype=np.float64)
    step = float(cfg["ratio_shift_step_decades"])
    if not step > 0:
        raise ValueError(f"diagnosis.micro.ratio_shift_step_decades must be > 0, got {step:g}")
    k = nodes / step
    chosen = nodes[np.isclose(k, np.round(k), rtol=0.0, atol=1e-9)]
    if chosen.size < 2 or not np.any(np.isclose(chosen, 0.0, rtol=0.0, atol=1e-12)):
        raise ValueError(f"diagnosis.micro.ratio_shift_step_decades ({step:g}) must be a multiple of "
                         f"shift_step_decades with two or more of its multiples in shift_range_decades")
    return chosen


def _frame_temperatures(temperatures: pd.DataFrame, runs: Sequence[str], path: str) -> tuple[float, float]:
    t = temperatures.set_index("run").reindex(list(runs))
    for col in ("T_before_C", "T_after_C"):
        if col not in t.columns or t[col].isna().any():
            raise InputError(path, col, f"a temperature for the runs {list(runs)}")
    return float(t["T_before_C"].mean()), float(t["T_after_C"].mean())


def fine_nodes(cfg: Mapping) -> np.ndarray:
    """``log10`` of the shortest wavelengths (m) the sub-resolution candidate tabulates."""
    f = cfg["fine_texture"]
    lo, hi = (float(v) * 1e-3 for v in f["lambda_min_range_mm"])
    if not 0 < lo < hi:
        raise ValueError("diagnosis.micro.fine_texture.lambda_min_range_mm must be two increasing positive lengths")
    return np.linspace(math.log10(lo), math.log10(hi), int(f["n_grid"]))


def fine_extension(cfg: Mapping, lambda_min_m: float, step_m: float, q_radpm, C_windows_m4) -> PsdExtension:
    """The sub-resolution candidate's continuation to ``lambda_min_m`` of spectra sampled every ``step_m``.

    ``diagnosis.micro.fine_texture``: trusted down to ``from_steps`` steps,
    the exponent fitted over ``fit_decades``, the tail the surface's (from
    every window's spectrum ``C_windows_m4`` on ``q_radpm``) or each
    window's own (``tail``).
    """
    f = cfg["fine_texture"]
    tail = f.get("tail", "surface")
    if tail not in TAILS:
        raise ValueError(f"diagnosis.micro.fine_texture.tail must be one of {', '.join(TAILS)}, got {tail!r}")
    start, decades = float(f["from_steps"]) * float(step_m), float(f["fit_decades"])
    if tail == "window":
        return PsdExtension(lambda_min_m, start, decades)
    return PsdExtension.for_surface(lambda_min_m, start, q_radpm, C_windows_m4, decades)


def fine_extensions(cfg: Mapping, step_m: float, q_radpm, C_windows_m4) -> list[PsdExtension]:
    """:func:`fine_extension` at every node of :func:`fine_nodes` (the surface's tail found once)."""
    nodes = fine_nodes(cfg)
    base = fine_extension(cfg, 10.0 ** nodes[0], step_m, q_radpm, C_windows_m4)
    return [dataclasses.replace(base, lambda_min_m=10.0 ** float(lg)) for lg in nodes]


def pressure_nodes(cfg: Mapping) -> np.ndarray:
    """``log10`` of the pressure factors the partial-contact candidate tabulates: one step below 1 up to
    ``max_pressure_factor``."""
    pc = cfg["partial_contact"]
    top, step = math.log10(float(pc["max_pressure_factor"])), float(pc["pressure_step_decades"])
    if not (top > 0 and step > 0):
        raise ValueError("diagnosis.micro.partial_contact.max_pressure_factor must exceed 1 and "
                         "pressure_step_decades be > 0")
    return np.arange(-1, int(math.ceil(top / step - 1e-9)) + 1) * step


def contact_face(areas: pd.DataFrame, block_length_m: float, block_width_m: float,
                 path: str = "contact_area.csv") -> TiltedFace:
    """The face's contact law from the imprint areas (``displacement_mm``, ``contact_area_m2``) over the
    block's face ``L W``.

    Raises
    ------
    InputError
        Naming the file: a missing column, or areas that are no contact law
        (not growing with the displacement, larger than the face).
    """
    for col in ("displacement_mm", "contact_area_m2"):
        if col not in areas.columns:
            raise InputError(path, col, "a column of the imprint areas")
    face = float(block_length_m) * float(block_width_m)
    try:
        return TiltedFace(areas["displacement_mm"].to_numpy(dtype=float) * 1e-3,
                          areas["contact_area_m2"].to_numpy(dtype=float) / face)
    except ValueError as err:
        raise InputError(path, "contact_area_m2", f"areas of a {block_length_m * 1e3:g} x "
                         f"{block_width_m * 1e3:g} mm face: {err}") from err


def ratio_table(base, changed, nodes, shifts) -> RatioTable:
    """The estimate changed to each node over the estimate, at shift 0 and, when first needed, at ``shifts``.

    ``base(shift)`` and ``changed[k](shift)`` give mu along x at a shift of
    the master curve (a :class:`~roadtex.diagnosis.micro.ShiftTable`, an
    :func:`~roadtex.diagnosis.micro.estimate_function`, or a model's friction);
    a flat window (no estimate) keeps the ratio 1.
    """
    def ratio(k: int, shift: float) -> np.ndarray:
        b = np.asarray(base(shift), dtype=np.float64)
        b = np.where(b > 0, b, np.nan)
        return np.where(np.isfinite(b), np.asarray(changed[k](shift), dtype=np.float64) / b, 1.0)

    zero = ShiftTable(nodes, np.vstack([ratio(k, 0.0) for k in range(len(changed))]))
    return RatioTable(zero, shifts, lambda k, j: ratio(k, float(shifts[j])))


def micro_records(estimates: Mapping, spectra: Mapping, positions: Mapping, temperatures: pd.DataFrame,
                  rubber_record: Mapping, friction_cfg: Mapping, model: Mapping, nodes, *, fine_cfg=None,
                  areas: pd.DataFrame | None = None, areas_path: str = "contact_area.csv",
                  temperatures_path: str = "temperatures.csv", progress=None) -> list[MicroRecord]:
    """Records of every native-resolution estimate.

    Parameters
    ----------
    estimates : mapping
        ``(surface, d, v, resolution) -> DataFrame`` of
        :func:`roadtex.friction.study.load_estimates` (``attrs["meta"]`` the sidecar).
    spectra : mapping
        ``surface -> WindowSpectra`` at the scan's own resolution.
    positions : mapping
        ``surface -> positions.parquet`` frame of the experiment.
    temperatures : DataFrame
        The thermal stage's per-run table.
    rubber_record : mapping
        ``rubber.json``.
    friction_cfg : mapping
        ``config["friction"]`` (``estimate`` and ``rubber``).
    model : mapping
        ``estimator`` and ``rubber_model`` diagnosed.
    nodes : array_like
        Shifts of the table (:func:`shift_nodes`).
    fine_cfg : mapping, optional
        ``diagnosis.micro`` to tabulate the sub-resolution candidate
        (:func:`fine_nodes`) and, with ``areas``, the partial-contact
        candidate (:func:`pressure_nodes`, :func:`contact_face`), their ratios
        at the shifts of :func:`ratio_shift_nodes` when first needed; None
        leaves them out.
    areas : DataFrame, optional
        The imprint areas (``contact_area.csv`` of the rubber stage).
    areas_path, temperatures_path : str
        The files ``areas`` and ``temperatures`` were read from, for the
        messages of bad input.
    progress : callable, optional
        ``progress(message)`` once per record (the rule's log).

    Raises
    ------
    ValueError
        When the re-run estimate does not reproduce the estimate file (the
        spectra, rubber or friction config changed since), or a run has no
        experiment positions.
    InputError
        A temperature missing from ``temperatures``.
    """
    from roadtex.friction.rubber_fit import rubber_for_speed
    from roadtex.friction.study import estimate_column, estimate_params

    column = estimate_column(model["estimator"], model["rubber_model"])
    ratio_shifts = ratio_shift_nodes(fine_cfg, nodes) if fine_cfg is not None else None
    faces: dict = {}
    tails: dict = {}
    native = {s: min(k[3] for k in estimates if k[0] == s) for s in {k[0] for k in estimates}}
    records = []
    keys = sorted(k for k in estimates if k[3] == native[k[0]])
    for key in keys:
        surface, d, v, _ = key
        est = estimates[key]
        meta = est.attrs["meta"]
        cond = meta["conditions"]
        if column not in est.columns:
            raise ValueError(f"estimate {key} has no column {column!r}")
        name, rubber_params = rubber_for_speed(rubber_record, model["rubber_model"], v)
        sp = spectra[surface]
        params = estimate_params(sp, {**friction_cfg["estimate"], "estimators": [model["estimator"]]},
                                 friction_cfg["rubber"], name, rubber_params)
        rubber = params.build_rubber()
        table = shift_table(estimate_function(sp, cond, params, rubber), nodes)
        x = est["x_m"].to_numpy()
        zero = table(0.0)
        stored = est[column].to_numpy()
        if not np.allclose(zero, stored, rtol=_REPRODUCE_RTOL, atol=1e-12, equal_nan=True):
            raise ValueError(f"the re-run estimate of {key} does not reproduce {column} of its file: the "
                             "spectra, rubber or friction config changed since the estimate was made")
        pos = positions[surface]
        sel = pos[np.isclose(pos["displacement_mm"], d) & np.isclose(pos["speed_m_min"], v)].sort_values("x_m")
        if sel.empty:
            raise ValueError(f"no experiment positions on {surface} at {d:g} mm and {v:g} m/min")
        measured = np.interp(x, sel["x_m"].to_numpy(), sel["mu_experimental"].to_numpy(), left=np.nan,
                             right=np.nan)
        T_before, T_after = _frame_temperatures(temperatures, cond["runs"], temperatures_path)
        fine = None
        if fine_cfg is not None:
            if surface not in tails:
                tails[surface] = fine_extensions(fine_cfg, sp.dx_m, sp.q_radpm, sp.C_m4)
            fine = ratio_table(table, [estimate_function(sp, cond, params, rubber, extension=e)
                                       for e in tails[surface]], fine_nodes(fine_cfg), ratio_shifts)
        pressure = None
        if surface not in faces and fine_cfg is not None and areas is not None:
            try:
                faces[surface] = contact_face(areas, sp.params["block_length_m"], sp.params["block_width_m"],
                                              areas_path)
            except InputError as err:
                # A print that is no contact law leaves this one candidate out, not the diagnosis.
                faces[surface] = None
                if progress:
                    progress(f"partial-contact candidate left out: {err}")
        face = faces.get(surface)
        if face is not None:
            lgs = pressure_nodes(fine_cfg)
            at_pressure = [{**cond, "sigma0_Pa": cond["sigma0_Pa"] * 10.0 ** float(lg)} for lg in lgs]
            pressure = ratio_table(table, [estimate_function(sp, c, params, rubber) for c in at_pressure], lgs,
                                   ratio_shifts)
        records.append(MicroRecord(surface, float(d), float(v), x, measured, table, float(cond["temperature_C"]),
                                   T_before, T_after, fine, pressure, face, float(cond["fz_N"]),
                                   cop_share(cond.get("cop_offset_mm"), sp.params["block_length_m"])))
        if progress:
            progress(f"{records[-1].case_id}: table of {len(nodes)} shifts (record {len(records)} of {len(keys)}, "
                     f"{100 * len(records) / len(keys):.0f} %)")
    return records
