# Stereo road measurement: calibration, dense correlation per section, registration,
# interpolation to the road grid with modelled ramps, and (generated campaigns only)
# the accuracy against the truth.

if STEREO_SECTIONS:

    rule stereo_calibrate:
        input:
            manifest=MANIFEST,
            pairs=STEREO_CALIBRATION,
        output:
            "results/stereo/calibration.json",
        log:
            "results/logs/stereo_calibrate.log",
        benchmark:
            "results/benchmarks/stereo_calibrate.tsv"
        params:
            calibration=config["stereo"]["calibration"],
        script:
            "../../scripts/stereo_calibrate.py"

    if USE_FLATNESS:

        rule stereo_flatness:
            input:
                manifest=MANIFEST,
                pairs=STEREO_FLATNESS,
                calibration="results/stereo/calibration.json",
            output:
                "results/stereo/disparity_bias.json",
            log:
                "results/logs/stereo_flatness.log",
            benchmark:
                "results/benchmarks/stereo_flatness.tsv"
            threads: 1
            params:
                stereo={
                    k: config["stereo"][k]
                    for k in ("calibration", "correlation", "flatness")
                },
            script:
                "../../scripts/stereo_flatness.py"

    rule stereo_clouds:
        input:
            unpack(stereo_clouds_inputs),
        output:
            "results/stereo/{section}/clouds.npz",
        log:
            "results/logs/stereo_clouds/{section}.log",
        benchmark:
            "results/benchmarks/stereo_clouds/{section}.tsv"
        # One thread: OpenCV's parallel loops change float summation order between runs,
        # and a second section's job uses the other core anyway.
        threads: 1
        params:
            stereo={k: config["stereo"][k] for k in ("calibration", "correlation")},
        script:
            "../../scripts/stereo_clouds.py"

    rule stereo_road:
        input:
            manifest=MANIFEST,
            pairs=stereo_pairs,
            calibration="results/stereo/calibration.json",
            clouds="results/stereo/{section}/clouds.npz",
        output:
            grid="results/stereo/{section}/grid.npz",
            poses="results/stereo/{section}/poses.csv",
            report="results/stereo/{section}/report.json",
        log:
            "results/logs/stereo_road/{section}.log",
        benchmark:
            "results/benchmarks/stereo_road/{section}.tsv"
        params:
            stereo={
                k: config["stereo"][k]
                for k in ("registration", "interpolation", "ramp_model")
            },
            seed=config["seed"],
        script:
            "../../scripts/stereo_road.py"


if GENERATED and STEREO_SECTIONS:

    rule validate_stereo:
        input:
            calibration="results/stereo/calibration.json",
            rig=f"{CAMPAIGN_DIR}/truth/stereo/rig.json",
            grid="results/stereo/{section}/grid.npz",
            poses="results/stereo/{section}/poses.csv",
            truth=f"{CAMPAIGN_DIR}/truth/surfaces/{{section}}.npz",
            labels=f"{CAMPAIGN_DIR}/truth/surfaces/{{section}}_labels.npy",
            true_poses=f"{CAMPAIGN_DIR}/truth/stereo/{{section}}_poses.csv",
        output:
            "results/validation/stereo_{section}.json",
        log:
            "results/logs/validate_stereo/{section}.log",
        script:
            "../../scripts/validate_stereo.py"

    rule measurement_accuracy:
        input:
            [
                f"results/validation/stereo_{s}.json"
                for s in ROAD_SECTIONS
                if road_source(s) == "stereo"
            ],
        output:
            csv="results/tables/measurement_accuracy.csv",
            md="results/tables/measurement_accuracy.md",
            png=report(
                "results/figures/measurement_accuracy.png",
                caption="../report/figures/measurement_accuracy.rst",
                category="2 Measurement accuracy",
            ),
        log:
            "results/logs/measurement_accuracy.log",
        script:
            "../../scripts/measurement_accuracy.py"
