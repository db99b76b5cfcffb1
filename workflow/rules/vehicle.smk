# Vehicle stage: quarter car and trailer runs over the road grids (one job per
# vehicle, road resolution, speed and tyre resolution), the measured wheel forces
# in the run-series format, Tables 2-5 (Eq. 22) and force plots.


rule simulate_vehicle:
    input:
        manifest=MANIFEST,
        grid=lambda w: f"results/road/{VEHICLE_SECTIONS[w.vehicle]}/grid_{w.res}mm.npz",
    output:
        series="results/vehicle/{vehicle}/{res}mm_{speed}kmh_{tyre}/series.parquet",
        meta="results/vehicle/{vehicle}/{res}mm_{speed}kmh_{tyre}/run.json",
    log:
        "results/logs/simulate_vehicle/{vehicle}_{res}mm_{speed}kmh_{tyre}.log",
    benchmark:
        "results/benchmarks/simulate_vehicle/{vehicle}_{res}mm_{speed}kmh_{tyre}.tsv"
    wildcard_constraints:
        vehicle="quarter_car|trailer",
        res=r"[0-9.]+",
        speed=r"[0-9.]+",
        tyre="half|standard|double",
    threads: 1
    params:
        section=lambda w: VEHICLE_SECTIONS[w.vehicle],
        vehicle=VEHICLE,
    script:
        "../../scripts/simulate_vehicle.py"


rule import_wft:
    input:
        manifest=MANIFEST,
        log=wft_file,
    output:
        series="results/vehicle/measured/{measurement}/series.parquet",
        meta="results/vehicle/measured/{measurement}/run.json",
    log:
        "results/logs/import_wft/{measurement}.log",
    benchmark:
        "results/benchmarks/import_wft/{measurement}.tsv"
    script:
        "../../scripts/import_wft.py"


rule vehicle_tables:
    input:
        runs=vehicle_run_files(),
        measured=measured_run_files(),
        extended=extended_run_files(),
    output:
        [
            f"results/tables/{t}.{ext}"
            for t in VEHICLE_TABLES
            for ext in ("csv", "md", "json")
        ],
        runs_csv="results/tables/vehicle_runs.csv",
        runs_md="results/tables/vehicle_runs.md",
    log:
        "results/logs/vehicle_tables.log",
    benchmark:
        "results/benchmarks/vehicle_tables.tsv"
    params:
        comparison=VEHICLE["comparison"],
        study=VEHICLE["study"],
        qc_roads=vehicle_roads("quarter_car"),
        trailer_roads=vehicle_roads("trailer"),
        tables=VEHICLE_TABLES,
        training_repeats=DIAG_MACRO["training_repeats"],
    script:
        "../../scripts/vehicle_tables.py"


rule plot_vehicle:
    input:
        runs=vehicle_run_files(),
        measured=measured_run_files(),
    output:
        for_report(vehicle_figures(), "3 Vehicle"),
    log:
        "results/logs/plot_vehicle.log",
    params:
        study=VEHICLE["study"],
        qc_roads=vehicle_roads("quarter_car"),
        trailer_roads=vehicle_roads("trailer"),
        max_shift_m=VEHICLE["comparison"]["max_shift_mm"] * 1e-3,
        lead_m=VEHICLE["comparison"]["exclude_start_m"],
    script:
        "../../scripts/plot_vehicle.py"
