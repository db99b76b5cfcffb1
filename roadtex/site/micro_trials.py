"""Micro diagnosis trials: hide bench effects in a small drag-test world and record its runs in-process.

The hidden-effect tests (tests/test_diagnosis_micro_bench.py) need a model
that differs from the measured world *only* by the hidden effect, so that
the diagnosis is judged on that effect and not on the estimator's own
model-form error (the study's estimate differs from the bench in its
resolution, contact and rubber; docs/diagnosis.md). Here the "estimate" is
the world's own friction table (Persson's theory on the true surface with the
true rubber at each station's pressure, :meth:`LoadedDrag.mu`) at the
thermal frame's temperature after the run, with the model's Tg: exactly what
an estimate on a perfect scan with a perfectly calibrated rubber would give.
The runs are simulated by :func:`roadtex.site.instruments.force_table.simulate_drag`
with the effects in the spec and processed as the study processes logs
(:func:`roadtex.friction.experiment.surface_experiment`: steady sliding,
1 mm bins); the temperatures are the true before/after face averages
(the thermal camera's calibration is tested on its own).

This module belongs to the virtual site: it may build the true world.
Nothing in the diagnosis imports it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from roadtex.diagnosis.micro import MicroRecord, ShiftTable, cop_share
from roadtex.diagnosis.micro_records import (fine_extensions, fine_nodes, pressure_nodes, ratio_shift_nodes,
                                             ratio_table)
from roadtex.friction.psd_extension import PsdExtension
from roadtex.friction.experiment import DragLog, position_grid, run_summary, surface_experiment
from roadtex.friction.force_table import TableOrigin
from roadtex.friction.scan import DRAG_STEP_M
from roadtex.friction.tilted_face import TiltedFace
from roadtex.site.instruments import force_table as ft
from roadtex.site.instruments.micro_campaign import effect_values, nominal_table_origin
from roadtex.site.sections import Section

__all__ = ["MicroTrial", "TRIAL_DIAGNOSIS"]

#: How far below the room the model's friction table reaches (the table's range only).
_TABLE_COLD_K = 30.0

#: The diagnosis config of the trials: the study's, whose keys the trial tests rely on.
TRIAL_DIAGNOSIS = {
    "training_speeds_m_min": None, "start_region_mm": 40, "shift_range_decades": [-3.0, 3.0],
    "shift_step_decades": 0.25, "ratio_shift_step_decades": 0.5, "loss_scale_range": [0.05, 20.0],
    "master_shift_range_decades": [0.0, 0.0], "loss_slope_range": [-1.0, 1.0], "loss_slope_step": 0.05,
    "tg_range_C": [-70.0, -15.0], "tg_step_K": 2.5,
    "warmup_length_range_mm": [2.0, 200.0],
    "adhesion": {"peak_range_log10_m_s": [-5.0, -1.0], "peak_step_decades": 0.25, "width_decades": 1.5,
                 "max_mu": 2.0},
    "fine_texture": {"tail": "surface", "from_steps": 4.0, "fit_decades": 0.5, "lambda_min_range_mm": [0.005, 0.24],
                     "n_grid": 10},
    "partial_contact": {"edge_drop_range_mm": [0.0, 5.0], "edge_drop_step_mm": 0.25, "max_pressure_factor": 3.0,
                        "pressure_step_decades": 0.1, "load_check_factor": 1.5, "load_check_slack_mm": 0.5,
                        "cop_check_factor": 1.5, "cop_check_slack_mm": 0.25},
}


def _at_shifts(loaded, x, lv):
    """``shift -> mu along x`` of a loaded contact at the reduced speed ``lv`` plus the shift."""
    return lambda shift: loaded.mu(x, lv + shift)


@dataclasses.dataclass
class MicroTrial:
    """A small bench: one surface's drag line, its displacements and speeds, the model's spec.

    Attributes
    ----------
    section : Section
        The section the drag line lies on.
    line : DragLine
    spec : DragTestSpec
        The model's (no effects); a trial's world is this spec with the effects' fields.
    displacements_m, speeds_m_min : tuple of float
    """

    section: Section
    line: ft.DragLine
    spec: ft.DragTestSpec
    displacements_m: tuple
    speeds_m_min: tuple

    def __post_init__(self):
        # The friction tables span the trial's own feeds.
        self.spec = dataclasses.replace(self.spec, speeds_m_min=tuple(float(v) for v in self.speeds_m_min))
        self._surface = ft.DragSurface.prepare(self.section, self.line, self.spec)
        self._loads: dict = {}

    def _loaded(self, spec: ft.DragTestSpec, d: float) -> ft.LoadedDrag:
        # An effect on a field the contact or the friction table is built from (Tg, the warm-up deficit,
        # the tilt) needs its own loaded surface; run-time fields are applied to a shared one.
        shaping = tuple(sorted((f.name, getattr(spec, f.name)) for f in dataclasses.fields(spec)
                               if f.name not in ft.RUN_TIME_FIELDS
                               and getattr(spec, f.name) != getattr(self.spec, f.name)))
        key = (shaping, d)
        if key not in self._loads:
            built = dataclasses.replace(self.spec, **dict(shaping))
            self._loads[key] = dataclasses.replace(self._surface, spec=built).loaded(d)
        return self._loads[key].with_run_spec(spec)

    def _model_surface(self, resolved_m: float | None, extension: PsdExtension | None = None) -> ft.DragSurface:
        """The true surface as a scanner resolving wavelengths down to ``resolved_m`` sees it (None: all),
        its spectra optionally continued by ``extension`` (the diagnosis's sub-resolution candidate)."""
        surf = self._surface
        if resolved_m is None:
            return surf
        keep = surf.q_radpm <= 2.0 * math.pi / resolved_m
        q, C = surf.q_radpm[keep], surf.C_m4[:, keep]
        if extension is not None:
            rows = [extension.extend(q, c)[:2] for c in C]
            q, C = rows[0][0], np.vstack([r[1] for r in rows])
        return dataclasses.replace(surf, q_radpm=q, C_m4=C)

    def world(self, effects: Sequence[Mapping]) -> ft.DragTestSpec:
        """The measured world's spec: the model's with the effects (``campaign.micro.effects`` entries)."""
        return dataclasses.replace(self.spec, **effect_values(list(effects)))

    def records(self, effects: Sequence[Mapping], seed: int, resolved_m: float | None = None,
                fine_cfg: Mapping | None = None) -> list[MicroRecord]:
        """Every run of the world with ``effects``, processed, against the model's table (:meth:`run`)."""
        return self.run(effects, seed, resolved_m, fine_cfg)[0]

    def run(self, effects: Sequence[Mapping], seed: int, resolved_m: float | None = None,
            fine_cfg: Mapping | None = None, contact_cfg: Mapping | None = None) -> tuple[list[MicroRecord], dict]:
        """Every run of the world with ``effects``, processed, against the model's table, and the truth:
        ``{"adhesion": {(displacement_m, speed_m_min): mean adhesion term its sliding contact saw}}``.

        With ``resolved_m`` the model sees the texture only down to that
        wavelength (a scanner's resolution: the hidden effect is the texture
        below it) and, with ``fine_cfg`` (``diagnosis.micro``), the records
        carry the sub-resolution candidate's table, continued from
        ``from_steps * resolved_m / 2``.

        With ``contact_cfg`` (``diagnosis.micro``) the model takes its
        pressure as the study's estimate does, the measured load over the
        aligned face's contact (each station's pressure times the measured
        over the model's mean load), and the records carry the
        partial-contact candidate's pressure table and the face's contact
        law (the rig's imprint law ``1 - exp(-d / face_crown_m)``).
        """
        world = self.world(effects)
        face = self.face if contact_cfg is not None else None  # one contact law (and its cache) for every run
        truth_adhesion = {}
        grid = position_grid(self.line.x_start_m, self.line.x_end_m, DRAG_STEP_M)
        deltas = np.arange(-12, 13) * 0.25
        records = []
        for d in self.displacements_m:
            measured_load = self._loaded(world, d)
            # The model's table reaches colder rubber than any run (a warm-up candidate asks for it).
            cold = dataclasses.replace(self.spec, warmup_deficit_K=_TABLE_COLD_K)
            if resolved_m is None:
                model_load = self._loaded(cold, d)
            else:
                model_load = dataclasses.replace(self._model_surface(resolved_m), spec=cold).loaded(d)
            fine_loads = []
            if resolved_m is not None and fine_cfg is not None:
                seen = self._model_surface(resolved_m)
                for ext in fine_extensions(fine_cfg, resolved_m / 2.0, seen.q_radpm, seen.C_m4):
                    fine_loads.append(dataclasses.replace(self._model_surface(resolved_m, ext), spec=cold).loaded(d))
            logs, temps = [], {}
            for v in self.speeds_m_min:
                rng = np.random.default_rng([seed, int(round(d * 1e6)), int(round(v * 1e3))])
                res = ft.simulate_drag(measured_load, v, rng)
                logs.append(DragLog(f"d{d}_v{v}", res.log, self.line.surface, d * 1e3, v, 1, self.table_origin))
                temps[v] = (res.T_before_C, res.T_after_C)
                # The adhesion term the run's sliding contact saw, at its own temperatures (truth).
                moving = res.truth["stuck"].to_numpy() == 0
                T = res.truth["temperature_C"].to_numpy()[moving]
                truth_adhesion[(d, v)] = float(np.mean(world.adhesion(math.log10(v / 60.0)
                                                                          + world.log10_aT(T))))
            positions, _ = surface_experiment(logs, grid)
            summary = run_summary(logs)
            pressure_loads, fine_base = None, model_load  # the sub-resolution ratios are the aligned model's
            if contact_cfg is not None:
                load = float(summary["fz_mean_N"].mean()) / float(model_load.fz_N.mean())
                model_load = model_load.at_pressure(load)
                nodes = pressure_nodes(contact_cfg)
                pressure_loads = [model_load.at_pressure(10.0 ** p) if p != 0 else model_load for p in nodes]
            x = model_load.x_station_m
            for v in self.speeds_m_min:
                sel = positions[np.isclose(positions["speed_m_min"], v)].sort_values("x_m")
                measured = np.interp(x, sel["x_m"], sel["mu_experimental"], left=np.nan, right=np.nan)
                T_before, T_after = temps[v]
                lv = math.log10(v / 60.0) + float(self.spec.log10_aT(T_after))
                table = ShiftTable(deltas, np.vstack([model_load.mu(x, lv + dd) for dd in deltas]))
                fine = None
                if fine_loads:
                    fine = ratio_table(_at_shifts(fine_base, x, lv), [_at_shifts(f, x, lv) for f in fine_loads],
                                       fine_nodes(fine_cfg), ratio_shift_nodes(fine_cfg, deltas))
                pressure = None
                if pressure_loads is not None:
                    pressure = ratio_table(_at_shifts(model_load, x, lv),
                                           [_at_shifts(p, x, lv) for p in pressure_loads],
                                           pressure_nodes(contact_cfg), ratio_shift_nodes(contact_cfg, deltas))
                at_v = summary[np.isclose(summary["speed_m_min"], v)]
                fz = float(at_v["fz_mean_N"].mean())
                records.append(MicroRecord(self.line.surface, d * 1e3, float(v), x, measured, table, T_after,
                                           T_before, T_after, fine, pressure, None if pressure is None else face, fz,
                                           cop_share(float(at_v["cop_offset_mm"].mean()), self.spec.block_length_m)))
        return records, {"adhesion": truth_adhesion}

    @property
    def table_origin(self) -> TableOrigin:
        """The force table's origin as the campaign states it (:func:`micro_campaign.nominal_table_origin`)."""
        return nominal_table_origin(self.spec, self.line)

    @property
    def face(self) -> TiltedFace:
        """The face's contact law as the rig's imprints give it at the trial's displacements."""
        d = np.asarray(self.displacements_m, dtype=np.float64)
        return TiltedFace(d, -np.expm1(-d / self.spec.face_crown_m))

    @property
    def model(self) -> dict:
        """The model's rubber for :func:`roadtex.diagnosis.micro.run_micro_diagnosis`."""
        return {"estimator": "persson", "rubber_model": "true", "tg_C": self.spec.rubber_Tg_C,
                "reference_temperature_C": self.spec.rubber_reference_C}
