#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each for FUZZ_SECONDS
# (default 20) from seeds made of the committed test inputs. Exits non-zero on any finding.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
build=${FUZZ_BUILD_DIR:-$top/build-fuzz}
seconds=${FUZZ_SECONDS:-20}
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DMVALIGN_FUZZ=ON -DMVALIGN_TESTS=OFF -DMVALIGN_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link" \
  -DCMAKE_C_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fsanitize=fuzzer-no-link" -DMVALIGN_FIRMWARE=OFF >/dev/null
cmake --build "$build" -j"$(nproc)" >/dev/null
seeds=$build/fuzz-seeds
rm -rf "$seeds"
declare -A globs=(
  [c3d]="*.c3d" [bvh]="*.bvh" [trc]="*.trc" [point_csv]="*_points.csv" [keypoints_csv]="*keypoints*.csv"
  [openpose]="*openpose*.json" [json]="*.json" [toml]="*.toml" [calibration]="*.qca.txt *.yml *_panoptic.json"
  [envelope]="*.mva" [mcap]="*.mcap" [syncbox]="*.sbx")
status=0
for name in c3d bvh trc point_csv keypoints_csv openpose json toml calibration envelope mcap syncbox; do
  mkdir -p "$seeds/$name" "$build/fuzz-corpus/$name"
  for g in ${globs[$name]}; do
    find "$top/tests/data" "$top/build/tests/sample" -name "$g" -size -200k -exec cp {} "$seeds/$name/" \; 2>/dev/null || true
  done
  echo "fuzz_$name: ${seconds}s from $(ls "$seeds/$name" | wc -l) seeds"
  if ! "$build/tests/fuzz/fuzz_$name" -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 \
       -print_final_stats=0 "$build/fuzz-corpus/$name" "$seeds/$name" > "$build/fuzz_$name.log" 2>&1; then
    echo "fuzz_$name FAILED; see $build/fuzz_$name.log"; tail -40 "$build/fuzz_$name.log"; status=1
  else
    grep -E "^#[0-9]+.*DONE" "$build/fuzz_$name.log" | tail -1 || true
  fi
done
exit $status
