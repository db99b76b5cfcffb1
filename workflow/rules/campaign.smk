# The campaign: generated from the virtual test site unless config.campaign.path
# points at a user's campaign (then nothing is generated).

if GENERATED:

    from roadtex.site.generate import campaign_files

    rule generate_campaign:
        output:
            [f"{CAMPAIGN_DIR}/{f}" for f in campaign_files(config["campaign"])],
        log:
            "results/logs/generate_campaign.log",
        benchmark:
            "results/benchmarks/generate_campaign.tsv"
        params:
            campaign={**config["campaign"], "seed": config["seed"]},
        script:
            "../../scripts/generate_campaign.py"
