"""Rules diagnosis_sensitivity, diagnosis_skid_run, simulate_extended: the trailer run with an extension.

A sensitivity run takes its extension (a skid run its locked wheels too) from the rule's params; the
extended run from the macro diagnosis, with its sensor gains on the measured wheel (docs/diagnosis.md).
"""

import json
from pathlib import Path

from roadtex.atomic import write_atomic
from roadtex.campaign.manifest import load_campaign
from roadtex.diagnosis.macro import apply_sensor_gains, read_report
from roadtex.logs import log_to
from roadtex.surface.grid import load_npz
from roadtex.vehicle.extension import ModelExtension
from roadtex.vehicle.study import run_from_config

with log_to(snakemake.log[0]) as log:
    p, inp = snakemake.params, snakemake.input
    segments = load_campaign(Path(inp.manifest).parent, check_files=False).sections[p.section]["segments"]
    if "diagnosis" in inp.keys():
        report = read_report(inp.diagnosis)
    else:  # a sensitivity run: the extension from the rule, no sensor model
        report = {"extension": p.extension, "sensor_gains": {}, "sensor_crosstalk": {}}
    ext = ModelExtension.from_dict(report["extension"], f"{getattr(inp, 'diagnosis', 'sensitivity run')}: extension")
    # One run has one wheel start angle: an accepted run-out is left out of the extended run and reported.
    ext, omitted = ext.for_one_run() if "diagnosis" in inp.keys() else (ext, {})
    gains, crosstalk = report["sensor_gains"], report["sensor_crosstalk"]
    log.info("trailer over %s at %s mm, %s km/h, %s tyre, wheels %s, extension %s, sensor gains %s, not simulated %s",
             p.section, p.res, p.speed_kmh, p.tyre, "locked" if p.locked else "free", ext.as_dict(), gains, omitted)
    series, meta = run_from_config("trailer", load_npz(inp.grid), segments, p.vehicle, p.speed_kmh, p.tyre,
                                   extension=ext, locked_wheels=bool(p.locked))
    if not meta["stable"]:
        raise RuntimeError(f"the run with extension {ext.as_dict()} was unstable: {meta['message']}")
    series = apply_sensor_gains(series, meta["measured_wheel"], gains, crosstalk)
    meta.update(section=p.section, road_resolution_mm=p.res, road_file=str(inp.grid), sensor_gains=gains,
                sensor_crosstalk=crosstalk, extension_not_simulated=omitted or None)
    write_atomic(snakemake.output.series, lambda fh: series.to_parquet(fh, index=False))
    write_atomic(snakemake.output.meta, lambda fh: json.dump(meta, fh, indent=2, sort_keys=True), binary=False)
