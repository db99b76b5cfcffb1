"""Rule friction_spectra: top-topography spectra of every block position along a scan's drag line."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import block_and_line, check_drag_line
from roadtex.friction.estimate import window_spectra
from roadtex.friction.scan import read_scan, top_psd_table
from roadtex.friction.study import spectra_params
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    geometry = block_and_line(campaign, snakemake.wildcards.surface)
    # Dropouts were bridged once, at the scan's own step (friction_scan): a gap limit in points
    # applied again here would bridge longer gaps on coarser scans.
    params = spectra_params(snakemake.params.estimate, None, geometry)
    scan = read_scan(snakemake.input.scan)
    check_drag_line(campaign, snakemake.wildcards.surface, scan, geometry)
    spectra = window_spectra(scan, params)
    counts = {int(s): int((spectra.status == s).sum()) for s in set(spectra.status.tolist())}
    log.info("%d windows of %.0f x %.0f mm at %.4g mm; status counts %s", len(spectra),
             params.block_length_m * 1e3, params.block_width_m * 1e3, scan.dx_m * 1e3, counts)
    spectra.save(snakemake.output.spectra)
    table = top_psd_table(scan, params.cut_fraction_of_rms, params.psd_bins, window=params.psd_window,
                          area_correction=params.area_correction)
    table.to_csv(snakemake.output.psd, index=False)
