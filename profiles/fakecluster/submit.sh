#!/usr/bin/env bash
# Stand-in for sbatch: run the job script ($1, written by Snakemake) in the background on this
# machine and print a job id. Its output goes to $ROADTEX_FAKECLUSTER_DIR/<id>.out and its exit
# status to <id>.exit, which status.sh reads.
set -euo pipefail
dir="${ROADTEX_FAKECLUSTER_DIR:-${TMPDIR:-/tmp}/roadtex-fakecluster-$(id -u)}"
mkdir -p "$dir"
id="job$(date +%s%N)$$"
# Detached from this script's stdout: Snakemake reads the id until the stream closes.
( bash "$1" > "$dir/$id.out" 2>&1; echo $? > "$dir/$id.exit.tmp"; mv "$dir/$id.exit.tmp" "$dir/$id.exit" ) \
    < /dev/null > /dev/null 2>&1 &
echo "$id"
