"""Rule report_tables: every result table as an HTML page for the Snakemake report."""

from roadtex.atomic import write_atomic
from roadtex.logs import log_to
from roadtex.report.table_pages import table_page

with log_to(snakemake.log[0]) as log:
    for name, files in snakemake.params.tables.items():
        page = table_page(files["csv"], files["md"], files.get("sidecar"))
        write_atomic(snakemake.output[name], lambda fh: fh.write(page), binary=False)
        log.info("%s: page written", name)
