# The claims scorecard (roadtex/tables/claims.py): the thesis's quantitative conclusions
# against this study's Tables 2-9, from whichever stages the config runs.


def claims_tables():
    return [f"results/tables/{t}.csv" for t in VEHICLE_TABLES + FRICTION_TABLES]


rule claims_scorecard:
    input:
        claims_tables(),
    output:
        csv="results/tables/claims.csv",
        md="results/tables/claims.md",
    log:
        "results/logs/claims_scorecard.log",
    params:
        thesis_dir=os.path.join(workflow.basedir, config["claims"]["thesis_tables_dir"]),
    script:
        "../../scripts/claims_scorecard.py"
