#!/usr/bin/env bash
# Stand-in for a scheduler's status query: "running" until the job has written its exit
# status, then "success" or "failed".
set -euo pipefail
dir="${ROADTEX_FAKECLUSTER_DIR:-${TMPDIR:-/tmp}/roadtex-fakecluster-$(id -u)}"
if [ -f "$dir/$1.exit" ]; then
    if [ "$(cat "$dir/$1.exit")" = 0 ]; then echo success; else echo failed; fi
else
    echo running
fi
