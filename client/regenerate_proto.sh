#!/usr/bin/env bash
# Regenerates client/mvalign/proto from proto/mvalign.fbs with the installed flatc.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
flatc --python -o "$tmp" "$here/../proto/mvalign.fbs"
rm -rf "$here/mvalign/proto"
cp -r "$tmp/mvalign/proto" "$here/mvalign/proto"
rm -rf "$tmp"
echo "regenerated $here/mvalign/proto"
