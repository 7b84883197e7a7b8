#!/usr/bin/env bash
# Installs what is missing (Debian packages, the client's Python venv) and builds mvalign.
# Idempotent and quick when nothing changed. Sourced by .ci/main.sh and .ci/test.sh.
set -euo pipefail
top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${MVALIGN_BUILD_DIR:-$top/build}

# 1. Debian packages (.ci/debian-packages.txt is the one list of native dependencies).
mapfile -t wanted < <(grep -vE '^\s*(#|$)' "$top/.ci/debian-packages.txt")
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "== installing ${#missing[@]} Debian packages: ${missing[*]}"
  if [ "$(id -u)" != 0 ]; then echo "run as root to install packages (apt-get)"; exit 1; fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# 2. The Python client in a venv (the machine's python3 may be pyenv's; Debian's python3-*
#    modules are not used).
venv=$top/.venv
stamp=$venv/.mvalign-installed
if [ ! -x "$venv/bin/python" ] || [ "$top/client/pyproject.toml" -nt "$stamp" ]; then
  echo "== creating the Python venv in $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q --upgrade pip
  "$venv/bin/pip" install -q -e "$top/client[test,detect,lsl,qtm,natnet,batch]"
  touch "$stamp"
fi

# 3. Build (warnings are errors here, as in CI).
cmake -S "$top" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMVALIGN_WERROR=ON >/dev/null
echo "== building in $build"
cmake --build "$build" -j"$(nproc)" | grep -vE '^\[[0-9]+/[0-9]+\] ' || true
test -x "$build/daemon/app/mvalign"
