"""End to end on pixels: the simulator's rendered video through filesrc -> mvalign-capture ->
mvalign-client detect (MediaPipe) -> mvalignd (the mocap as the reference file) -> results,
scored against the session's truth."""

import json
import subprocess
import sys

import numpy as np
import pytest

from daemon_tools import Daemon
from sim_tools import free_port, program
from test_daemon_e2e import errors
from test_detect import mediapipe_or_skip

SECONDS = 60


def test_rendered_session_through_capture_detect_and_mvalignd(tmp_path, request):
    mediapipe_or_skip()
    session = tmp_path / "session"
    subprocess.run([program("mvalign-sim", "sim/mvalign-sim"), "synth", "--out", str(session), "--duration", str(SECONDS), "--video",
                    "--no-openpose", "--no-recording"], check=True, timeout=600, stdout=subprocess.DEVNULL)
    capture_ep, detect_ep = f"tcp://127.0.0.1:{free_port()}", f"tcp://127.0.0.1:{free_port()}"
    d = Daemon(tmp_path, session / "camera.yml", f"alignment.reference={session / 'mocap.c3d'}", f'inputs.endpoints=["{detect_ep}"]')
    request.addfinalizer(lambda: d.__exit__())
    detect = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "detect", "--subscribe", capture_ep, "--publish", detect_ep, "--keep-all"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    capture = subprocess.Popen([program("mvalign-capture", "daemon/app/mvalign-capture"), "--source",
                                f"gst:filesrc location={session / 'video.avi'} ! decodebin", "--publish", capture_ep, "--set", "capture.wait_subscriber_s=60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    request.addfinalizer(lambda: [p.kill() for p in (detect, capture) if p.poll() is None])
    d.pump(1.0)
    capture_out, capture_err = capture.communicate(timeout=600)
    detect_out, detect_err = detect.communicate(timeout=120)
    assert capture.returncode == 0, capture_err
    assert detect.returncode == 0, detect_err[-2000:]
    report, counts = json.loads(capture_out.strip().splitlines()[-1]), json.loads(detect_out.strip().splitlines()[-1])
    frames = report["published"]
    truth_frames = sum(1 for _ in open(session / "truth.csv")) - 1
    assert frames == truth_frames and counts["published"] == frames and report["capture_dropped"] == 0, (truth_frames, report, counts)
    for _ in range(60):  # the results queued while the chain ran, and the commit at the end of the stream
        d.pump(1.0)
        if len(d.by_frame) >= frames:
            break
    assert len(d.by_frame) == frames, f"{len(d.by_frame)} committed results of {frames} frames"
    d.stop()
    spatial, median_ms, _ = errors(d.by_frame, session / "truth.csv")
    print(f"rendered {SECONDS} s through capture, MediaPipe and mvalignd: {counts['detected_frames']}/{frames} frames detected, "
          f"spatial mean {spatial:.1f} px (median {errors.median_px:.1f}) from the true joints, temporal median {median_ms:.1f} ms")
    assert median_ms < 100
    assert spatial < 30
