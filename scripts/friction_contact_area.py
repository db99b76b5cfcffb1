"""Rule friction_contact_area: the tread block's contact area per displacement from the imprints."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import contact_areas
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    areas = contact_areas(campaign)
    for row in areas.itertuples():
        log.info("%s: %.3g mm -> %.1f mm2", row.measurement, row.displacement_mm, row.contact_area_m2 * 1e6)
    areas.to_csv(snakemake.output[0], index=False)
