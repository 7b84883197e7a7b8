#!/usr/bin/env bash
# The libusb link against umockdev recordings of the box (see syncbox_usb_test.cpp).
# Returns 77 (skipped) only where umockdev itself cannot run here.
set -euo pipefail
test_bin=$1
command -v umockdev-run >/dev/null || { echo "umockdev-run not installed (.ci/debian-packages.txt lists umockdev)"; exit 77; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for scenario in session garbage version; do
  mkdir -p "$work/$scenario"
  "$test_bin" script "$scenario" "$work/$scenario"
  timeout 60 umockdev-run --device "$work/$scenario/box.umockdev" --ioctl "/dev/bus/usb/001/002=$work/$scenario/box.ioctl" \
    -- "$test_bin" run "$scenario"
done
# The box plugged in while the link waits for it (the session scenario's recording).
rc=0
timeout 60 umockdev-wrapper "$test_bin" hotplug "$work/session" || rc=$?
if [ $rc -ne 0 ] && [ $rc -ne 77 ]; then exit $rc; fi
echo "syncbox usb: all scenarios as expected"
