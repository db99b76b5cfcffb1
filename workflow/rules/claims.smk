# The claims scorecard (roadtex/tables/claims.py): the thesis's quantitative conclusions
# against this study's Tables 2-9, from whichever stages the config runs.
from roadtex.tables.claims import thesis_files

THESIS_TABLES_DIR = os.path.join(
    workflow.basedir, config["claims"]["thesis_tables_dir"]
)


def claims_tables():
    out = [f"results/tables/{t}.csv" for t in VEHICLE_TABLES + FRICTION_TABLES]
    if VEHICLE_TABLES:
        out.append("results/tables/vehicle_runs.csv")
    if FRICTION_TABLES:
        out += [
            "results/tables/friction_conditions.csv",
            "results/friction/thermal/temperatures.csv",
        ]
    return out


rule claims_scorecard:
    input:
        ours=claims_tables(),
        # The thesis's tables where they are (a change re-runs the scorecard; none: its column stays empty).
        thesis=thesis_files(THESIS_TABLES_DIR),
    output:
        csv="results/tables/claims.csv",
        md="results/tables/claims.md",
    log:
        "results/logs/claims_scorecard.log",
    params:
        thesis_dir=THESIS_TABLES_DIR,
    script:
        "../../scripts/claims_scorecard.py"
