"""The simulator's rendered video through `gst:filesrc`: every frame of the file, once, with the
file's presentation times (frame i at i / rate), as mvalign-capture records them (a file keeps
every frame: with nobody subscribed, the recording still has them all)."""

import subprocess

import numpy as np

import mvalign
from sim_tools import program


def test_rendered_video_through_filesrc(tmp_path):
    subprocess.run([program("mvalign-sim", "sim/mvalign-sim"), "synth", "--out", str(tmp_path), "--duration", "10", "--fps", "30",
                    "--video", "--no-openpose", "--no-recording"], check=True, timeout=300, stdout=subprocess.DEVNULL)
    truth_frames = sum(1 for _ in open(tmp_path / "truth.csv")) - 1
    rec = tmp_path / "capture.mcap"
    r = subprocess.run([program("mvalign-capture", "daemon/app/mvalign-capture"), "--source", f"gst:filesrc location={tmp_path / 'video.avi'} ! decodebin",
                        "--publish", "tcp://127.0.0.1:0", "--set", "capture.wait_subscriber_s=0", "--record", str(rec)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    frames = [m.message.payload for m in mvalign.Recording(rec).records(("/video",))]
    assert len(frames) == truth_frames, f"{len(frames)} frames captured, the file has {truth_frames}"
    assert [f.index for f in frames] == list(range(truth_frames))
    t = np.array([f.exposure_start_t_ns for f in frames]) * 1e-9
    assert all(f.clock == "media_time" for f in frames)
    np.testing.assert_allclose(t, np.arange(truth_frames) / 30, atol=1e-6)
    assert (frames[0].width, frames[0].height) == (1920, 1080)
