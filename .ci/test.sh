#!/usr/bin/env bash
# Every test: set up, build, then ctest (C++ unit, integration, real-data, schema checks),
# pytest (Python client), a bounded libFuzzer run of every parser, and sanitizer builds.
set -uo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
source "$top/.ci/setup.sh" || exit 1
set +e
status=0

echo "== ctest"
(cd "$top/build" && ctest -j"$(nproc)" --output-on-failure --timeout 600) || status=1

echo "== pytest"
MVALIGN_BIN="$top/build/daemon/app/mvalign" MVALIGN_BUILD="$top/build" "$top/.venv/bin/python" -m pytest -q "$top/client/tests" || status=1

# CI fuzzes each parser for 20 s; a local rerun for 5 s (set FUZZ_SECONDS to choose).
if [ "${CI:-}" = true ]; then fuzz_seconds=${FUZZ_SECONDS:-20}; else fuzz_seconds=${FUZZ_SECONDS:-5}; fi
echo "== fuzz ($fuzz_seconds s per parser)"
FUZZ_SECONDS=$fuzz_seconds bash "$top/tests/fuzz/run.sh" || status=1

# The unit tests and a daemon session again under AddressSanitizer + UBSan, then ThreadSanitizer
# (tests/sanitize/run.sh; MVALIGN_SANITIZE=0 leaves them out of a local run).
if [ "${MVALIGN_SANITIZE:-1}" != 0 ]; then
  for mode in asan tsan; do
    echo "== sanitizer: $mode"
    bash "$top/tests/sanitize/run.sh" "$mode" || status=1
  done
fi

if [ $status -eq 0 ]; then echo "== all tests passed"; else echo "== some tests FAILED"; fi
exit $status
