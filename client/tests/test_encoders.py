"""The input messages encoded in Python (mvalign.encoders) decode to what was encoded, in Python
and in C++ (`mvalign inspect` runs the daemon's verifier); the Publisher numbers them per kind;
the topic list is the C++ one."""

import os
import pathlib
import re
import shutil
import subprocess

import numpy as np
import pytest
import zmq

import mvalign
from mvalign import topics
from mvalign.messages import KeypointFrame, MocapFrame, VideoFrame
from mvalign.publisher import Publisher

ROOT = pathlib.Path(__file__).resolve().parents[2]


def mocap() -> MocapFrame:
    pos = np.arange(42, dtype=np.float32).reshape(14, 3) * 0.01
    occ = np.zeros(14, bool)
    occ[3] = True
    return MocapFrame(77, 100.0, (10, 20, 30, 12, 1), 5_000_000, 0.004, 80, "taiji", pos, occ,
                      np.ones((2, 3), np.float32), np.array([0.001, -1], np.float32), np.array([False, True]), ["LASI", "RASI"])


def keypoints() -> KeypointFrame:
    kp = np.zeros((2, 14, 3), np.float32)
    kp[0, :, 0], kp[0, :, 1], kp[0, :, 2] = np.arange(14) * 10, 5, 0.9
    kp[1, 4] = (np.nan, 3, 0.5)       # not finite: goes out as not detected
    return KeypointFrame(12, 33_000_000, "host_monotonic", "mediapipe-pose", "cam0", (1920, 1080), [0, 1], kp)


def video() -> VideoFrame:
    return VideoFrame(5, 1_000, 2_000, "device", 4, 2, "gray8", 4, "cam0", bytes(range(8)), device_frame_id=105,
                      dropped_before=2, source_dropped=3, capture_dropped=1, arrival_clock="host_monotonic", full_size=(8, 4))


def test_mocap_round_trip():
    back = mvalign.decode(mvalign.encode(mocap(), 3, 9, "vicon0", "device")).payload
    want = mocap()
    assert back.frame_number == 77 and back.rate_hz == 100 and back.timecode == (10, 20, 30, 12, 1)
    assert back.subject == "taiji" and back.marker_names == ["LASI", "RASI"] and back.hardware_frame_number == 80
    assert back.occluded.tolist() == want.occluded.tolist()
    np.testing.assert_allclose(back.joint_in_world_m[~want.occluded], want.joint_in_world_m[~want.occluded])
    assert back.marker_occluded.tolist() == [False, True]
    np.testing.assert_allclose(back.marker_in_world_m, want.marker_in_world_m)
    np.testing.assert_allclose(back.marker_residual_m, want.marker_residual_m)


def test_keypoints_round_trip():
    msg = mvalign.decode(mvalign.encode(keypoints(), 4, 10, "det"))
    assert msg.header.seq == 4 and msg.header.source == "det"
    k = msg.payload
    assert k.video_frame_index == 12 and k.detector == "mediapipe-pose" and k.image_size == (1920, 1080)
    assert k.person_ids == [0, 1] and k.keypoints.shape == (2, 14, 3)
    np.testing.assert_allclose(k.keypoints[0], keypoints().keypoints[0])
    assert k.keypoints[1, 4].tolist() == [0, 0, 0]
    assert k.led_level == -1, "not measured: -1, and nothing on the wire"
    lit = keypoints()
    lit.led_level = 187.5
    assert mvalign.decode(mvalign.encode(lit, 0, 0, "det")).payload.led_level == 187.5
    assert len(mvalign.encode(lit, 0, 0, "det")) > len(mvalign.encode(keypoints(), 0, 0, "det"))


def test_video_round_trip():
    assert mvalign.decode(mvalign.encode(video(), 0, 0, "cam0")).payload == video()


def test_bad_payloads_are_refused_with_their_field():
    k = keypoints()
    k.keypoints = np.zeros((1, 13, 3))
    with pytest.raises(ValueError, match="13, 3"):
        mvalign.encode(k, 0, 0, "det")
    v = video()
    v.pixel_format = "rgba"
    with pytest.raises(ValueError, match="pixel format 'rgba'"):
        mvalign.encode(v, 0, 0, "cam")


def test_cpp_reads_what_python_encodes(tmp_path):
    cli = os.environ.get("MVALIGN_BIN") or shutil.which("mvalign")
    if not cli:
        pytest.skip("mvalign CLI not built (set MVALIGN_BIN)")
    for name, payload in (("mocap", mocap()), ("keypoints", keypoints()), ("video", video())):
        path = tmp_path / f"{name}.mva"
        path.write_bytes(mvalign.encode(payload, 6, 123, "pytest"))
        out = subprocess.run([cli, "inspect", str(path)], capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, f"{name}: {out.stderr}"
        assert type(payload).__name__ in out.stdout and "seq 6" in out.stdout


def test_topics_are_the_cpp_ones():
    header = (ROOT / "daemon" / "io" / "transport" / "topics.hpp").read_text()
    cpp = dict(re.findall(r'k(\w+)Topic = "([^"]+)"', header))
    assert sorted(cpp.values()) == sorted(topics.ALL)
    for name, value in cpp.items():
        assert getattr(topics, name.upper()) == value


def test_publisher_numbers_each_kind_and_keeps_all():
    ctx = zmq.Context()
    port = None
    with Publisher("tcp://127.0.0.1:*", "pytest", keep_all=True, context=ctx) as pub:
        port = pub._socket.getsockopt(zmq.LAST_ENDPOINT).decode()
        sub = ctx.socket(zmq.SUB)
        sub.setsockopt(zmq.RCVTIMEO, 5000)
        sub.connect(port)
        sub.setsockopt(zmq.SUBSCRIBE, b"")
        assert pub.wait_for_subscriber(5)
        for _ in range(3):
            assert pub.publish(keypoints())
        assert pub.publish(video())
        got = [sub.recv_multipart() for _ in range(4)]
        sub.close()
    ctx.term()
    assert [g[0].decode() for g in got] == [topics.KEYPOINTS] * 3 + [topics.VIDEO]
    assert [mvalign.decode(g[1]).header.seq for g in got] == [0, 1, 2, 0]
