"""Rule friction_tables: Tables 6-9 (Eq. 22), the estimator/rubber comparison and the estimate conditions."""

from pathlib import Path

import pandas as pd

from roadtex.friction.study import CONDITIONS_NOTE, CONDITIONS_TITLE, load_estimates, study_layout, study_tables
from roadtex.logs import log_to
from roadtex.provenance import provenance, write_sidecar
from roadtex.tables.diagnosis_tables import micro_extended_columns
from roadtex.tables.friction_tables import write_friction_table
from roadtex.tables.markdown import write_table

with log_to(snakemake.log[0]) as log:
    p = snakemake.params
    estimates, conditions = load_estimates(snakemake.input.estimates)
    experiments = {s: (pd.read_parquet(pos), pd.read_parquet(tr))
                   for s, pos, tr in zip(p.surfaces, snakemake.input.positions, snakemake.input.trends)}
    out = Path(snakemake.output.models_csv).parent
    tables = study_tables(estimates, experiments, p.tables, p.names)
    if snakemake.input.extended:
        tables = micro_extended_columns(tables, pd.read_parquet(snakemake.input.extended[0]), experiments,
                                        study_layout(estimates, p.tables["resolution_displacement_mm"]),
                                        p.micro_model)
    made_by = provenance(snakemake.config, snakemake.scriptdir)
    for name, (df, title, notes) in tables.items():
        write = write_table if name == "friction_models" else write_friction_table
        write(df, out / f"{name}.csv", out / f"{name}.md", title, notes)
        if name in p.names:
            write_sidecar(made_by, out / f"{name}.json", table=f"{name}.csv")
        log.info("%s: %d rows", name, len(df))
    write_table(conditions, snakemake.output.conditions_csv, snakemake.output.conditions_md, CONDITIONS_TITLE,
                CONDITIONS_NOTE)
    log.info("%d estimates", len(conditions))
