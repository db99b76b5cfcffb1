# The report's views of the result tables (roadtex/report/table_pages.py): one HTML page per
# table, each with its caption; `snakemake --report results/report.html` collects them with
# the figures the stage rules mark for the report.


rule report_tables:
    input:
        [f for t in REPORT_TABLES.values() for f in t.values()],
    output:
        **{
            name: report(
                f"results/report/tables/{name}.html",
                caption=f"../report/tables/{name}.rst",
                category="6 Tables",
                subcategory=REPORT_TABLE_GROUPS[name],
                labels={"table": name},
            )
            for name in REPORT_TABLES
        },
    log:
        "results/logs/report_tables.log",
    params:
        tables=REPORT_TABLES,
    script:
        "../../scripts/report_tables.py"
