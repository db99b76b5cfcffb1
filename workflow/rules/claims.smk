# The claims scorecard (roadtex/tables/claims.py): the thesis's quantitative conclusions
# against this study's Tables 2-9, from whichever stages the config runs.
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
        # the folder of the thesis's tables, from the inputs where there are any
        thesis_dir=lambda w, input: (
            str(Path(input.thesis[0]).parent) if input.thesis else THESIS_TABLES_DIR
        ),
    script:
        "../../scripts/claims_scorecard.py"
