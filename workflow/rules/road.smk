# Road products: import the measured road, subsample, spectra/ISO class/IRI,
# OpenCRG export, figures and the summary table. Each (section, resolution) is a job.


rule import_road:
    input:
        manifest=MANIFEST,
        road=road_file,
    output:
        "results/road/{section}/grid_{res}mm.npz",
    log:
        "results/logs/import_road/{section}_{res}mm.log",
    benchmark:
        "results/benchmarks/import_road/{section}_{res}mm.tsv"
    wildcard_constraints:
        res=_regex_alternatives(_NATIVE_SET),
    params:
        source=lambda w: road_source(w.section),
    script:
        "../../scripts/import_road.py"


rule subsample_road:
    input:
        native_grid,
    output:
        "results/road/{section}/grid_{res}mm.npz",
    log:
        "results/logs/subsample_road/{section}_{res}mm.log",
    benchmark:
        "results/benchmarks/subsample_road/{section}_{res}mm.tsv"
    wildcard_constraints:
        res=_regex_alternatives(_COARSE_SET),
    params:
        method=config["road"]["subsample_method"],
        min_valid_fraction=config["road"]["block_min_valid_fraction"],
    script:
        "../../scripts/subsample_road.py"


rule road_metrics:
    input:
        "results/road/{section}/grid_{res}mm.npz",
    output:
        psd="results/road/{section}/psd_{res}mm.parquet",
        psd2d="results/road/{section}/psd2d_{res}mm.parquet",
        metrics="results/road/{section}/metrics_{res}mm.json",
    log:
        "results/logs/road_metrics/{section}_{res}mm.log",
    benchmark:
        "results/benchmarks/road_metrics/{section}_{res}mm.tsv"
    params:
        psd=config["road"]["psd"],
        iri=config["road"]["iri"],
    script:
        "../../scripts/road_metrics.py"


rule export_crg:
    input:
        "results/road/{section}/grid_{res}mm.npz",
    output:
        "results/road/{section}/road_{res}mm.crg",
    log:
        "results/logs/export_crg/{section}_{res}mm.log",
    benchmark:
        "results/benchmarks/export_crg/{section}_{res}mm.tsv"
    params:
        fill_holes=config["road"]["crg"]["fill_holes"],
    script:
        "../../scripts/export_crg.py"


rule plot_road:
    input:
        grid="results/road/{section}/grid_{res}mm.npz",
        psd="results/road/{section}/psd_{res}mm.parquet",
        metrics="results/road/{section}/metrics_{res}mm.json",
    output:
        report(
            "results/figures/road_{section}_{res}mm.png",
            caption="../report/figures/road.rst",
            category="1 Roads",
            labels={"section": "{section}", "resolution": "{res} mm"},
        ),
    log:
        "results/logs/plot_road/{section}_{res}mm.log",
    benchmark:
        "results/benchmarks/plot_road/{section}_{res}mm.tsv"
    script:
        "../../scripts/plot_road.py"


rule road_summary:
    input:
        [
            f"results/road/{s}/metrics_{r}mm.json"
            for s in ROAD_SECTIONS
            for r in road_resolutions(s)
        ],
    output:
        csv="results/tables/road_summary.csv",
        md="results/tables/road_summary.md",
    log:
        "results/logs/road_summary.log",
    script:
        "../../scripts/road_summary.py"


if GENERATED:

    rule validate_road:
        input:
            grid=native_grid,
            truth=f"{CAMPAIGN_DIR}/truth/surfaces/{{section}}.npz",
        output:
            "results/validation/road_{section}.json",
        log:
            "results/logs/validate_road/{section}.log",
        script:
            "../../scripts/validate_road.py"
