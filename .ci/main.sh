#!/usr/bin/env bash
# The main job on the built-in default session: set up, build, then run mvalign on it.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
source "$top/.ci/setup.sh"
out=${MVALIGN_OUT:-$top/build/sample-session}
"$top/build/daemon/app/mvalign" inspect --sample "$out"
