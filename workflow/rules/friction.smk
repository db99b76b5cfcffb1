# Friction stage (docs/friction.md): laser scans to window spectra (one job per surface
# and scan resolution), the rubber, contact areas and thermal camera, the force-table
# experiments per surface, one estimate per surface, displacement, speed and resolution,
# Tables 6-9 and figures.

from roadtex.friction.study import spectra_config


rule friction_scan:
    input:
        manifest=MANIFEST,
        scan=lambda w: FRICTION_PLAN["surfaces"][w.surface]["scan"],
    output:
        scan="results/friction/scans/{surface}/native.npz",
        meta="results/friction/scans/{surface}/native.json",
    log:
        "results/logs/friction_scan/{surface}.log",
    benchmark:
        "results/benchmarks/friction_scan/{surface}.tsv"
    params:
        scan=FRICTION["scan"],
    script:
        "../../scripts/friction_scan.py"


rule friction_resample:
    input:
        scan="results/friction/scans/{surface}/native.npz",
    output:
        scan="results/friction/scans/{surface}/resampled_{res}mm.npz",
    log:
        "results/logs/friction_resample/{surface}_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_resample/{surface}_{res}mm.tsv"
    params:
        step_m=lambda w: float(w.res) * 1e-3,
        order=FRICTION["scan"]["resample_order"],
    script:
        "../../scripts/friction_resample.py"


rule friction_spectra:
    input:
        manifest=MANIFEST,
        scan=friction_scan_file,
    output:
        spectra="results/friction/spectra/{surface}/{res}mm.npz",
        psd="results/friction/spectra/{surface}/{res}mm_psd.csv",
    log:
        "results/logs/friction_spectra/{surface}_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_spectra/{surface}_{res}mm.tsv"
    params:
        # only what shapes the spectra: a friction-model setting leaves them alone
        estimate=spectra_config(FRICTION["estimate"]),
    script:
        "../../scripts/friction_spectra.py"


rule friction_contact_area:
    input:
        manifest=MANIFEST,
        imprints=FRICTION_PLAN["imprints"],
    output:
        "results/friction/rubber/contact_area.csv",
    log:
        "results/logs/friction_contact_area.log",
    script:
        "../../scripts/friction_contact_area.py"


rule friction_rubber:
    input:
        manifest=MANIFEST,
        logs=FRICTION_PLAN["hysteresis"],
        areas="results/friction/rubber/contact_area.csv",
    output:
        damping="results/friction/rubber/damping.csv",
        rubber="results/friction/rubber/rubber.json",
    log:
        "results/logs/friction_rubber.log",
    params:
        rubber=FRICTION["rubber"],
    script:
        "../../scripts/friction_rubber.py"


rule friction_thermal_calibration:
    input:
        manifest=MANIFEST,
        series=FRICTION_PLAN["calibration"],
    output:
        fit="results/friction/thermal/calibration.json",
        points="results/friction/thermal/calibration_points.csv",
    log:
        "results/logs/friction_thermal_calibration.log",
    script:
        "../../scripts/friction_thermal_calibration.py"


rule friction_temperatures:
    input:
        manifest=MANIFEST,
        fit="results/friction/thermal/calibration.json",
        frames=[
            f
            for s in FRICTION_SURFACES
            for f in FRICTION_PLAN["surfaces"][s]["frames"]
        ],
    output:
        "results/friction/thermal/temperatures.csv",
    log:
        "results/logs/friction_temperatures.log",
    script:
        "../../scripts/friction_temperatures.py"


rule friction_experiment:
    input:
        manifest=MANIFEST,
        logs=lambda w: FRICTION_PLAN["surfaces"][w.surface]["logs"],
    output:
        runs="results/friction/experiment/{surface}/runs.csv",
        positions="results/friction/experiment/{surface}/positions.parquet",
        trend="results/friction/experiment/{surface}/trend.parquet",
    log:
        "results/logs/friction_experiment/{surface}.log",
    benchmark:
        "results/benchmarks/friction_experiment/{surface}.tsv"
    params:
        experiment=FRICTION["experiment"],
    script:
        "../../scripts/friction_experiment.py"


rule friction_estimate:
    input:
        spectra="results/friction/spectra/{surface}/{res}mm.npz",
        rubber="results/friction/rubber/rubber.json",
        areas="results/friction/rubber/contact_area.csv",
        runs="results/friction/experiment/{surface}/runs.csv",
        temperatures="results/friction/thermal/temperatures.csv",
    output:
        estimate="results/friction/estimate/{surface}/d{d}mm_v{v}mpm_{res}mm.parquet",
        meta="results/friction/estimate/{surface}/d{d}mm_v{v}mpm_{res}mm.json",
    log:
        "results/logs/friction_estimate/{surface}_d{d}mm_v{v}mpm_{res}mm.log",
    benchmark:
        "results/benchmarks/friction_estimate/{surface}_d{d}mm_v{v}mpm_{res}mm.tsv"
    params:
        estimate=FRICTION["estimate"],
        rubber=FRICTION["rubber"],
        temperature_source=FRICTION["temperature_source"],
    script:
        "../../scripts/friction_estimate.py"


rule friction_tables:
    input:
        estimates=[
            estimate_file(k, e)
            for k in friction_estimates()
            for e in ("parquet", "json")
        ],
        positions=expand(
            "results/friction/experiment/{surface}/positions.parquet",
            surface=FRICTION_SURFACES,
        ),
        trends=expand(
            "results/friction/experiment/{surface}/trend.parquet",
            surface=FRICTION_SURFACES,
        ),
        extended=micro_extended_files(),
    output:
        [
            f"results/tables/{t}.{ext}"
            for t in FRICTION_TABLES
            for ext in ("csv", "md", "json")
        ],
        models_csv="results/tables/friction_models.csv",
        models_md="results/tables/friction_models.md",
        conditions_csv="results/tables/friction_conditions.csv",
        conditions_md="results/tables/friction_conditions.md",
    log:
        "results/logs/friction_tables.log",
    params:
        tables=FRICTION["tables"],
        surfaces=FRICTION_SURFACES,
        names=FRICTION_TABLES,
        micro_model=(
            ""
            if MICRO_PLAN is None
            else f"mu_{MICRO_PLAN['estimator']}_{MICRO_PLAN['rubber_model']}"
        ),
    script:
        "../../scripts/friction_tables.py"


rule plot_friction:
    input:
        points="results/friction/thermal/calibration_points.csv",
        fit="results/friction/thermal/calibration.json",
        temperatures="results/friction/thermal/temperatures.csv",
        damping="results/friction/rubber/damping.csv",
        rubber="results/friction/rubber/rubber.json",
        areas="results/friction/rubber/contact_area.csv",
        scans=expand(
            "results/friction/scans/{surface}/native.npz", surface=FRICTION_SURFACES
        ),
        positions=expand(
            "results/friction/experiment/{surface}/positions.parquet",
            surface=FRICTION_SURFACES,
        ),
        trends=expand(
            "results/friction/experiment/{surface}/trend.parquet",
            surface=FRICTION_SURFACES,
        ),
        estimates=[
            estimate_file(k, e)
            for k in friction_estimates()
            for e in ("parquet", "json")
        ],
        tables=[f"results/tables/{t}.csv" for t in FRICTION_TABLES],
    output:
        for_report(friction_figures(), "4 Friction"),
    log:
        "results/logs/plot_friction.log",
    params:
        surfaces=FRICTION_SURFACES,
        tables=FRICTION["tables"],
        estimate=FRICTION["estimate"],
    script:
        "../../scripts/plot_friction.py"
