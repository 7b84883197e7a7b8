#!/usr/bin/env bash
# The main job on the built-in default session (the 5-minute simultaneous Taiji take of
# mvalign-sim, with its rendered video and ground truth): set up and build, then
#  1. offline: `mvalign align` on the session's files, evaluated against the truth;
#  2. live: mvalign-sim replays the session into mvalignd at 20 x real time while mvalign-client
#     shows a summary in the terminal and records the results; then the live results are
#     evaluated against the truth, plotted, and drawn on the video (overlay.mp4).
# Outputs in build/sample-session/ (MVALIGN_OUT overrides); MVALIGN_PORT_BASE moves the ports.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
source "$top/.ci/setup.sh"
bin="$top/build"
cli="$bin/daemon/app/mvalign"
client="$top/.venv/bin/mvalign-client"
out=${MVALIGN_OUT:-$top/build/sample-session}
port=${MVALIGN_PORT_BASE:-5700}
session="$out/session" aligned="$out/aligned" live="$out/live"
rm -rf "$live" && mkdir -p "$live"

echo "== the built-in session"
"$cli" sample "$session" --video

echo "== offline: mvalign align"
"$cli" align --mocap "$session/mocap.c3d" --keypoints "$session/keypoints.csv" \
  --camera "$session/camera.yml" --out "$aligned"
"$cli" eval --truth "$session/truth.csv" "$aligned"

echo "== live: mvalign-sim replay -> mvalignd -> mvalign-client"
input="tcp://127.0.0.1:$((port - 99))"
endpoints=(--control "tcp://127.0.0.1:$port" --results "tcp://127.0.0.1:$((port + 1))"
           --status "tcp://127.0.0.1:$((port + 2))" --preview "tcp://127.0.0.1:$((port + 3))")
"$bin/daemon/app/mvalignd" --set "camera.calibration=$session/camera.yml" --set "inputs.endpoints=[\"$input\"]" \
  --set "recording.path=$live/daemon.mcap" --set inputs.stall_s=1 \
  --set "outputs.control=tcp://127.0.0.1:$port" --set "outputs.results=tcp://127.0.0.1:$((port + 1))" \
  --set "outputs.status=tcp://127.0.0.1:$((port + 2))" --set "outputs.preview=tcp://127.0.0.1:$((port + 3))" &
daemon=$!
trap 'kill $daemon 2>/dev/null || true' EXIT
"$client" record "$live/results.mcap" "${endpoints[@]}" > "$live/record.log" &
recorder=$!
sleep 1
"$bin/sim/mvalign-sim" replay "$session/session.mcap" --endpoint "$input" --speed 20 --topics /mocap,/keypoints \
  > "$live/replay.json" &
replayer=$!
"$client" watch --until-idle 3 "${endpoints[@]}"   # the terminal summary, every 2 s until the results stop
wait $replayer
"$client" status "${endpoints[@]}" || true
kill -TERM $recorder && wait $recorder || true
kill -TERM $daemon && wait $daemon || true
trap - EXIT
cat "$live/record.log"

echo "== live results against the truth"
"$client" export "$live/results.mcap" --out "$live/aligned"
"$cli" eval --truth "$session/truth.csv" "$live/aligned"
"$client" plot "$live/results.mcap" --out "$live/aligned" > /dev/null
"$cli" overlay --alignment "$live/aligned" --video "$session/video.avi" --out "$live/aligned/overlay.mp4"
echo "offline: $aligned/report.md; live: $live/aligned/ (plots, overlay.mp4), recording $live/daemon.mcap"
