# A cluster on this machine: Snakemake's cluster-generic executor with a submit command that
# starts each job script in the background (as sbatch would queue it) and a status command
# that reports it running, done or failed. It exercises the cluster path (job scripts,
# submission, polling, failures) without a scheduler:
#   snakemake --profile profiles/fakecluster
# (plugin: snakemake-executor-plugin-cluster-generic, in the dev requirements).
# Paths of files in this folder are resolved against it by Snakemake.
executor: cluster-generic
cluster-generic-submit-cmd: submit.sh
cluster-generic-status-cmd: status.sh
jobs: 2
# Polling every second instead of every ten keeps small jobs quick.
seconds-between-status-checks: 1
latency-wait: 5
