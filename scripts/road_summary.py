"""Rule road_summary: one row per road and resolution (results/tables/road_summary.csv and .md)."""

from roadtex.logs import log_to
from roadtex.tables.markdown import write_table
from roadtex.tables.road_summary import read_metrics, road_summary

with log_to(snakemake.log[0]):
    table = road_summary(read_metrics(snakemake.input))
    write_table(table, snakemake.output.csv, snakemake.output.md, title="Road summary")
