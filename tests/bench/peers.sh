#!/usr/bin/env bash
# Runs mvalign's benchmarks and their peers in one run, on the same machine and (for DTW) the same
# data. Installs the peers into .venv-bench (PyPI: dtaidistance, filterpy, tslearn).
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
bench="$top/build/tests/bench/mvalign_bench"
venv="$top/.venv-bench"
[ -x "$venv/bin/python" ] || { python3 -m venv "$venv" && "$venv/bin/pip" install -q dtaidistance filterpy tslearn numpy; }
data=$(mktemp)
trap 'rm -f "$data"' EXIT
"$venv/bin/python" "$top/tests/bench/peers.py" dtw "$data"
"$bench" dtw-file "$data"
"$venv/bin/python" "$top/tests/bench/peers.py" clean
"$bench" clean
"$venv/bin/python" "$top/tests/bench/peers.py" ctw
"$bench" ctw
"$bench" pipeline
