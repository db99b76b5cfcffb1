# The campaign: generated from the virtual test site unless config.campaign.path
# points at a user's campaign (then nothing is generated). Generation is split in
# parts (core, stereo calibration, one stereo run per section) that run as parallel jobs.

if GENERATED:

    from roadtex.site.generate import campaign_files

    rule generate_campaign:
        output:
            [f"{CAMPAIGN_DIR}/{f}" for f in campaign_files(SITE_CONFIG, "core")],
        log:
            "results/logs/generate_campaign/core.log",
        benchmark:
            "results/benchmarks/generate_campaign/core.tsv"
        params:
            campaign=SITE_CONFIG,
            part="core",
            # the campaign folder, derived from the output (campaign.yaml sits at its top)
            out_dir=lambda w, output: str(Path(output[0]).parent),
        script:
            "../../scripts/generate_campaign.py"

    rule generate_stereo_calibration:
        output:
            [
                f"{CAMPAIGN_DIR}/{f}"
                for f in campaign_files(SITE_CONFIG, "stereo_calibration")
            ],
        log:
            "results/logs/generate_campaign/stereo_calibration.log",
        benchmark:
            "results/benchmarks/generate_campaign/stereo_calibration.tsv"
        params:
            campaign=SITE_CONFIG,
            part="stereo_calibration",
            # stereo/calibration/pairs.csv lies two folders below the campaign folder
            out_dir=lambda w, output: str(Path(output[0]).parents[2]),
        script:
            "../../scripts/generate_campaign.py"

    rule generate_stereo_run:
        output:
            pairs=f"{CAMPAIGN_DIR}/stereo/{{section}}/pairs.csv",
            truth=f"{CAMPAIGN_DIR}/truth/stereo/{{section}}_poses.csv",
        log:
            "results/logs/generate_campaign/stereo_{section}.log",
        benchmark:
            "results/benchmarks/generate_campaign/stereo_{section}.tsv"
        params:
            campaign=SITE_CONFIG,
            part=lambda w: f"stereo_{w.section}",
            out_dir=lambda w, output: str(Path(output.pairs).parents[2]),
        script:
            "../../scripts/generate_campaign.py"

    # The free-rolling repeats and the locked-wheel (skid) repeats (the same trailer towed
    # with both wheels braked): one rule each, one job per speed and repeat.
    for _tag in ("", "_locked"):

        rule:
            name:
                f"generate_wft{_tag}_run"
            output:
                log=f"{CAMPAIGN_DIR}/wft/trailer_{{speed}}kmh{_tag}_r{{repeat}}.csv",
                truth=multiext(
                    f"{CAMPAIGN_DIR}/truth/wft/trailer_{{speed}}kmh{_tag}_r{{repeat}}",
                    ".parquet",
                    ".json",
                ),
            log:
                f"results/logs/generate_campaign/wft_{{speed}}kmh{_tag}_r{{repeat}}.log",
            benchmark:
                f"results/benchmarks/generate_campaign/wft_{{speed}}kmh{_tag}_r{{repeat}}.tsv"
            wildcard_constraints:
                speed=r"[0-9.]+",
                repeat=r"[0-9]+",
            params:
                campaign=SITE_CONFIG,
                part=wft_part(_tag),
                out_dir=lambda w, output: str(Path(output.log).parents[1]),
            script:
                "../../scripts/generate_campaign.py"

    from roadtex.site.instruments import micro_campaign as _micro

    # The micro-texture bench (laser scans, drag tests, rubber rig, thermal camera):
    # one job per part, each listing its own files.
    for _part in _micro.parts(SITE_CONFIG):

        rule:
            name:
                f"generate_{_part}"
            output:
                [f"{CAMPAIGN_DIR}/{f}" for f in campaign_files(SITE_CONFIG, _part)],
            log:
                f"results/logs/generate_campaign/{_part}.log",
            benchmark:
                f"results/benchmarks/generate_campaign/{_part}.tsv"
            params:
                campaign=SITE_CONFIG,
                part=_part,
                out_dir=campaign_root(campaign_files(SITE_CONFIG, _part)[0]),
            script:
                "../../scripts/generate_campaign.py"
