#!/usr/bin/env bash
# Regenerates client/mvalign/proto from proto/mvalign.fbs with the installed flatc, with the
# binary schema (mvalign.bfbs) that the client's recordings carry (MCAP flatbuffer profile).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
flatc --python -o "$tmp" "$here/../proto/mvalign.fbs"
rm -rf "$here/mvalign/proto"
cp -r "$tmp/mvalign/proto" "$here/mvalign/proto"
flatc --binary --schema -o "$here/mvalign/proto" "$here/../proto/mvalign.fbs"
rm -rf "$tmp"
echo "regenerated $here/mvalign/proto"
