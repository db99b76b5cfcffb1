# Diagnosis stage (docs/diagnosis.md): sensitivity runs of the trailer's baseline
# model (one job each), the macro diagnosis of the measured wheel forces and the
# extended model's re-simulation.
# Only when the campaign has what the diagnosis needs (common.smk, _macro_plan).
if MACRO_PLAN is not None:

    # The model's runs the candidates need, one job each: the free-rolling sensitivities of
    # the force channels (the baseline with one term perturbed) and the locked-wheel (skid)
    # runs of the skid channel (its baseline and the sensitivities its candidates need).
    for _rule, _kind, _plan, _locked in (
        ("diagnosis_sensitivity", "sensitivity", "runs", False),
        ("diagnosis_skid_run", "skid", "skid", True),
    ):

        rule:
            name:
                _rule
            input:
                manifest=MANIFEST,
                grid=lambda w: f"results/road/{TRAILER_SECTION}/grid_{MACRO_PLAN['res']}mm.npz",
            output:
                series=f"results/diagnosis/macro/{_kind}/{{run}}/series.parquet",
                meta=f"results/diagnosis/macro/{_kind}/{{run}}/run.json",
            log:
                f"results/logs/{_rule}/{{run}}.log",
            benchmark:
                f"results/benchmarks/{_rule}/{{run}}.tsv"
            params:
                extension=model_run_extension(_plan),
                section=TRAILER_SECTION,
                vehicle=VEHICLE,
                speed_kmh=lambda w: float(MACRO_PLAN["speed"]),
                tyre=DIAG_MACRO["tyre_resolution"],
                res=lambda w: float(MACRO_PLAN["res"]),
                locked=_locked,
            script:
                "../../scripts/simulate_extension.py"

    rule diagnose_macro:
        input:
            baseline=lambda w: [
                f"{MACRO_PLAN['baseline']}/{f}" for f in ("series.parquet", "run.json")
            ],
            measured=measured_run_files(),
            sensitivities=macro_sensitivity_files(),
            skid_measured=measured_run_files(
                WFT_LOCKED_RUNS if MACRO_PLAN["skid"] else []
            ),
            skid_runs=skid_run_files(),
        output:
            report="results/diagnosis/macro.json",
            csv="results/tables/diagnosis_macro.csv",
            md="results/tables/diagnosis_macro.md",
        log:
            "results/logs/diagnose_macro.log",
        benchmark:
            "results/benchmarks/diagnose_macro.tsv"
        params:
            macro=DIAG_MACRO,
            comparison=VEHICLE["comparison"],
            z=DIAGNOSIS["significance_z"],
            min_gain_pct=DIAGNOSIS["min_gain_pct"],
            max_causes=DIAGNOSIS["max_causes"],
        script:
            "../../scripts/diagnose_macro.py"

    rule simulate_extended:
        input:
            manifest=MANIFEST,
            grid=lambda w: f"results/road/{TRAILER_SECTION}/grid_{MACRO_PLAN['res']}mm.npz",
            diagnosis="results/diagnosis/macro.json",
        output:
            series="results/diagnosis/macro/extended/series.parquet",
            meta="results/diagnosis/macro/extended/run.json",
        log:
            "results/logs/simulate_extended.log",
        benchmark:
            "results/benchmarks/simulate_extended.tsv"
        params:
            section=TRAILER_SECTION,
            vehicle=VEHICLE,
            speed_kmh=lambda w: float(MACRO_PLAN["speed"]),
            tyre=DIAG_MACRO["tyre_resolution"],
            res=lambda w: float(MACRO_PLAN["res"]),
            locked=False,
        script:
            "../../scripts/simulate_extension.py"

    rule plot_diagnosis:
        input:
            report="results/diagnosis/macro.json",
            baseline=lambda w: [
                f"{MACRO_PLAN['baseline']}/{f}" for f in ("series.parquet", "run.json")
            ],
            extended=extended_run_files(),
            measured=measured_run_files(),
        output:
            for_report(
                [
                    "results/figures/diagnosis/macro.png",
                    "results/figures/diagnosis/macro_causes.png",
                ],
                "5 Diagnosis",
            ),
        log:
            "results/logs/plot_diagnosis.log",
        params:
            comparison=VEHICLE["comparison"],
        script:
            "../../scripts/plot_diagnosis.py"


# The micro diagnosis: the drag tests against the friction estimate (one job: the shift
# tables re-run the estimator from the window spectra, 0.1 s per estimate).
if MICRO_PLAN is not None:

    rule diagnose_micro:
        input:
            estimates=native_estimate_files(),
            spectra=[
                f"results/friction/spectra/{s}/{FRICTION_PLAN['surfaces'][s]['native']}mm.npz"
                for s in FRICTION_SURFACES
            ],
            positions=expand(
                "results/friction/experiment/{surface}/positions.parquet",
                surface=FRICTION_SURFACES,
            ),
            temperatures="results/friction/thermal/temperatures.csv",
            rubber="results/friction/rubber/rubber.json",
            areas="results/friction/rubber/contact_area.csv",
        output:
            report="results/diagnosis/micro.json",
            extended="results/diagnosis/micro_extended.parquet",
            csv="results/tables/diagnosis_micro.csv",
            md="results/tables/diagnosis_micro.md",
        log:
            "results/logs/diagnose_micro.log",
        benchmark:
            "results/benchmarks/diagnose_micro.tsv"
        params:
            micro=DIAG_MICRO,
            friction=FRICTION,
            model=MICRO_PLAN,
            surfaces=FRICTION_SURFACES,
            z=DIAGNOSIS["significance_z"],
            min_gain_pct=DIAGNOSIS["min_gain_pct"],
            max_causes=DIAGNOSIS["max_causes"],
        script:
            "../../scripts/diagnose_micro.py"

    rule plot_diagnosis_micro:
        input:
            report="results/diagnosis/micro.json",
            extended="results/diagnosis/micro_extended.parquet",
        output:
            for_report(
                [
                    "results/figures/diagnosis/micro.png",
                    "results/figures/diagnosis/micro_causes.png",
                ],
                "5 Diagnosis",
            ),
        log:
            "results/logs/plot_diagnosis_micro.log",
        script:
            "../../scripts/plot_diagnosis_micro.py"


if GENERATED and (MACRO_PLAN is not None or MICRO_PLAN is not None):

    rule validate_diagnosis:
        input:
            **(
                {
                    "macro": "results/diagnosis/macro.json",
                    # The road's own modelled ramps against the true ones (their lean across).
                    "truth_surface": f"{CAMPAIGN_DIR}/truth/surfaces/{TRAILER_SECTION}.npz",
                    "road_grid": f"results/road/{TRAILER_SECTION}/grid_{MACRO_PLAN['res']}mm.npz",
                    "baseline_meta": f"{MACRO_PLAN['baseline']}/run.json",
                }
                if MACRO_PLAN is not None
                else {}
            ),
            **(
                {"micro": "results/diagnosis/micro.json"}
                if MICRO_PLAN is not None
                else {}
            ),
            effects=f"{CAMPAIGN_DIR}/truth/effects.yaml",
        output:
            csv="results/tables/diagnosis_validation.csv",
            md="results/tables/diagnosis_validation.md",
        log:
            "results/logs/validate_diagnosis.log",
        params:
            cross_slope_surfaces=DIAG_MACRO["cross_slope_surfaces"],
            tyre=VEHICLE.get("tyre", {}),
            tyre_resolution=DIAG_MACRO["tyre_resolution"],
        script:
            "../../scripts/validate_diagnosis.py"
