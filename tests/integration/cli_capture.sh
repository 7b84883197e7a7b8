#!/usr/bin/env bash
# mvalign-capture from the command line: a test source to its end with a JSON report and a
# recording; every kind of bad input an error that names it, exit status non-zero, nothing written.
set -uo pipefail
capture=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$capture" --help | grep -q "gst:PIPELINE" || fail "--help"
"$capture" --print-config | grep -q "^\[capture.aravis\]" || fail "--print-config has no [capture.aravis]"

# A test source, every frame kept (not live), recorded.
out=$("$capture" --source 'gst:videotestsrc num-buffers=45 ! video/x-raw,format=I420,width=160,height=120,framerate=30/1' \
  --publish tcp://127.0.0.1:0 --set capture.keep_all=false --record "$work/rec.mcap" --jpeg 2> "$work/err.log") || fail "test source: $(cat "$work/err.log")"
echo "$out" | grep -q '"published": ' || fail "no report: $out"
test -s "$work/rec.mcap" || fail "no recording"

expect_error() {  # expect_error WHAT PATTERN ARGS...
  local what=$1 pattern=$2
  shift 2
  "$capture" "$@" --publish tcp://127.0.0.1:0 --record "$work/bad.mcap" > "$work/out.log" 2> "$work/err.log"
  local rc=$?
  [ $rc -ne 0 ] || fail "$what: exit status 0"
  grep -q -- "$pattern" "$work/err.log" || fail "$what: expected '$pattern' in: $(cat "$work/err.log")"
  [ ! -s "$work/out.log" ] || fail "$what: wrote a report: $(cat "$work/out.log")"
  [ ! -e "$work/bad.mcap" ] || fail "$what: left a recording behind"
  echo "ok: $what -> $(head -c 200 "$work/err.log")"
}
echo "not a video" > "$work/notes.mp4"
expect_error "pipeline that fails to start" "/no/such/clip.mp4" --source 'gst:filesrc location=/no/such/clip.mp4 ! decodebin'
expect_error "element that does not exist" "nosuchelement" --source 'gst:videotestsrc ! nosuchelement'
expect_error "wrong pixel format" "videoconvert" --source 'gst:videotestsrc ! video/x-raw,format=RGBA'
expect_error "file that is not a video" "notes.mp4" --source "gst:filesrc location=$work/notes.mp4 ! decodebin"
# A truncated MP4 (its index is written last, so half a file has none).
if gst-launch-1.0 -q videotestsrc num-buffers=30 ! x264enc ! mp4mux ! filesink location="$work/clip.mp4" >/dev/null 2>&1; then
  head -c $(($(stat -c %s "$work/clip.mp4") / 2)) "$work/clip.mp4" > "$work/truncated.mp4"
  expect_error "truncated video file" "qtdemux" --source "gst:filesrc location=$work/truncated.mp4 ! decodebin"
fi
# Cut short with its index first (faststart): GStreamer plays the first half and ends quietly; the
# frames before the cut are sent and recorded, and the exit says the file was cut short.
if gst-launch-1.0 -q videotestsrc num-buffers=60 ! video/x-raw,format=I420,width=160,height=120 ! x264enc ! mp4mux faststart=true ! filesink location="$work/faststart.mp4" >/dev/null 2>&1; then
  head -c $(($(stat -c %s "$work/faststart.mp4") / 2)) "$work/faststart.mp4" > "$work/cut.mp4"
  "$capture" --source "gst:filesrc location=$work/cut.mp4 ! decodebin" --publish tcp://127.0.0.1:0 --set capture.wait_subscriber_s=0 \
    --record "$work/cut.mcap" > "$work/out.log" 2> "$work/err.log" && fail "a cut-short file: exit status 0"
  grep -q "cut short" "$work/err.log" || fail "a cut-short file: $(cat "$work/err.log")"
  grep -q "frames (those are sent and recorded)" "$work/err.log" || fail "a cut-short file does not say what was kept: $(cat "$work/err.log")"
  test -s "$work/cut.mcap" || fail "a cut-short file lost its recording"
  echo "ok: file cut short -> $(head -c 200 "$work/err.log")"
fi
expect_error "camera that does not exist" "No-Such-Camera" --source 'aravis:No-Such-Camera'
expect_error "V4L2 device that does not exist" "/dev/video-none" --source 'v4l2:/dev/video-none'
expect_error "unknown kind" "unknown kind 'usb'" --source 'usb:0'
expect_error "Aravis feature that is not Name=Value" "capture.aravis.features" --source 'aravis:Fake_1' --set 'capture.aravis.features=["Width"]'
echo "cli_capture: all passed"
