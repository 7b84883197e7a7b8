"""End to end on pixels: a video file through filesrc -> mvalign-capture -> mvalign-client detect
(MediaPipe) -> mvalignd (the mocap as the reference file) -> results: the simulator's rendered
session scored against its truth, and the real Pose2Sim clip's camera 4 against its Qualisys
calibration (mocap triangulated from cameras 1-3, frame-synchronised)."""

import json
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from daemon_tools import Daemon
from sim_tools import free_port, program
from test_daemon_e2e import errors
from test_detect import POSE2SIM, mediapipe_or_skip

SECONDS = 60


def run_chain(tmp_path, request, video, calibration, *settings):
    """The video through capture, MediaPipe and mvalignd; the daemon (stopped) with every frame's
    committed result, and the number of frames the capture published."""
    capture_ep, detect_ep = f"tcp://127.0.0.1:{free_port()}", f"tcp://127.0.0.1:{free_port()}"
    d = Daemon(tmp_path, calibration, *settings, f'inputs.endpoints=["{detect_ep}"]')
    request.addfinalizer(lambda: d.__exit__())
    detect = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "detect", "--subscribe", capture_ep, "--publish", detect_ep, "--keep-all"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    capture = subprocess.Popen([program("mvalign-capture", "daemon/app/mvalign-capture"), "--source",
                                f"gst:filesrc location={video} ! decodebin", "--publish", capture_ep, "--set", "capture.wait_subscriber_s=60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    request.addfinalizer(lambda: [p.kill() for p in (detect, capture) if p.poll() is None])
    d.pump(1.0)
    capture_out, capture_err = capture.communicate(timeout=600)
    detect_out, detect_err = detect.communicate(timeout=120)
    assert capture.returncode == 0, capture_err
    assert detect.returncode == 0, detect_err[-2000:]
    report, counts = json.loads(capture_out.strip().splitlines()[-1]), json.loads(detect_out.strip().splitlines()[-1])
    frames = report["published"]
    assert counts["published"] == frames and report["capture_dropped"] == 0, (report, counts)
    for _ in range(60):  # the results queued while the chain ran, and the commit at the end of the stream
        d.pump(1.0)
        if len(d.by_frame) >= frames:
            break
    assert len(d.by_frame) == frames, f"{len(d.by_frame)} committed results of {frames} frames; status: {d.statuses[-1].message if d.statuses else 'none'}"
    d.stop()
    return d, frames, counts


def test_rendered_session_through_capture_detect_and_mvalignd(tmp_path, request):
    mediapipe_or_skip()
    session = tmp_path / "session"
    subprocess.run([program("mvalign-sim", "sim/mvalign-sim"), "synth", "--out", str(session), "--duration", str(SECONDS), "--video",
                    "--no-openpose", "--no-recording"], check=True, timeout=600, stdout=subprocess.DEVNULL)
    d, frames, counts = run_chain(tmp_path, request, session / "video.avi", session / "camera.yml", f"alignment.reference={session / 'mocap.c3d'}")
    assert frames == sum(1 for _ in open(session / "truth.csv")) - 1, "every frame of the file"
    spatial, median_ms, _ = errors(d.by_frame, session / "truth.csv")
    print(f"rendered {SECONDS} s through capture, MediaPipe and mvalignd: {counts['detected_frames']}/{frames} frames detected, "
          f"spatial mean {spatial:.1f} px (median {errors.median_px:.1f}) from the true joints, temporal median {median_ms:.1f} ms")
    assert median_ms < 100
    assert spatial < 30


def qualisys_camera(path, serial):
    """cam_from_world rotation and centre [m] of one camera of a Qualisys .qca.txt: the file's r
    is camera-from-world on OpenGL's camera axes (y up, z backwards; flipping y and z gives
    OpenCV's), its x, y, z the centre [mm]."""
    for cam in ET.parse(path).getroot().iter("camera"):
        if cam.get("serial") == serial:
            t = cam.find("transform").attrib
            r = np.array([[float(t[f"r{i}{j}"]) for j in (1, 2, 3)] for i in (1, 2, 3)])
            return np.diag([1.0, -1.0, -1.0]) @ r, np.array([float(t[k]) for k in "xyz"]) / 1000
    raise KeyError(serial)


def rotation_of(q):
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def test_pose2sim_clip_through_capture_detect_and_mvalignd(tmp_path, request):
    """The 1.7 s hardware-synchronised clip (100 frames at 60 fps): camera 4's video through the
    chain, the mocap triangulated from cameras 1-3's OpenPose joints given as the reference, frame
    i at mocap frame i (alignment.frame_sync); only the camera is estimated, from camera 4's
    intrinsics. Its pose against the Qualisys calibration's, its projections against MediaPipe's."""
    mediapipe_or_skip()
    if not POSE2SIM.exists():
        pytest.skip(f"real data not found: {POSE2SIM}")
    mocap = tmp_path / "mocap.trc"
    views = [a for cam in ("cam01", "cam02", "cam03") for a in ("--view", f"{cam}={POSE2SIM / 'openpose_body25b' / cam}")]
    subprocess.run([program("mvalign", "daemon/app/mvalign"), "triangulate", "--calibration", str(POSE2SIM / "Calib.qca.txt"), *views,
                    "--rate", "60", "--out", str(mocap)], check=True, timeout=120, stdout=subprocess.DEVNULL)
    d, frames, counts = run_chain(tmp_path, request, POSE2SIM / "videos" / "cam04.mp4", POSE2SIM / "Calib.qca.txt", "camera.name=cam04",
                                  "camera.video_rate_hz=60", f"alignment.reference={mocap}", "alignment.frame_sync=true")
    assert frames == 100
    truth_R, truth_centre = qualisys_camera(POSE2SIM / "Calib.qca.txt", "cam04")
    last = d.by_frame[max(d.by_frame)]
    R = rotation_of(np.asarray(last.cam_from_world_q, float))
    centre = -R.T @ np.asarray(last.cam_from_world_t_m, float)
    rotation_deg = np.degrees(np.arccos(np.clip((np.trace(R @ truth_R.T) - 1) / 2, -1, 1)))
    centre_m = float(np.linalg.norm(centre - truth_centre))
    residual = np.concatenate([r.residual_px[r.residual_px >= 0] for r in d.by_frame.values()])
    times = np.array([d.by_frame[i].mocap_time_s for i in sorted(d.by_frame)])
    print(f"Pose2Sim camera 4 through capture, MediaPipe and mvalignd (frame-synchronised): {counts['detected_frames']}/{frames} frames detected, "
          f"camera {rotation_deg:.2f} deg and {centre_m:.3f} m from the Qualisys calibration, projected joints a median "
          f"{np.median(residual):.1f} px from MediaPipe's ({residual.size} joints)")
    assert np.allclose(np.diff(times), 1 / 60, atol=1e-6), "frame i at mocap frame i"
    assert rotation_deg < 5 and centre_m < 0.3
    assert np.median(residual) < 25
    assert any("frame-synchronised" in s.message for s in d.statuses)
