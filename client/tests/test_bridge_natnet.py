"""OptiTrack NatNet: the real client library (natnet on PyPI) against a server that speaks the
NatNet protocol (tests/natnet_test_server.py) from a simulated session's mocap, through the bridge
as a process to a subscriber; and the pieces (bone composition, timecode, the coordinate test)
on synthetic data with known answers."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest

import mvalign
from bridge_tools import CLIENT, Bridge
from mvalign.bridge.natnet import bones_are_local, quat_multiply, quat_rotate, timecode_of
from mvalign.joints import JOINT_NAMES
from sim_tools import free_port

natnet = pytest.importorskip("natnet", reason="natnet not installed (pip install './client[natnet]')")


def test_quaternions_turn_and_compose_as_rotations_do():
    quarter_z = (0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5))             # 90 degrees about z
    np.testing.assert_allclose(quat_rotate(quarter_z, np.array([1.0, 0, 0])), [0, 1, 0], atol=1e-12)
    quarter_x = (np.sqrt(0.5), 0.0, 0.0, np.sqrt(0.5))
    both = quat_multiply(quarter_z, quarter_x)                      # x first, then z: y -> z -> z
    np.testing.assert_allclose(quat_rotate(both, np.array([0, 1.0, 0])), [0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(quat_rotate(both, np.array([1.0, 0, 0])), [0, 1, 0], atol=1e-12)


def test_natnet_timecode_is_unpacked_a_byte_a_field():
    assert timecode_of((10 << 24) | (59 << 16) | (30 << 8) | 29, 3) == (10, 59, 30, 29, 3)
    assert timecode_of(0, 2) == (0, 0, 0, 0, 0)


def _session_joints(tmp_path):
    from daemon_tools import synth
    session = synth(tmp_path / "session", "--duration", "12")
    frames = [r.message.payload for r in mvalign.Recording(session / "session.mcap").records((mvalign.topics.MOCAP,))]
    joints = np.array([f.joint_in_world_m for f in frames], np.float64)
    return {j: joints[:, i] for i, j in enumerate(JOINT_NAMES)}


@pytest.mark.parametrize("version,bones", [("3.1", "global"), ("4.1", "local")])
def test_natnet_frames_through_the_bridge_with_losses_a_restart_and_the_server_gone(tmp_path, version, bones):
    from natnet_test_server import CLOCK_HZ, TRANSMIT_AFTER_S, NatNetTestServer
    joints = _session_joints(tmp_path)
    server = NatNetTestServer(joints, rate_hz=120.0, version=version, bones=bones)
    bridge = Bridge(None, "--lost-exit", "4", kind=["natnet", "--host", f"127.0.0.1:{server.port}"])
    try:
        bridge.wait_log("points at")
        bridge.receive(150)
        server.lose(7)                                               # Motive skipped 7 frames
        bridge.receive(300)
        server.restart(pause_s=1.0)                                  # Motive restarts: silent, then from frame 1
        bridge.wait_log("lost")
        bridge.wait_reopened()                                       # the bridge connects again
        bridge.receive(len(bridge.frames) + 100)
        server.change_models()                                       # a model added in Motive ...
        bridge.wait_reopened(opens=3)                                # ... its descriptions read again
        bridge.receive(len(bridge.frames) + 100)
        server.close()                                               # Motive gone: given up after 4 s
        code, summary = bridge.wait_exit()
    finally:
        if bridge.proc.poll() is None:
            bridge.proc.kill()
        bridge.sub.close()
        server.close()
    frames = [f for _, f in bridge.frames]
    numbers = [f.frame_number for f in frames]
    assert code == 1 and any("giving up" in l for l in bridge.log), "".join(bridge.log)
    assert summary["natnet_protocol"].startswith(version) and summary["natnet_bones"] == bones, summary
    assert summary["natnet_clock_hz"] == CLOCK_HZ and summary["source_restarts"] == 1 and summary["frames_skipped"] >= 7, summary
    assert summary["natnet_models_changed"] == 1 and summary["opens"] == 3 == server.connects, summary
    assert len(frames) >= 450 and all(b > a for a, b in zip(numbers, numbers[1:])), "increasing through the loss and the restart"
    names = next(f.marker_names for f in frames if f.marker_names)   # sent once a second
    row_marker, top_marker = names.index("Performer:Row"), names.index("Performer:HeadTop")
    truth = np.stack([joints[j] for j in JOINT_NAMES], axis=1)
    l_elbow = JOINT_NAMES.index("l_elbow")
    for f in frames:
        row = int(round(f.marker_in_world_m[row_marker, 0] * 1000))
        expected_lost = np.arange(14) == l_elbow if row in server.untracked_rows else np.zeros(14, bool)
        np.testing.assert_array_equal(f.occluded, expected_lost)
        np.testing.assert_allclose(f.joint_in_world_m[~f.occluded], truth[row][~f.occluded], atol=2e-5)
        assert f.marker_occluded[top_marker] == (row in server.occluded_rows)
        np.testing.assert_allclose(f.marker_residual_m[[row_marker, top_marker]], [0.0005, 0.001], atol=1e-7)
        n = f.hardware_frame_number
        assert f.rate_hz == 120.0 and f.device_t_ns == round((n - 1) / 120.0 * 1e9)
        tc = (n - 1) // 4
        assert tuple(f.timecode) == (0, tc // 1800 % 60, tc // 30 % 60, tc % 30, (n - 1) % 4)
    late = [f.latency_s for f in frames if f.hardware_frame_number > 240]  # the clock's rate known from 1 s on
    assert late and min(late) >= TRANSMIT_AFTER_S, "Motive's own latency is in each frame's"
    print(f"NatNet {version} ({bones} bones) through the bridge: {len(frames)} frames, {summary['frames_skipped']} skipped, "
          f"latency p50 {summary['latency_ms_p50']} ms, p99 {summary['latency_ms_p99']} ms")


def test_bones_are_found_local_or_global_from_their_lengths():
    from mvalign.bridge.natnet import Bone, NatNetLayout, SkeletonLayout

    class RB:
        def __init__(self, i, pos):
            self.id_num, self.pos = i, pos

    class Skel:
        id_num = 1

    class Frame:
        pass
    bones = [Bone(1, "Hip", -1, (0, 0, 1)), Bone(2, "Ab", 0, (0, 0, 0.1)), Bone(3, "Chest", 1, (0, 0, 0.3))]
    layout = NatNetLayout(skeletons=[SkeletonLayout(1, "S", bones, 0)])
    world = Skel()
    world.rigid_bodies = [RB(1, (2, 3, 1)), RB(2, (2, 3.1, 1.0)), RB(3, (2.3, 3.1, 1.0))]   # 0.1 and 0.3 apart
    local = Skel()
    local.rigid_bodies = [RB(1, (2, 3, 1)), RB(2, (0.1, 0, 0)), RB(3, (0, 0.3, 0))]
    frame = Frame()
    frame.skeletons = [world]
    assert not bones_are_local(layout, frame)
    frame.skeletons = [local]
    assert bones_are_local(layout, frame)


def test_no_natnet_server_is_named_and_given_up():
    port = free_port()
    p = subprocess.run([*CLIENT, "bridge", "natnet", "--host", f"127.0.0.1:{port}", "--publish", f"tcp://127.0.0.1:{free_port()}",
                        "--lost-exit", "2"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 1 and f"no NatNet server answering at natnet:127.0.0.1:{port}" in p.stderr, p.stderr
    p = subprocess.run([*CLIENT, "bridge", "natnet"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "give --host" in p.stderr
    p = subprocess.run([*CLIENT, "bridge", "natnet", "--host", "127.0.0.1:motive"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--host 127.0.0.1:motive: not HOST[:PORT]" in p.stderr, p.stderr
