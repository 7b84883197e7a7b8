#!/usr/bin/env bash
# The C++ unit tests and one mvalignd end-to-end session (mvalign-sim replay -> mvalignd -> the
# Python client, test_daemon_e2e.py) under a sanitizer, failing on any report:
#   bash tests/sanitize/run.sh asan   AddressSanitizer + UndefinedBehaviorSanitizer (and leaks)
#   bash tests/sanitize/run.sh tsan   ThreadSanitizer: the daemon's worker threads, the ZAP
#                                     handler, the capture and sync box threads
# Built with clang in build-asan/ or build-tsan/ (only the unit tests, mvalignd and mvalign-sim).
# Every report goes to a file in the build's sanitizer-logs/ as well; any file there fails the run.
# Third-party code we cannot fix (uninstrumented libraries) is named in tests/sanitize/*.supp.
set -uo pipefail
mode=${1:?usage: run.sh asan|tsan}
top=$(cd "$(dirname "$0")/../.." && pwd)
here=$top/tests/sanitize
build=${SANITIZE_BUILD_DIR:-$top/build-$mode}
case $mode in
  asan) flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer" ;;
  tsan) flags="-fsanitize=thread -fno-omit-frame-pointer" ;;
  *) echo "run.sh: unknown mode '$mode' (asan or tsan)"; exit 2 ;;
esac
start=$(date +%s)
# -O1 with line tables: fast enough to run, readable stacks, a quicker build than -O2 -g.
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Debug -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_DEBUG="-O1 -gline-tables-only" -DCMAKE_C_FLAGS_DEBUG="-O1 -gline-tables-only" \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_C_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
  -DMVALIGN_BENCH=OFF -DMVALIGN_FUZZ=OFF >/dev/null || exit 1
echo "== $mode: building the unit tests, mvalignd and mvalign-sim in $build"
cmake --build "$build" -j"$(nproc)" --target mvalign_unit_tests mvalignd mvalign-sim mvalign | grep -vE '^\[[0-9]+/[0-9]+\] ' || true
test -x "$build/tests/mvalign_unit_tests" || { echo "== $mode: build failed"; exit 1; }
built=$(date +%s)
echo "== $mode: built in $((built - start)) s"

logs=$build/sanitizer-logs
rm -rf "$logs" && mkdir -p "$logs"
export ASAN_OPTIONS="log_path=$logs/asan:detect_leaks=1:abort_on_error=0:detect_stack_use_after_return=0"
export LSAN_OPTIONS="suppressions=$here/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="log_path=$logs/ubsan:print_stacktrace=1:halt_on_error=1"
export TSAN_OPTIONS="log_path=$logs/tsan:suppressions=$here/tsan.supp:halt_on_error=0:second_deadlock_stack=1"
status=0

# Sanitizers slow code 2-15 x. ASan runs every unit test but the long accuracy runs of the
# aligners (their code runs in the daemon session below, and one session of each here); TSan the
# tests that have threads.
if [ "$mode" = tsan ]; then
  filters=('StreamMonitor*:InputHub*:Publisher*:ZapAuthenticator*:SyncBoxLink*:SimSyncBox*:GstSource*:AravisSource*:V4l2Source*:FrameSequence*')
else
  filters=('*:-OnlineAligner.*:OfflineAligner.*:Credibility.DifferentRoutinesAreNotCredible:Pairing.AnotherTakeIsApartAndTogetherAskedForIsQuestioned:CameraPose.McmcBeatsEpnpUnderOutliersAndSwaps'
           'OnlineAligner.CommitsEveryFrameOnceInOrderAndMatchesTheTruth:OfflineAligner.SimultaneousPairingMeetsThePaper')
fi
: > "$build/unit.log"
for filter in "${filters[@]}"; do
  echo "== $mode: unit tests ($filter)"
  (cd "$build/tests" && ./mvalign_unit_tests --gtest_filter="$filter" --gtest_brief=1) >> "$build/unit.log" 2>&1 || { status=1; tail -60 "$build/unit.log"; }
  grep -E "^\[  (PASSED|FAILED) " "$build/unit.log" | tail -2 || true
done
tested=$(date +%s)
echo "== $mode: unit tests took $((tested - built)) s"

echo "== $mode: an mvalignd session end to end (test_daemon_e2e.py::test_simultaneous_session_live)"
# Replayed and waited for at 1/5 (ASan) or 1/10 (TSan) of the usual pace: the code runs slower.
scale=5; [ "$mode" = tsan ] && scale=10
MVALIGN_TEST_TIME_SCALE=$scale MVALIGN_BUILD="$build" "$top/.venv/bin/python" -m pytest -q -x "$top/client/tests/test_daemon_e2e.py::test_simultaneous_session_live" \
  > "$build/e2e.log" 2>&1 || { status=1; tail -60 "$build/e2e.log"; }
tail -1 "$build/e2e.log"
echo "== $mode: the session took $(( $(date +%s) - tested )) s"

reports=$(find "$logs" -type f | wc -l)
if [ "$reports" -gt 0 ]; then
  echo "== $mode: $reports sanitizer report(s):"
  for f in "$logs"/*; do echo "--- $f"; head -80 "$f"; done
  status=1
fi
if [ $status -eq 0 ]; then echo "== $mode: clean ($(( $(date +%s) - start )) s)"; else echo "== $mode: FAILED"; fi
exit $status
