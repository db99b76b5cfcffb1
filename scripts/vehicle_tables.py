"""Rule vehicle_tables: Tables 2-5 of the thesis (Eq. 22) and the run summary (docs/vehicle.md)."""

from pathlib import Path

from roadtex.logs import log_to
from roadtex.provenance import provenance, write_sidecar
from roadtex.tables.markdown import write_table
from roadtex.tables.vehicle_tables import (comparison_params, load_run, load_study_runs, on_section, run_summary,
                                           study_tables, write_vehicle_table)

with log_to(snakemake.log[0]) as log:
    p = snakemake.params
    comp = comparison_params(p.comparison)
    runs, measured = load_study_runs(snakemake.input.runs, snakemake.input.measured, comp["exclude_start_m"])
    log.info("%d simulations, %d measured runs", len(runs), len(measured))
    out = Path(snakemake.output[0]).parent
    made_by = provenance(snakemake.config, snakemake.scriptdir)
    extended = None
    if snakemake.input.extended:
        # The diagnosis's extended model for Table 4's held-out columns.
        ext_series, ext_meta = load_run(*snakemake.input.extended)
        extended = (on_section(ext_series, ext_meta["segments"], comp["exclude_start_m"]), ext_meta)
    for name, (df, title, notes, used) in study_tables(runs, measured, p.qc_roads, p.trailer_roads, p.study, comp,
                                                       p.tables, extended, p.training_repeats).items():
        write_vehicle_table(df, out / f"{name}.csv", out / f"{name}.md", title, notes, params=used)
        write_sidecar(made_by, out / f"{name}.json", table=f"{name}.csv")
        log.info("%s: %d rows", name, len(df))
    summary = run_summary(runs)
    write_table(summary, snakemake.output.runs_csv, snakemake.output.runs_md, "Vehicle runs: stability and cost",
                "real_time_factor is simulated time over wall time of the job (one core); no_contact_fraction is "
                "that of the measured wheel.")
    log.info("%d runs, %d unstable", len(summary), int((~summary["stable"]).sum()))
