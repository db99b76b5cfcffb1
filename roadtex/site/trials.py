"""Diagnosis trials: hide effects in a small measured trailer world and record its runs in-process.

A trial site is a seeded campaign's trailer block whose pipeline model is the
block's *true* geometry without any effect, simulated at the measured world's
tyre resolution: a world with no effect then differs from the model only by
the repeats' noise, lateral track and light-gate start, so whatever the
diagnosis claims beyond that is either the hidden effect or a false claim.
The hidden-effect tests (tests/test_diagnosis_trailer_effects.py) and the
hit-rate benchmark (bench/diagnosis_bench.py) are built on it.

This module belongs to the virtual test site: it may read truth, and no
processing module imports it.
"""

from __future__ import annotations

import copy
import dataclasses
import tempfile
from pathlib import Path

import pandas as pd

from roadtex.campaign.wft import measured_series, read_wft_csv
from roadtex.diagnosis.macro import run_macro_diagnosis, sensitivity_runs, skid_runs
from roadtex.site.instruments import trailer_runs
from roadtex.site.instruments.wft import write_wft_csv
from roadtex.site.sections import build_site
from roadtex.surface.grid import RoadGrid
from roadtex.vehicle.extension import ModelExtension
from roadtex.vehicle.study import run_from_config

__all__ = ["TRIAL_OVERRIDES", "TrialSite", "merged_config", "trial_macro_config", "trial_site"]

#: What a trial changes in the study's ``diagnosis.macro``: the two channels the effects act on, a
#: ramp of the short block takes four half-sine terms (107 mm at 213 mm), the tyre re-fit on the
#: stiffness (the effect the trials hide), the enveloping candidate on (the test study's config turns it off
#: to save sensitivity jobs; the trials hide enveloping). The run-out and axle-mode candidates (4 and 20
#: runs) only where a trial asks for them (``macro`` of :func:`trial_site`).
TRIAL_OVERRIDES = {"channels": ["fz_N", "fy_N"], "profile_terms": 4,
                   "tyre_sensitivities": {"vertical_stiffness_N_per_m": 1.1}, "enveloping_probe_factor": 2.0,
                   "runout_orders": [], "axle_mode_frequencies_Hz": []}


def merged_config(base: dict, *overrides: dict) -> dict:
    """``base`` with each override merged in, mappings recursively (as snakemake merges --configfile)."""
    out = copy.deepcopy(base)
    for over in overrides:
        for k, v in over.items():
            nested = isinstance(v, dict) and isinstance(out.get(k), dict)
            out[k] = merged_config(out[k], v) if nested else copy.deepcopy(v)
    return out


def trial_macro_config(macro: dict, overrides: dict | None = None) -> dict:
    """The study's ``diagnosis.macro`` with :data:`TRIAL_OVERRIDES`, then ``overrides``."""
    return {**copy.deepcopy(macro), **copy.deepcopy(TRIAL_OVERRIDES), **copy.deepcopy(overrides or {})}


@dataclasses.dataclass
class TrialSite:
    """A trial campaign, its model's baseline run and sensitivity runs."""

    campaign: dict
    vehicle: dict
    macro: dict
    segments: list
    baseline: tuple
    sensitivities: dict
    repeats: int
    criteria: dict
    skid_baseline: tuple | None = None
    skid_sensitivities: dict | None = None

    def measured(self, effects: list, workdir: str | Path | None = None,
                 draw: int = 0, brake: str = "free") -> list[tuple[pd.DataFrame, dict]]:
        """The repeats of the world with ``effects``, each written as a log and read back as processing does.

        ``draw`` selects another set of repeats of the same block (their noise,
        lateral tracks and start marks come from the repeat numbers
        ``draw * repeats + 1 ...``); they are numbered 1 ... ``repeats`` here.
        ``brake="locked"``: the locked-wheel repeats (their own draws).
        """
        camp = copy.deepcopy(self.campaign)
        camp["wft"]["effects"] = list(effects)
        with tempfile.TemporaryDirectory(dir=workdir) as tmp:
            runs = []
            for r in range(1, self.repeats + 1):
                number = int(draw) * self.repeats + r
                log = trailer_runs.record_run(camp, number, brake=brake)[0]
                md = trailer_runs.manifest_entry(camp, number, brake)["metadata"]
                path = Path(tmp) / f"r{r}.csv"
                write_wft_csv(log, path)
                series = measured_series(read_wft_csv(path, md["wheels"], md["sample_rate_Hz"]), md)
                runs.append((series, {"measured_wheel": "left", "speed_kmh": md["speed_kmh"], "repeat": r,
                                      "measurement": f"r{r}", "brake": brake}))
        return runs

    def diagnose(self, measured, diagnosis: dict | None = None, locked=None) -> dict:
        """The macro diagnosis of ``measured`` with the study's criteria (``config["diagnosis"]``
        as given to :func:`trial_site`, or ``diagnosis``); ``locked``: locked-wheel repeats
        (:meth:`measured` with ``brake="locked"``; the site made with ``locked=True``)."""
        d = self.criteria if diagnosis is None else diagnosis
        skid = None
        if locked is not None:
            if self.skid_baseline is None:
                raise ValueError("this trial site has no locked-wheel model runs (trial_site(..., locked=True))")
            skid = {"measured": locked, "baseline": self.skid_baseline, "sensitivities": self.skid_sensitivities}
        return run_macro_diagnosis(measured, self.baseline, self.sensitivities, self.segments, self.macro,
                                   self.vehicle["comparison"], z=d["significance_z"], min_gain_pct=d["min_gain_pct"],
                                   max_causes=d["max_causes"], skid=skid)


def trial_site(campaign: dict, vehicle: dict, diagnosis: dict, seed: int, repeats: int = 4,
               tyre_resolution: str = "standard", macro: dict | None = None, locked: bool = False) -> TrialSite:
    """A trial site from a campaign, vehicle and diagnosis config (``config["campaign"]``,
    ``config["vehicle"]``, ``config["diagnosis"]``; its ``macro`` through :func:`trial_macro_config`,
    with ``macro`` on top).

    The measured world records at 4 kHz with the model's tyre resolution; the
    model runs over the block's true 1 mm grid (no measurement error) and
    starts where the measured runs start. ``locked``: the model's locked-wheel
    baseline and sensitivity runs too (:func:`~roadtex.diagnosis.macro.skid_runs`).
    """
    camp = copy.deepcopy(campaign)
    camp["seed"] = int(seed)
    camp["wft"] = {**camp["wft"], "repeats": int(repeats), "tyre_resolution": tyre_resolution,
                   "simulation_rate_Hz": 4000, "effects": []}
    veh = copy.deepcopy(vehicle)
    veh["trailer_run"]["start_x_m"] = float(camp["wft"]["start_x_m"])
    block = build_site(camp, camp["seed"])[trailer_runs.SECTION]
    x, y, z, _ = block.grid(1e-3)
    grid = RoadGrid(z, 1e-3, 1e-3, float(x[0]), float(y[0]))
    segments = [{"name": s.name, "surface": s.surface, "x_start_m": float(s.x_start_m), "x_end_m": float(s.x_end_m)}
                for s in block.segments]
    speed = float(camp["wft"]["speed_kmh"])

    def simulate(ext=None, locked_wheels=False):
        return run_from_config("trailer", grid, segments, veh, speed, tyre_resolution,
                               extension=ModelExtension.from_dict(ext), locked_wheels=locked_wheels)

    baseline = simulate()
    macro = trial_macro_config(diagnosis["macro"], macro)
    sens = {name: simulate(ext)[0] for name, ext in sensitivity_runs(macro, segments).items()}
    criteria = {k: diagnosis[k] for k in ("significance_z", "min_gain_pct", "max_causes")}
    skid_base = skid_sens = None
    if locked:
        skid_base = simulate(locked_wheels=True)
        skid_sens = {name: simulate(ext, True)[0] for name, ext in skid_runs(macro, segments).items()}
    return TrialSite(camp, veh, macro, segments, baseline, sens, int(repeats), criteria, skid_base, skid_sens)
