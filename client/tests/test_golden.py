"""The committed golden buffers (tests/data/golden, written by the C++ encoder) decode to the
values of tests/unit/golden_messages.hpp; and what Python encodes, C++ reads."""

import os
import pathlib
import random
import shutil
import subprocess

import numpy as np
import pytest

import mvalign

ROOT = pathlib.Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden"


def load(name: str) -> mvalign.Message:
    return mvalign.decode((GOLDEN / f"{name}.mva").read_bytes())


def test_every_golden_file_decodes():
    files = sorted(GOLDEN.glob("*.mva"))
    assert len(files) == 10
    for f in files:
        msg = mvalign.decode(f.read_bytes())
        assert msg.header.t_ns == 1_700_000_000_123_456_789
        assert msg.header.clock == "host_monotonic"


def test_mocap_frame():
    m = load("mocap_frame")
    assert m.header.source == "vicon0" and m.header.seq == 1
    f = m.payload
    assert isinstance(f, mvalign.MocapFrame)
    assert f.frame_number == 4242 and f.rate_hz == 100 and f.hardware_frame_number == 4300
    assert f.timecode == (10, 20, 30, 12, 1)
    assert f.subject == "taiji_master"
    j = np.arange(mvalign.JOINT_COUNT, dtype=np.float32)
    expected = np.stack([0.1 * j, -0.05 * j, 1.0 + 0.01 * j], axis=1).astype(np.float32)
    np.testing.assert_allclose(f.joint_in_world_m, expected, rtol=1e-6)
    assert f.occluded.tolist() == [i == 2 for i in range(14)]
    assert f.marker_names == ["LASI", "RASI"]
    np.testing.assert_allclose(f.marker_in_world_m[0], [0.5, 0.25, 1.5])
    assert f.marker_occluded.tolist() == [False, True]


def test_keypoint_frame():
    f = load("keypoint_frame").payload
    assert isinstance(f, mvalign.KeypointFrame)
    assert f.video_frame_index == 900 and f.clock == "sync_box" and f.detector == "openpose-body25"
    assert f.image_size == (1920, 1080) and f.person_ids == [3]
    assert f.keypoints.shape == (1, 14, 3)
    assert f.keypoints[0, 5, 2] == 0  # joint 5 (l_wrist) undetected
    np.testing.assert_allclose(f.keypoints[0, 13], [230, 265, 0.5 + 0.03 * 13], rtol=1e-6)


def test_video_frame():
    f = load("video_frame").payload
    assert f.exposure_start_t_ns == 30_033_000_000 and f.clock == "ptp"
    assert (f.width, f.height, f.pixel_format, f.stride_bytes) == (4, 2, "gray8", 4)
    assert f.data == bytes([0, 32, 64, 96, 128, 160, 192, 255])


def test_sync_event():
    f = load("sync_event").payload
    assert (f.channel, f.rising, f.counter, f.t_ns) == (2, False, 123456, 987_654_321)


def test_alignment_result():
    r = load("alignment_result").payload
    assert isinstance(r, mvalign.AlignmentResult)
    assert r.state == "committed" and r.video_frame_index == 900
    assert r.mocap_time_s == pytest.approx(30.0125)
    assert r.intrinsics["fx_px"] == 1500 and r.intrinsics["width_px"] == 1920
    np.testing.assert_allclose(r.cam_from_world_q, [0.5, 0.5, -0.5, 0.5])
    np.testing.assert_allclose(r.cam_from_world_t_m, [0.25, 1.5, 4.0])
    assert r.focal_estimated and r.rotation_sd_deg == pytest.approx(0.3)
    np.testing.assert_allclose(r.offset_px, [1.5, -2.0])
    np.testing.assert_allclose(r.projected_px[3], [503, 306])
    assert r.flags[4] == mvalign.messages.FILLED | mvalign.messages.SWAPPED
    assert r.flags[0] == mvalign.messages.MEASURED
    assert r.stage_times_ns == (100, 200, 300, 400)


def test_status_and_control():
    s = load("status").payload
    assert s.state == "tracking" and s.lag_frames == 30 and s.recording
    assert [x["name"] for x in s.streams] == ["mocap", "keypoints"]
    assert s.streams[0]["dropped"] == 3 and s.streams[1]["stalled"]
    assert s.latencies[1]["p99_ms"] == pytest.approx(6.5)
    q = load("control_request").payload
    assert (q.request_id, q.command, q.argument) == (77, "load_reference", "/data/ref.c3d")
    a = load("control_reply").payload
    assert (a.request_id, a.ok, a.message, a.state) == (77, True, "loaded", "acquiring")
    assert load("heartbeat").payload.period_ms == 1000


def test_bad_buffers_raise_decode_error():
    good = (GOLDEN / "alignment_result.mva").read_bytes()
    with pytest.raises(mvalign.DecodeError, match="too short"):
        mvalign.decode(b"abc")
    with pytest.raises(mvalign.DecodeError, match="identifier"):
        mvalign.decode(good[:4] + b"XXXX" + good[8:])
    rng = random.Random(5)
    outcomes = {"ok": 0, "error": 0}
    for n in range(8, len(good)):
        try:
            mvalign.decode(good[:n])
            outcomes["ok"] += 1
        except mvalign.DecodeError:
            outcomes["error"] += 1
    for _ in range(500):
        b = bytearray(good)
        for _ in range(rng.randint(1, 8)):
            b[rng.randrange(len(b))] = rng.randrange(256)
        try:
            mvalign.decode(bytes(b))
        except mvalign.DecodeError:
            pass
    assert outcomes["error"] > len(good) // 2


def test_python_encoded_request_is_read_by_cpp(tmp_path):
    buf = mvalign.encode_control_request(5, 123, "pytest", 99, "recording_start", "/tmp/rec.mcap")
    msg = mvalign.decode(buf)
    assert msg.payload == mvalign.ControlRequest(99, "recording_start", "/tmp/rec.mcap")
    cli = os.environ.get("MVALIGN_BIN") or shutil.which("mvalign")
    if not cli:
        pytest.skip("mvalign CLI not built (set MVALIGN_BIN)")
    path = tmp_path / "request.mva"
    path.write_bytes(buf)
    out = subprocess.run([cli, "inspect", str(path)], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    assert "ControlRequest" in out.stdout and "/tmp/rec.mcap" in out.stdout and "seq 5" in out.stdout


def test_truth_frame():
    m = load("truth_frame")
    assert m.header.source == "mvalign-sim"
    f = m.payload
    assert isinstance(f, mvalign.TruthFrame)
    assert f.video_frame_index == 1234 and f.video_time_s == 41.1 and f.mocap_time_s == 44.125
    assert f.intrinsics["fx_px"] == 1500 and f.intrinsics["distortion"][0] == -0.08
    np.testing.assert_allclose(f.cam_from_world_t_m, [0.1, 1.2, 5.0])
    assert f.joints_px.shape == (14, 3) and f.joints_px[4, 2] == 0
    np.testing.assert_allclose(f.joints_px[13, :2], [1030, 560])
    assert f.hidden.tolist() == [j == 7 for j in range(14)]
    assert f.dropped_before == 2 and not f.duplicate
