#!/usr/bin/env bash
# The main job on the built-in default session: set up, build, write the session (the 5-minute
# simultaneous Taiji take of mvalign-sim), align the mocap to the video joints, and evaluate the
# result against the session's ground truth.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
source "$top/.ci/setup.sh"
cli="$top/build/daemon/app/mvalign"
out=${MVALIGN_OUT:-$top/build/sample-session}
"$cli" sample "$out/session"
"$cli" align --mocap "$out/session/mocap.c3d" --keypoints "$out/session/keypoints.csv" \
  --camera "$out/session/camera.yml" --out "$out/aligned"
"$cli" eval --truth "$out/session/truth.csv" "$out/aligned"
echo "report: $out/aligned/report.md"
