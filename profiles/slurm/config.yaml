# A real SLURM cluster (pip install snakemake-executor-plugin-slurm; docs/clusters.md):
#   snakemake --profile profiles/slurm
# Run it from a login node inside the clone; the results/ folder must be on a file system
# the compute nodes share. Adjust the account and partition to your site.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
default-resources:
  slurm_account: "your_account"
  slurm_partition: "your_partition"
  runtime: 30        # minutes; most jobs take seconds to a few minutes (docs/performance.md)
  mem_mb: 2000
  cpus_per_task: 1
set-resources:
  # the longest and largest jobs of the full study (results/benchmarks/ of a run)
  stereo_clouds:
    runtime: 60
    mem_mb: 6000
  stereo_road:
    mem_mb: 6000
  diagnose_micro:
    runtime: 60
  generate_stereo_run:
    runtime: 60
    mem_mb: 4000
