"""Rule friction_experiment: a surface's drag runs, mu on 1 mm positions and the trend lines."""

from pathlib import Path

from roadtex.campaign.manifest import load_campaign
from roadtex.friction.campaign_inputs import block_and_line, drag_logs
from roadtex.friction.experiment import position_grid, run_summary, surface_experiment
from roadtex.logs import log_to

with log_to(snakemake.log[0]) as log:
    campaign = load_campaign(Path(snakemake.input.manifest).parent, check_files=False)
    surface = snakemake.wildcards.surface
    p = snakemake.params.experiment
    logs = drag_logs(campaign, surface)
    line = block_and_line(campaign, surface)
    grid = position_grid(line["x_start_m"], line["x_end_m"], float(p["position_step_mm"]) * 1e-3)
    runs = run_summary(logs, float(p["min_fz_N"]))
    positions, trend = surface_experiment(logs, grid, float(p["min_fz_N"]))
    log.info("%s: %d runs, mu steady %.3f-%.3f, %d positions", surface, len(runs), runs["mu_steady"].min(),
             runs["mu_steady"].max(), grid.size)
    runs.to_csv(snakemake.output.runs, index=False)
    positions.to_parquet(snakemake.output.positions, index=False)
    trend.to_parquet(snakemake.output.trend, index=False)
