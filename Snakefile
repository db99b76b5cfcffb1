# roadtex: road texture measurements to simulation-ready roads (see README.md).
# Layout: config and schema validation here, rules per stage in workflow/rules/,
# thin entry points in scripts/, all logic in the roadtex package.

import os

from snakemake.utils import min_version, validate

min_version("9.0")


# The full study's config sits beside this file; --configfile merges over it, so a run
# in another working directory (-d) still starts from the complete defaults.
configfile: os.path.join(workflow.basedir, "config", "config.yaml")


validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/campaign.smk"
include: "workflow/rules/stereo.smk"
include: "workflow/rules/road.smk"
include: "workflow/rules/vehicle.smk"
include: "workflow/rules/friction.smk"
include: "workflow/rules/diagnosis.smk"
include: "workflow/rules/claims.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        campaign_targets(),
        road_targets(),
        stereo_targets(),
        "results/tables/road_summary.csv",
        "results/tables/road_summary.md",
        validation_targets(),
        vehicle_targets(),
        friction_targets(),
        diagnosis_targets(),
        "results/tables/claims.csv",
        "results/tables/claims.md",
        report_targets(),
