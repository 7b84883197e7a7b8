"""Mocap bridges: a stream's channels as points, points as joints and markers, frame numbers from
timestamps (unit tests on synthetic data), and LSL for real: outlets made here with pylsl, the
bridge as a process, a subscriber that must see every frame in order with its joints and times."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import mvalign
from mvalign.bridge.frames import FrameMapper, FrameNumbers
from mvalign.bridge.points import Channel, LayoutError, point_layout
from mvalign.bridge.run import parse_joint_map
from mvalign.joints import JOINT_ALIASES, JOINT_NAMES, PLUGIN_GAIT_MARKERS, has_plugin_gait_markers, normalise_joint_name
from bridge_tools import CLIENT, Bridge
from sim_tools import ROOT, free_port, free_ports



def test_joint_aliases_are_the_cpp_ones():
    cpp = (ROOT / "daemon" / "formats" / "joint_names.cpp").read_text()
    rows = re.findall(r"\{Joint::k(\w+), \{([^}]*)\}\}", cpp)
    assert len(rows) == 14
    for enum, names in rows:
        canonical = re.findall(r'"([^"]+)"', names)
        assert JOINT_ALIASES[canonical[0]] == tuple(canonical), enum
    assert normalise_joint_name("Subject1:Right_Shoulder") == "rightshoulder"


def test_plugin_gait_markers_are_the_cpp_ones():
    cpp = (ROOT / "daemon" / "formats" / "plugin_gait.cpp").read_text()
    required = re.search(r"kRequired\[\] = \{([^}]*)\}", cpp).group(1)
    assert tuple(re.findall(r'"([^"]+)"', required)) == PLUGIN_GAIT_MARKERS
    names = [f"Subj:{m}" for m in PLUGIN_GAIT_MARKERS]
    assert not has_plugin_gait_markers(names), "no marker behind the pelvis"
    assert has_plugin_gait_markers(names + ["Subj:SACR"]) and has_plugin_gait_markers(names + ["LPSI", "RPSI"])
    assert not has_plugin_gait_markers(names[1:] + ["SACR"])


def test_channels_become_points_with_their_unit():
    labels = [f"{n}{sep}{a}" for n, sep in (("LASI", "_"), ("RSJC", "."), ("Head", " ")) for a in "XYZ"]
    layout = point_layout([Channel(l, "millimeters") for l in labels] + [Channel("LASI_Residual", "mm"), Channel("Frame", "count")], "s")
    assert layout.names == ["LASI", "RSJC", "Head"] and layout.residual.tolist() == [9, -1, -1] and layout.unused == ["Frame"]
    sample = np.arange(11, dtype=float)
    assert np.allclose(layout.positions_m(sample)[1], [0.003, 0.004, 0.005])
    assert np.allclose(layout.residuals_m(sample), [0.009, -1, -1])
    typed = point_layout([Channel("C7", "m", f"Position{a}") for a in "XYZ"], "s")
    assert typed.names == ["C7"] and typed.scale_m == 1.0
    assert point_layout([Channel(f"P_{a}") for a in "xyz"], "s", unit="cm").scale_m == 0.01


@pytest.mark.parametrize("channels, unit, message", [
    ([Channel(f"P_{a}") for a in "XYZ"], None, "stream 's': its channels state no unit: give --unit"),
    ([Channel(f"P_{a}", "furlongs") for a in "XYZ"], None, "channel 0 ('P_X'): unit 'furlongs' is not a length"),
    ([Channel("P_X", "mm"), Channel("P_Y", "mm")], None, "point 'P' has no z channel (x in channel 0, y in channel 1)"),
    ([Channel(f"P_{a}", "mm") for a in "XYZ"] + [Channel("")], None, "channel 3 has no label"),
    ([Channel("P_X", "mm"), Channel("P_X", "mm"), Channel("P_Z", "mm")], None, "channel 1 ('P_X'): a second x for point 'P'"),
    ([Channel("EMG1", "uV")], None, "no channel is a point's x, y or z"),
    ([Channel(f"P_{a}", "mm") for a in "XYZ"], "yd", "--unit yd: not one of m, cm, mm"),
])
def test_a_layout_that_cannot_be_read_is_named(channels, unit, message):
    with pytest.raises(LayoutError, match=re.escape(message)):
        point_layout(channels, "s", unit)


def test_frame_numbers_absorb_jitter_count_gaps_and_restarts():
    rng = np.random.default_rng(1)
    n = FrameNumbers(100.0)
    t = np.arange(1000) / 100.0 * (1 + 200e-6) + rng.uniform(-0.004, 0.004, 1000)  # 200 ppm fast, +-4 ms
    keep = np.r_[0:300, 310:1000]                                                 # 10 samples lost
    got = [n.next(x) for x in t[keep]]
    assert got == keep.tolist() and n.skipped == 10 and n.restarts == 0
    assert n.next(2.0) == 1000 and n.restarts == 1, "a clock that went back: on at +1"
    with pytest.raises(ValueError, match="--rate"):
        FrameNumbers(0.0)


def _joint_channels():
    names = ["RShoulder", "RElbow", "RWrist", "LShoulder", "LElbow", "LWrist", "RHip", "RKnee", "RAnkle", "LHip", "LKnee", "LAnkle",
             "HeadCenter", "NECK", "LASI", "RASI"]
    return names, [Channel(f"{n}_{a}", "mm") for n in names for a in "XYZ"]


def test_points_map_to_joints_and_markers():
    names, channels = _joint_channels()
    layout = point_layout(channels, "studio")
    m = FrameMapper(layout, "studio")
    sample = np.arange(len(channels), dtype=float) + 1
    sample[3:6] = np.nan        # RElbow lost
    sample[42:45] = 0           # LASI sent as 0, 0, 0
    f = m.frame(sample, 7, 100.0, 123, 0.004)
    assert f.frame_number == 7 and f.device_t_ns == 123 and f.latency_s == 0.004 and f.subject == "studio"
    assert np.allclose(f.joint_in_world_m[JOINT_NAMES.index("r_shoulder")], [0.001, 0.002, 0.003])
    assert f.occluded.tolist() == [i == 1 for i in range(14)]
    assert f.marker_names == ["LASI", "RASI"] and f.marker_occluded.tolist() == [True, False]
    assert np.allclose(f.marker_in_world_m[1], sample[45:48] / 1000)
    back = mvalign.decode(mvalign.encode(f, 0, 0, "bridge")).payload
    assert back.marker_names == ["LASI", "RASI"] and back.occluded[1]
    # the user's names for joints the aliases do not know
    pig = point_layout([Channel(f"{n}_{a}", "mm") for n in ("LFHD", "RFHD", "C7") for a in "XYZ"], "pig")
    with pytest.raises(ValueError, match="none of its points is a joint .*--joints"):
        FrameMapper(pig, "pig")
    mapped = FrameMapper(pig, "pig", parse_joint_map("head=LFHD, neck=C7"))
    assert mapped.marker_names == ["RFHD"] and "r_shoulder" in mapped.missing_joints
    with pytest.raises(ValueError, match="no point 'XX'"):
        FrameMapper(pig, "pig", {"head": "XX"})
    with pytest.raises(ValueError, match="'nose' is not a joint"):
        FrameMapper(pig, "pig", {"nose": "C7"})
    with pytest.raises(ValueError, match="is not joint=point"):
        parse_joint_map("head")
    with pytest.raises(ValueError, match="a sample of 3 channels, the stream has 9"):
        mapped.frame(np.zeros(3), 0, 100.0, 0, 0)


# ---- QTM: the real client library against a server that speaks the RT protocol ---------------

def test_qtm_frames_through_the_bridge_with_losses_a_new_measurement_and_a_reconnect():
    pytest.importorskip("qtm_rt", reason="qtm-rt not installed (pip install './client[qtm]')")
    from qtm_test_server import QtmTestServer
    names, _ = _joint_channels()
    rng = np.random.default_rng(3)
    rows = 2000
    positions = rng.uniform(-1500, 1500, (rows, len(names), 3))
    positions[:, names.index("LASI"), 0] = np.arange(rows)          # the row, to find each frame's truth
    positions[40:50, names.index("HeadCenter")] = np.nan             # not identified for 10 frames
    residuals = rng.uniform(0.1, 2.0, (rows, len(names)))
    server = QtmTestServer(names, positions, residuals, 100.0, drop_rate=3)
    bridge = Bridge(None, "--lost-exit", "2", kind=["qtm", "--host", f"127.0.0.1:{server.port}"])
    try:
        bridge.wait_log("points at")
        bridge.receive(100)
        server.lose(5)                                               # QTM skipped 5 frames
        bridge.receive(200)
        server.new_measurement()                                     # frame numbers from 1 again
        bridge.receive(300)
        server.drop_clients()                                        # the connection closes ...
        bridge.wait_log("lost")
        bridge.wait_reopened()                                       # ... and the bridge connects again
        bridge.receive(len(bridge.frames) + 100)
        server.close()                                               # QTM gone: given up after 2 s
        code, summary = bridge.wait_exit()
    finally:
        if bridge.proc.poll() is None:
            bridge.proc.kill()
        bridge.sub.close()
    frames = [f for _, f in bridge.frames]
    numbers = [f.frame_number for f in frames]
    assert code == 1 and any("giving up" in l for l in bridge.log), "".join(bridge.log)
    assert len(frames) >= 400 and all(b > a for a, b in zip(numbers, numbers[1:])), "increasing through the new measurement and the reconnect"
    assert summary["source_restarts"] == 1 and summary["frames_skipped"] >= 5 and summary["losses"] >= 1, summary
    assert summary["qtm_drop_rate_max"] == 3
    lasi, head = names.index("LASI") - 14, JOINT_NAMES.index("head")
    for f in frames:
        row = int(round(f.marker_in_world_m[lasi, 0] * 1000))
        np.testing.assert_allclose(f.joint_in_world_m, positions[row, :14] / 1000 if not 40 <= row < 50 else
                                   np.where(np.arange(14)[:, None] == head, 0, positions[row, :14] / 1000), atol=1e-4)
        np.testing.assert_allclose(f.marker_residual_m, residuals[row, 14:] / 1000, atol=1e-6)
        assert f.occluded[head] == (40 <= row < 50)
        assert f.device_t_ns == (f.hardware_frame_number - 1) * 10_000_000 and f.rate_hz == 100.0
    assert sum(frames[i + 1].hardware_frame_number < frames[i].hardware_frame_number for i in range(len(frames) - 1)) >= 1
    print(f"QTM through the bridge: {len(frames)} frames, {summary['source_restarts']} restarts, {summary['frames_skipped']} skipped, "
          f"latency p50 {summary['latency_ms_p50']} ms, p99 {summary['latency_ms_p99']} ms")


# QTM skeleton segments (QTM's Animation/Sports marker set names) at the joints their origins are.
QTM_SEGMENTS = (("Hips", None, None), ("Spine", "Hips", None), ("Neck", "Spine", "neck"), ("Head", "Neck", "head"),
                ("LeftShoulder", "Spine", None), ("LeftArm", "LeftShoulder", "l_shoulder"), ("LeftForeArm", "LeftArm", "l_elbow"),
                ("LeftHand", "LeftForeArm", "l_wrist"), ("RightShoulder", "Spine", None), ("RightArm", "RightShoulder", "r_shoulder"),
                ("RightForeArm", "RightArm", "r_elbow"), ("RightHand", "RightForeArm", "r_wrist"), ("LeftUpLeg", "Hips", "l_hip"),
                ("LeftLeg", "LeftUpLeg", "l_knee"), ("LeftFoot", "LeftLeg", "l_ankle"), ("RightUpLeg", "Hips", "r_hip"),
                ("RightLeg", "RightUpLeg", "r_knee"), ("RightFoot", "RightLeg", "r_ankle"))


def test_qtm_skeleton_segments_are_the_joints_and_its_timecode_goes_with_each_frame():
    pytest.importorskip("qtm_rt", reason="qtm-rt not installed (pip install './client[qtm]')")
    from qtm_test_server import TIMECODE_FPS, QtmTestServer
    rng = np.random.default_rng(5)
    rows = 600
    ids = {name: 10 + k for k, (name, _, _) in enumerate(QTM_SEGMENTS)}
    segments = [(ids[n], n, ids.get(parent)) for n, parent, _ in QTM_SEGMENTS]
    seg_mm = rng.uniform(-1000, 1000, (rows, len(segments), 3))
    seg_mm[100:110, [n for n, _, _ in QTM_SEGMENTS].index("LeftForeArm")] = np.nan     # not solved for 10 frames
    markers = np.zeros((rows, 1, 3))
    markers[:, 0, 0] = np.arange(rows)                                            # "Row": each frame's row
    server = QtmTestServer(["Row"], markers, np.full((rows, 1), 0.5), 100.0, skeleton=("Q", segments, seg_mm))
    bridge = Bridge(None, kind=["qtm", "--host", f"127.0.0.1:{server.port}"])
    try:
        bridge.wait_log("points at")
        bridge.receive(300)
    finally:
        summary = bridge.finish()
        server.close()
    assert any("joints 14/14" in l for l in bridge.log), "".join(bridge.log)
    assert "skeleton:global" in server.components and "timecode" in server.components
    frames = [f for _, f in bridge.frames]
    assert len(frames) >= 300 and summary["published"] >= 300
    names = next(f.marker_names for f in frames if f.marker_names)
    assert "Row" in names and "Q:Hips" in names and "Q:LeftArm" not in names, "the shoulder segment is a joint"
    joint_segment = {j: k for k, (_, _, j) in enumerate(QTM_SEGMENTS) if j}
    l_elbow = JOINT_NAMES.index("l_elbow")
    for f in frames:
        row = int(round(f.marker_in_world_m[names.index("Row"), 0] * 1000))
        for j, k in joint_segment.items():
            i = JOINT_NAMES.index(j)
            if i == l_elbow and 100 <= row < 110:
                assert f.occluded[i]
            else:
                np.testing.assert_allclose(f.joint_in_world_m[i], seg_mm[row, k] / 1000, atol=1e-4)
        tc = int((f.hardware_frame_number - 1) * TIMECODE_FPS / 100.0)
        assert tuple(f.timecode) == (0, tc // (60 * TIMECODE_FPS) % 60, tc // TIMECODE_FPS % 60, tc % TIMECODE_FPS, 0)
    assert sum(f.occluded[l_elbow] for f in frames) == 10


# ---- LSL for real ---------------------------------------------------------------------------

pylsl = pytest.importorskip("pylsl", reason="pylsl not installed (pip install './client[lsl]')")


def outlet(name, channels, rate, fmt="float32", source_id="test"):
    info = pylsl.StreamInfo(name, "Mocap", len(channels), rate, fmt, source_id)
    chans = info.desc().append_child("channels")
    for c in channels:
        ch = chans.append_child("channel")
        ch.append_child_value("label", c.label)
        ch.append_child_value("unit", c.unit)
        ch.append_child_value("type", c.type or "Position")
    return pylsl.StreamOutlet(info)


def push(out, rows, stamps):
    """In real time: each sample when its (irregular) timestamp comes, as a source sends."""
    for r, t in zip(rows, stamps):
        wait = t - pylsl.local_clock()
        if wait > 0:
            time.sleep(wait)
        out.push_sample(r.tolist(), t)


@pytest.mark.parametrize("rate", [100.0, 250.0])
def test_lsl_stream_through_the_bridge_with_gaps_a_restart_and_jitter(rate):
    names, channels = _joint_channels()
    name = f"mvalign_test_{int(rate)}_{free_port()}"
    rng = np.random.default_rng(int(rate))
    n = int(rate * 3)
    positions = rng.uniform(-2000, 2000, (20 * n, len(channels)))  # mm (rows for the time away too)
    jitter = rng.uniform(-0.3, 0.3, n) / rate                    # irregular: +-30 % of a period
    first = outlet(name, channels, rate)
    bridge = Bridge(name)
    try:
        bridge.wait_log("points at")
        time.sleep(0.5)                                            # the subscription reaches the bridge
        base = pylsl.local_clock() + 0.01
        stamps = base + np.arange(n) / rate + jitter
        lost = set(range(100, 120))                                # never sent: a gap of 20 frames
        sent = [i for i in range(n // 2) if i not in lost]
        push(first, positions[sent], stamps[sent])
        bridge.receive(len(sent))
        del first                                                  # the outlet stops ...
        bridge.wait_log("lost")
        second = outlet(name, channels, rate)                      # ... and comes back
        bridge.wait_reopened()
        time.sleep(0.3)
        # later than the last timestamp: the numbering counts the time the source was away
        resumed = max(0, int(np.ceil((pylsl.local_clock() - base) * rate)) + 2)
        rest = list(range(max(n // 2, resumed), max(n // 2, resumed) + n // 2))
        stamps = base + np.arange(rest[-1] + 1) / rate + np.resize(jitter, rest[-1] + 1)
        push(second, positions[rest], stamps[rest])
        frames = bridge.receive(len(sent) + len(rest))
        summary = bridge.finish()
    finally:
        if bridge.proc.poll() is None:
            bridge.proc.kill()
    got = [f for _, f in frames]
    expected = sent + rest
    assert len(got) == len(expected), (len(got), len(expected), "".join(bridge.log))
    assert [f.frame_number for f in got] == expected, "one frame number per period: the gap and the restart leave theirs out"
    named = [k for k, f in enumerate(got) if f.marker_names]
    assert named[0] == 0 and all(got[k].marker_names == ["LASI", "RASI"] for k in named), "names with the first frame, then now and then"
    assert len(named) >= 3 and len(named) < len(got) / 20, "about once a second, and after the outlet came back"
    for (header, f), i in zip(frames, expected):
        np.testing.assert_allclose(f.joint_in_world_m, positions[i, :42].reshape(14, 3) / 1000, atol=1e-4)
        np.testing.assert_allclose(f.marker_in_world_m, positions[i, 42:].reshape(2, 3) / 1000, atol=1e-4)
        assert abs(f.device_t_ns - stamps[i] * 1e9) < 1e3 and f.rate_hz == rate and f.subject == name
        assert header.clock == "host_monotonic" and 0 <= f.latency_s < 0.5
        assert abs(header.t_ns - f.latency_s * 1e9 - stamps[i] * 1e9) < 2e6, "stamp - latency: the sample's host time (same machine)"
    away = rest[0] - sent[-1] - 1
    assert summary["published"] == len(expected) and summary["losses"] == 1 and summary["frames_skipped"] == 20 + away, summary
    print(f"LSL {rate:g} Hz through the bridge: {len(got)} frames, latency p50 {summary['latency_ms_p50']} ms, "
          f"p99 {summary['latency_ms_p99']} ms, CPU {summary['cpu_percent']} %")


def run_bridge_expecting_exit(stream, *args, timeout=30):
    p = subprocess.run([*CLIENT, "bridge", "lsl", "--stream", stream, "--publish", f"tcp://127.0.0.1:{free_port()}", *args],
                       capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stderr


def test_a_stream_the_bridge_cannot_use_is_named_and_it_exits():
    names, channels = _joint_channels()
    short = outlet("mvalign_short", channels[:-1] + [Channel("")], 100.0)     # the description misses the last label
    code, err = run_bridge_expecting_exit("mvalign_short")
    assert code == 2 and "stream 'mvalign_short' channel 47 has no label" in err, err
    emg = outlet("mvalign_emg", [Channel(f"P{i}_{a}", "mm") for i in range(3) for a in "XYZ"], 100.0)
    code, err = run_bridge_expecting_exit("mvalign_emg")
    assert code == 2 and "stream 'mvalign_emg': none of its points is a joint (P0, P1, P2)" in err, err
    code, err = run_bridge_expecting_exit("mvalign_nobody", "--lost-exit", "2")
    assert code == 1 and "no LSL stream named 'mvalign_nobody'" in err and "gone for 2 s: giving up" in err, err
    del short, emg


def test_nan_positions_are_occluded_and_a_vanished_outlet_is_waited_for_then_given_up():
    names, channels = _joint_channels()
    name = f"mvalign_nan_{free_port()}"
    out = outlet(name, channels, 100.0)
    bridge = Bridge(name, "--lost-exit", "3")
    try:
        bridge.wait_log("points at")
        time.sleep(0.5)
        rows = np.full((20, len(channels)), 500.0)
        rows[5:10, 36:39] = np.nan                                  # the head lost for 5 frames
        t0 = pylsl.local_clock()
        push(out, rows, t0 + np.arange(20) / 100.0)
        frames = bridge.receive(20)
        del out
        code = bridge.proc.wait(timeout=30)
    finally:
        if bridge.proc.poll() is None:
            bridge.proc.kill()
    head = JOINT_NAMES.index("head")
    assert [f.occluded[head] for _, f in frames] == [5 <= i < 10 for i in range(20)]
    assert not any(f.occluded[JOINT_NAMES.index("neck")] for _, f in frames)
    assert code == 1 and any("lost" in l for l in bridge.log) and any("giving up" in l for l in bridge.log), "".join(bridge.log)


# A standing Plug-in-Gait subject [mm], facing -y, up +z (tests/unit/plugin_gait_test.cpp's).
STANDING_PIG_MM = {
    "LASI": (120, -100, 1000), "RASI": (-120, -100, 1000), "LPSI": (50, 60, 1030), "RPSI": (-50, 60, 1030),
    "LTHI": (150, -30, 750), "RTHI": (-150, -30, 750), "LKNE": (140, -20, 520), "RKNE": (-140, -20, 520),
    "LTIB": (130, -10, 300), "RTIB": (-130, -10, 300), "LANK": (120, 0, 90), "RANK": (-120, 0, 90),
    "LSHO": (190, 0, 1450), "RSHO": (-190, 0, 1450), "LELB": (250, 20, 1130), "RELB": (-250, 20, 1130),
    "LWRA": (250, -20, 880), "LWRB": (220, 20, 880), "RWRA": (-250, -20, 880), "RWRB": (-220, 20, 880),
    "LFHD": (50, -90, 1680), "RFHD": (-50, -90, 1680), "LBHD": (50, 80, 1660), "RBHD": (-50, 80, 1660),
    "C7": (0, 80, 1500), "CLAV": (0, -70, 1440), "T10": (0, 110, 1250), "STRN": (0, -100, 1270),
}


def test_plug_in_gait_markers_alone_go_as_markers_and_mvalignd_makes_their_joints(tmp_path, request):
    from daemon_tools import Daemon, synth
    session = synth(tmp_path / "session", "--duration", "10", "--no-recording")
    markers = list(STANDING_PIG_MM)
    channels = [Channel(f"Subj:{m}_{a}", "mm") for m in markers for a in "XYZ"]
    name = f"mvalign_pig_{free_port()}"
    out = outlet(name, channels, 100.0)
    bridge = Bridge(name)
    request.addfinalizer(lambda: bridge.proc.kill() if bridge.proc.poll() is None else None)
    d = Daemon(tmp_path, session / "camera.yml", f'inputs.endpoints=["{bridge.endpoint}"]')
    request.addfinalizer(lambda: d.__exit__())
    bridge.wait_log("points at")
    d.pump(1.0)
    base = np.array([STANDING_PIG_MM[m] for m in markers], np.float64)
    rows = np.array([(base + (2.0 * i, -1.0 * i, 0)).ravel() for i in range(50)])   # walking slowly
    push(out, rows, pylsl.local_clock() + np.arange(50) / 100.0)
    frames = [f for _, f in bridge.receive(50)]
    d.settle(timeout=30)
    summary = bridge.finish()
    assert any("joints from its Plug-in-Gait markers, in mvalignd" in l for l in bridge.log), "".join(bridge.log)
    assert len(frames) == 50 and summary["published"] == 50
    for i, f in enumerate(frames):
        assert f.occluded.all() and len(f.marker_in_world_m) == len(markers)
        np.testing.assert_allclose(f.marker_in_world_m.ravel(), rows[i] / 1000, atol=1e-6)
    assert next(f.marker_names for f in frames if f.marker_names) == [f"Subj:{m}" for m in markers]
    message = d.statuses[-1].message
    assert "mocap joints from Plug-in-Gait markers (50 frames)" in message, message


def test_a_simulated_session_s_mocap_over_lsl_into_mvalignd(tmp_path, request):
    """The studio path for mocap: a simulated session's mocap pushed as an LSL stream in real
    time (joint centres, metres), mvalign-client bridge lsl -> mvalignd, beside the session's
    keypoints replayed in real time: mvalignd aligns the live mocap like the simulator's own."""
    from daemon_tools import Daemon, replay, synth
    from test_daemon_e2e import errors
    session = synth(tmp_path / "session", "--duration", "35")
    recording = mvalign.Recording(session / "session.mcap")
    mocap = list(recording.records((mvalign.topics.MOCAP,)))
    frames = [r.message.payload for r in mocap]
    # The replayer paces the keypoints from the first one (the camera starts a few seconds into
    # the mocap): the mocap goes out on the same timeline, that much earlier.
    video_lead_s = (next(recording.records((mvalign.topics.KEYPOINTS,))).log_time_ns - mocap[0].log_time_ns) * 1e-9
    rate = frames[0].rate_hz
    channels = [Channel(f"{j}_{a}", "meters") for j in JOINT_NAMES for a in "XYZ"]
    name = f"mvalign_session_{free_port()}"
    out = outlet(name, channels, rate, source_id="sim-session")
    bridge = Bridge(name)
    request.addfinalizer(lambda: bridge.proc.kill() if bridge.proc.poll() is None else None)
    ports = dict(zip(("input", "results", "status", "preview", "control"), free_ports(5)))
    d = Daemon(tmp_path, session / "camera.yml", f'inputs.endpoints=["tcp://127.0.0.1:{ports["input"]}", "{bridge.endpoint}"]', ports=ports)
    request.addfinalizer(lambda: d.__exit__())
    bridge.wait_log("points at")
    d.pump(1.0)

    t0 = pylsl.local_clock() + 0.05

    def stream_mocap():
        for f in frames:
            t = t0 + f.frame_number / rate
            wait = t - pylsl.local_clock()
            if wait > 0:
                time.sleep(wait)
            out.push_sample(np.where(f.occluded[:, None], np.nan, f.joint_in_world_m).ravel().tolist(), t)
    pusher = threading.Thread(target=stream_mocap)
    pusher.start()
    time.sleep(max(0.0, t0 + video_lead_s - pylsl.local_clock()))
    report = replay(session / "session.mcap", d.input, "--speed", "1", topics="/keypoints")
    pusher.join()
    d.settle(timeout=60)
    summary = bridge.finish()
    assert summary["published"] == len(frames) and summary["frames_skipped"] == 0, summary
    assert len(d.by_frame) == report["sent"]["/keypoints"]
    spatial, temporal_ms, _ = errors(d.by_frame, session / "truth.csv")
    streams = {s["name"]: s for s in d.statuses[-1].streams}
    print(f"session mocap over LSL into mvalignd: {summary['published']} mocap frames (bridge latency p50 {summary['latency_ms_p50']} ms, "
          f"p99 {summary['latency_ms_p99']} ms), spatial mean {spatial:.2f} px, temporal median {temporal_ms:.1f} ms")
    assert streams["mocap"]["received"] == len(frames)
    assert temporal_ms < 40 and spatial < 12


def test_qtm_parameters_that_cannot_be_read_are_named():
    from mvalign.bridge.qtm import parameters_of
    from mvalign.bridge.run import SourceGone
    labels, rate, skeletons = parameters_of("<QTM_Parameters_Ver_1.25><General><Frequency>120</Frequency></General><The_3D>"
                                            "<Label><Name>LASI</Name></Label><Label><Name>RASI</Name></Label></The_3D>"
                                            '<Skeletons><Skeleton Name="Flat"><Segment Name="Hips" ID="1"/><Segment Name="Spine" ID="2" Parent_ID="1"/>'
                                            '</Skeleton><Skeleton Name="Nested"><Segments><Segment Name="Hips" ID="1"><Segment Name="LeftUpLeg" ID="7">'
                                            "</Segment></Segment></Segments></Skeleton></Skeletons></QTM_Parameters_Ver_1.25>", "qtm:x")
    assert labels == ["LASI", "RASI"] and rate == 120
    assert skeletons == [("Flat", [(1, "Hips"), (2, "Spine")]), ("Nested", [(1, "Hips"), (7, "LeftUpLeg")])]
    with pytest.raises(SourceGone, match="skeleton 'S' has a segment without a numeric ID"):
        parameters_of('<P><General><Frequency>1</Frequency></General><Skeletons><Skeleton Name="S"><Segment Name="A"/>'
                      "</Skeleton></Skeletons></P>", "qtm:x")
    with pytest.raises(SourceGone, match="qtm:x: its parameters are not XML"):
        parameters_of("Parse error", "qtm:x")
    with pytest.raises(SourceGone, match="no General/Frequency"):
        parameters_of("<QTM_Parameters_Ver_1.25><The_3D/></QTM_Parameters_Ver_1.25>", "qtm:x")
    p = subprocess.run([*CLIENT, "bridge", "qtm"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "give --host" in p.stderr
