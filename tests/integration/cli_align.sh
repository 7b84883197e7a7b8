#!/usr/bin/env bash
# The CLI end to end on the built-in session: sample -> align -> eval, with checks on the outputs.
set -euo pipefail
cli=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
"$cli" sample "$work/session" >/dev/null
"$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/session/keypoints.csv" \
  --camera "$work/session/camera.yml" --out "$work/aligned" > "$work/align.log" 2> "$work/progress.log"
for f in alignment.csv alignment.json report.md detected.csv warp.png residual_over_time.png within_d.png per_joint.png; do test -s "$work/aligned/$f" || { echo "missing $f"; exit 1; }; done
head -1 "$work/aligned/alignment.csv" | grep -q '^video_frame,mocap_time_s,r_shoulder_x,r_shoulder_y,r_elbow_x' || { echo "bad csv header"; exit 1; }
rows=$(($(wc -l < "$work/aligned/alignment.csv") - 1))
want=$(($(wc -l < "$work/session/truth.csv") - 1))
[ "$rows" -eq "$want" ] || { echo "expected $want rows, got $rows"; exit 1; }
grep -q '"format": "mvalign-alignment"' "$work/aligned/alignment.json"
"$cli" eval --truth "$work/session/truth.csv" "$work/aligned" > "$work/eval.txt"
cat "$work/eval.txt"
for f in eval_warp.png eval_error_over_time.png eval_within_d.png; do test -s "$work/aligned/$f" || { echo "eval did not write $f"; exit 1; }; done
# The aligned joints must beat the raw detections and locate every joint; the warp must be
# within a video frame at the median.
python3 - "$work/eval.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
row = [l for l in text.splitlines() if l.startswith("| all joints")][0].split("|")
raw_mean, ours_mean, ours_located = float(row[2].split("+-")[0]), float(row[5].split("+-")[0]), float(row[7])
median_ms = float(re.search(r"median \|error\| ([0-9.]+)", text).group(1))
assert ours_mean < raw_mean, (ours_mean, raw_mean)
assert ours_mean < 8.5, ours_mean
assert ours_located == 100.0, ours_located
assert median_ms < 33.4, median_ms
# eval.json holds the same figures as the text.
import json, pathlib
e = json.loads((pathlib.Path(sys.argv[1]).parent / "aligned" / "eval.json").read_text())
assert abs(e["spatial_px"]["mean"] - ours_mean) < 0.05 and abs(e["detections_px"]["mean"] - raw_mean) < 0.05, e
assert abs(e["temporal_ms"]["median_abs"] - median_ms) < 0.05, e
print("cli_align: ok")
PY
# Recorded together, decided from the data, said on the terminal and in the report.
grep -q "recorded together (decided from the data)" "$work/align.log" || { echo "the built-in session is not decided together"; cat "$work/align.log"; exit 1; }
grep -q '"together": true' "$work/aligned/alignment.json"
grep -q "^## Credibility: credible" "$work/aligned/report.md"
# Known timing: the built-in video starts 3 s into the mocap; the first 10 s with --sync, then
# with the truth as a time map (an alignment.csv layout), each to the millisecond.
head -302 "$work/session/keypoints.csv" > "$work/first10.csv"
"$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/first10.csv" --camera "$work/session/camera.yml" \
  --sync --sync-offset 3 --out "$work/synced" > "$work/sync.log" 2>&1
grep -q "with the known timing (--sync)" "$work/sync.log" || { echo "no known timing"; cat "$work/sync.log"; exit 1; }
"$cli" eval --truth "$work/session/truth.csv" "$work/synced" | grep -q "median |error| 0.0," || { echo "--sync is not the truth"; exit 1; }
"$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/first10.csv" --camera "$work/session/camera.yml" \
  --time-map "$work/session/truth.csv" --out "$work/mapped" > /dev/null 2>&1
"$cli" eval --truth "$work/session/truth.csv" "$work/mapped" | grep -q "median |error| 0.0," || { echo "--time-map is not the truth"; exit 1; }
# A time map that goes back in time: refused, naming the file and line.
printf 'video_frame,mocap_time_s\n0,3.0\n1,2.9\n' > "$work/back.csv"
if "$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/first10.csv" --camera "$work/session/camera.yml" \
  --time-map "$work/back.csv" --out "$work/x" 2> "$work/err.txt"; then echo "align accepted a time map that goes back"; exit 1; fi
grep -q "back.csv:3: mocap time" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
if "$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/first10.csv" --pairing both --out "$work/x" 2> "$work/err.txt"; then
  echo "align accepted --pairing both"; exit 1
fi
grep -q "offline.pairing must be auto, together or apart" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
echo "cli_align timing: ok"
# The same detections as MediaPipe Pose landmarks (JSON Lines, normalised to the 1920x1080
# image) align as well as the keypoints CSV does.
python3 - "$work/session/keypoints.csv" "$work/pose.jsonl" <<'PY'
import csv, json, sys
# Canonical joint -> MediaPipe Pose landmark (the neck is the shoulders' mean there: not written).
index = {"r_shoulder": 12, "r_elbow": 14, "r_wrist": 16, "l_shoulder": 11, "l_elbow": 13, "l_wrist": 15, "r_hip": 24,
         "r_knee": 26, "r_ankle": 28, "l_hip": 23, "l_knee": 25, "l_ankle": 27, "head": 0}
rows = [r for r in csv.reader(l for l in open(sys.argv[1]) if not l.startswith("#"))]
header, frames = rows[0], rows[1:]
with open(sys.argv[2], "w") as out:
    for number, row in enumerate(frames):
        assert int(row[0]) == number, "frames from 0, none missing"
        landmarks = [{"x": 0.0, "y": 0.0, "z": 0.0, "visibility": 0.0} for _ in range(33)]
        for joint, i in index.items():
            x, y, c = (row[header.index(f"{joint}_{k}")] for k in "xyc")
            if x and float(c) > 0:
                landmarks[i] = {"x": float(x) / 1920, "y": float(y) / 1080, "z": 0.0, "visibility": float(c)}
        out.write(json.dumps({"landmark": landmarks}) + "\n")
PY
"$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/pose.jsonl" --image-size 1920x1080 --rate 30 \
  --camera "$work/session/camera.yml" --out "$work/mediapipe" > /dev/null 2>&1
"$cli" eval --truth "$work/session/truth.csv" "$work/mediapipe" > "$work/eval_mediapipe.txt"
python3 - "$work/eval_mediapipe.txt" <<'PY'
import re, sys
text = open(sys.argv[1]).read()
ours = float([l for l in text.splitlines() if l.startswith("| all joints")][0].split("|")[5].split("+-")[0])
median_ms = float(re.search(r"median \|error\| ([0-9.]+)", text).group(1))
assert ours < 8.5 and median_ms < 33.4, (ours, median_ms)
print(f"cli_align mediapipe: ok ({ours:.2f} px, median {median_ms:.1f} ms)")
PY
# The method's options: printed as TOML, set from a file and the command line, refused by name.
"$cli" align --print-config > "$work/options.toml"
python3 -c "import sys, tomllib; d = tomllib.load(open(sys.argv[1], 'rb')); assert d['offline']['max_iterations'] == 5 and 'mcmc' in d['offline']" "$work/options.toml"
printf '[offline]\nmax_iterations = 2\n' > "$work/two_rounds.toml"
"$cli" align --config "$work/two_rounds.toml" --set offline.mcmc.seed=3 --print-config > "$work/options2.toml"
grep -q '^max_iterations = 2$' "$work/options2.toml" && grep -q '^seed = 3$' "$work/options2.toml"
if "$cli" align --set offline.band_s=-1 --print-config 2> "$work/err.txt"; then echo "align accepted a negative band"; exit 1; fi
grep -q "offline.band_s must be > 0" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
"$cli" align --help > "$work/help.txt" && grep -q -- "--set KEY=VALUE" "$work/help.txt"
# Bad input: a clear message and a non-zero exit.
if "$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/nothing" --out "$work/x" 2> "$work/err.txt"; then
  echo "align accepted a missing keypoints path"; exit 1
fi
grep -q "no such file or folder" "$work/err.txt"
if "$cli" align --mocap "$work/session/mocap.c3d" --keypoints "$work/session/keypoints.csv" --rate 60 \
    --camera "$work/session/camera.yml" --out "$work/x" 2> "$work/err.txt"; then
  echo "align accepted --rate 60 for a keypoints file that states 30 Hz"; exit 1
fi
grep -q "disagrees with .*keypoints.csv, which states 30.* Hz" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
# The overlay on the session's rendered video.
if [ "${MVALIGN_SKIP_VIDEO:-0}" != 1 ]; then
  "$cli" sample "$work/video_session" --duration 40 --video >/dev/null
  "$cli" align --mocap "$work/video_session/mocap.c3d" --keypoints "$work/video_session/openpose" --rate 30 \
    --camera "$work/video_session/camera.yml" --video "$work/video_session/video.avi" --out "$work/overlay" \
    > "$work/overlay.log" 2>/dev/null
  frames=$(($(wc -l < "$work/video_session/truth.csv") - 1))
  grep -q "overlay.mp4 ($frames frames)" "$work/overlay.log" || { echo "overlay not written"; cat "$work/overlay.log"; exit 1; }
  test -s "$work/overlay/overlay.mp4"
  head -c 32 "$work/overlay/overlay.mp4" | grep -q "avc1" || { echo "overlay.mp4 is not H.264"; exit 1; }
  echo "cli_align overlay: ok"
  # Frame rates that disagree stop with a message naming both, before any alignment.
  if "$cli" align --mocap "$work/video_session/mocap.c3d" --keypoints "$work/video_session/openpose" --rate 25 \
      --camera "$work/video_session/camera.yml" --video "$work/video_session/video.avi" --out "$work/x" 2> "$work/err.txt"; then
    echo "align accepted a 25 Hz rate for a 30 Hz video"; exit 1
  fi
  grep -q "frame rates disagree: .*video.avi runs at 30.* Hz, the keypoints at 25.* Hz" "$work/err.txt" || { cat "$work/err.txt"; exit 1; }
  echo "cli_align rates: ok"
fi
