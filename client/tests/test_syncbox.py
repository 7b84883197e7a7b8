"""The sync box chain as processes on loopback: the firmware core on its simulated board
(syncbox-softbox) -> mvalign-syncbox over TCP -> SyncEvents to a Python subscriber; the box
"unplugged" (its process killed) and back, found again."""

import json
import pathlib
import subprocess
import time

import numpy as np
import pytest

import mvalign
from sim_tools import free_ports, program


def softbox(port, *args):
    return subprocess.Popen([program("syncbox-softbox", "firmware/syncbox-softbox"), "--port", str(port), *args],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def wait_for_port(proc, port, timeout_s=5.0):
    import socket
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        assert proc.poll() is None, proc.stderr.read()
        time.sleep(0.05)
    raise AssertionError(f"syncbox-softbox did not listen on {port}")


def sync_events(sub, seconds):
    out, statuses = [], []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        m = sub.receive(timeout_s=0.2)
        if m is None:
            continue
        (out if isinstance(m.payload, mvalign.SyncEvent) else statuses).append(m.payload)
    return out, statuses


def test_sync_box_edges_reach_a_subscriber_and_an_unplugged_box_is_found_again():
    box_port, pub_port = free_ports(2)
    box = softbox(box_port, "--sync-hz", "100", "--ppm", "25")
    wait_for_port(box, box_port)
    link = subprocess.Popen([program("mvalign-syncbox", "daemon/app/mvalign-syncbox"), "--device", f"tcp:127.0.0.1:{box_port}",
                             "--publish", f"tcp://127.0.0.1:{pub_port}", "--output", "0:follow:0:3/5:0.002", "--led", "0",
                             "--set", "syncbox.reopen_every_s=0.2", "--seconds", "30"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        with mvalign.Subscriber(f"tcp://127.0.0.1:{pub_port}") as sub:
            first, statuses = sync_events(sub, 3.0)
            sync = [e for e in first if e.channel == 0]
            camera = [e for e in first if e.channel == 0x80]
            assert len(sync) > 150 and len(camera) > 90, (len(sync), len(camera))
            # 60 fps from the 100 Hz sync, 2 ms after it: each pulse's box time sits on the sync's line
            period_ns = (camera[-1].t_ns - camera[0].t_ns) / (camera[-1].counter - camera[0].counter)
            assert abs(period_ns - 1e9 / 60 * (1 - 25e-6)) < 50, period_ns
            assert all(e.host_clock == "host_monotonic" and e.host_uncertainty_ns >= 0 for e in first), first[:2]
            assert all(b.counter == a.counter + 1 for a, b in zip(sync, sync[1:])), "no sync edge lost"
            assert statuses and "connected" in statuses[-1].message
            # unplugged: the box's process goes; mvalign-syncbox says so and waits
            box.kill()
            box.wait(timeout=10)
            _, statuses = sync_events(sub, 1.5)
            assert any("waiting for the box" in s.message or "box lost" in s.message for s in statuses), [s.message for s in statuses]
            # plugged back: found again, counting from zero in a new session
            box = softbox(box_port, "--sync-hz", "100")
            again, _ = sync_events(sub, 3.0)
            assert sum(1 for e in again if e.channel == 0) > 100
    finally:
        link.terminate()
        out, err = link.communicate(timeout=20)
        box.kill()
        box.wait(timeout=10)
    assert link.returncode == 0, err
    report = json.loads(out)
    assert report["sessions"] >= 2 and report["losses"] >= 1, report
    assert report["bad_frames"] == 0 and report["frames_lost"] == 0, report
    assert "box lost" in err and "connected to" in err


def test_a_box_that_is_not_there_is_reported_and_waited_for():
    (pub_port,) = free_ports(1)
    link = subprocess.run([program("mvalign-syncbox", "daemon/app/mvalign-syncbox"), "--device", "tcp:127.0.0.1:9",
                           "--publish", f"tcp://127.0.0.1:{pub_port}", "--seconds", "1"], capture_output=True, text=True, timeout=30)
    assert link.returncode == 0, link.stderr
    assert "tcp:127.0.0.1:9" in link.stderr and "trying again" in link.stderr
    assert json.loads(link.stdout)["sessions"] == 0
    bad = subprocess.run([program("mvalign-syncbox", "daemon/app/mvalign-syncbox"), "--output", "0:follow:0:3:0"],
                         capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and "MUL/DIV" in bad.stderr


def qemu_box(uart_port):
    """The sync box's Cortex-M3 image in QEMU, its UART on a loopback TCP port (skips without them)."""
    import shutil
    elf = pathlib.Path(program("mvalign-syncbox", "daemon/app/mvalign-syncbox")).parents[2] / "firmware" / "cross" / "syncbox_mps2.elf"
    qemu = shutil.which("qemu-system-arm")
    if not qemu or not elf.is_file():
        pytest.skip(f"needs qemu-system-arm and {elf} (arm-none-eabi-gcc; .ci/debian-packages.txt lists both)")
    box = subprocess.Popen([qemu, "-machine", "mps2-an385", "-cpu", "cortex-m3", "-nographic", "-monitor", "none",
                            "-serial", f"tcp:127.0.0.1:{uart_port},server=on,wait=off", "-kernel", str(elf)],
                           stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wait_for_port(box, uart_port, timeout_s=15)
    return box


def test_the_firmware_in_qemu_triggers_cameras_locked_to_the_sync():
    """The firmware core cross-built for Cortex-M3, running in QEMU (mps2-an385), its protocol on
    the emulated UART, read by mvalign-syncbox's link: the same code as on a box."""
    uart_port, pub_port = free_ports(2)
    box = qemu_box(uart_port)
    try:
        link = subprocess.Popen([program("mvalign-syncbox", "daemon/app/mvalign-syncbox"), "--device", f"tcp:127.0.0.1:{uart_port}",
                                 "--publish", f"tcp://127.0.0.1:{pub_port}", "--output", "0:follow:0:3/10:0.001", "--seconds", "8"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        with mvalign.Subscriber(f"tcp://127.0.0.1:{pub_port}") as sub:
            events, _ = sync_events(sub, 5.0)
        out, err = link.communicate(timeout=30)
    finally:
        box.kill()
        box.wait(timeout=10)
    assert link.returncode == 0, err
    report = json.loads(out)
    assert report["sessions"] == 1 and report["bad_frames"] == 0 and report["frames_lost"] == 0, report
    sync = [e for e in events if e.channel == 0]
    camera = [e for e in events if e.channel == 0x80]
    assert len(sync) > 200 and len(camera) > 60, (len(sync), len(camera))
    # The board's sync is 100 Hz on its own 25 MHz clock: 10 ms apart to the tick (40 ns).
    assert all(abs(b.t_ns - a.t_ns - 10_000_000) <= 40 for a, b in zip(sync, sync[1:]) if b.counter == a.counter + 1)
    # Pulse j is due 1 ms after input position n0 + j x 10/3: after the last sync edge before it by
    # 1 ms plus 0, 1/3 or 2/3 of a sync period, to a tick or two (rounding to the 25 MHz clock).
    sync_t = sorted(e.t_ns for e in sync)
    offsets = [c.t_ns - max((t for t in sync_t if t <= c.t_ns), default=c.t_ns) for c in camera if c.t_ns > sync_t[0]]
    wanted = (1_000_000, 1_000_000 + 10_000_000 / 3, 1_000_000 + 20_000_000 / 3)
    assert all(min(abs(o - w) for w in wanted) <= 80 for o in offsets), sorted(set(offsets))[:6]
    periods = [(b.t_ns - a.t_ns) / (b.counter - a.counter) for a, b in zip(camera, camera[1:]) if b.counter > a.counter]
    assert all(abs(p - 1e9 / 30) < 100 for p in periods), periods[:5]


def test_the_qemu_box_gives_mvalignd_the_warp(tmp_path, request):
    """QEMU's box -> mvalign-syncbox -> mvalignd beside a replayed session: each video frame's
    mocap time is where the box put its camera pulse on the mocap sync's line."""
    import threading
    from daemon_tools import Daemon, replay, synth
    session = synth(tmp_path / "session", "--duration", "30")
    uart_port, sync_port, *ports = free_ports(7)
    ports = dict(zip(("input", "results", "status", "preview", "control"), ports))
    box = qemu_box(uart_port)
    request.addfinalizer(lambda: (box.kill(), box.wait(timeout=10)))
    link = subprocess.Popen([program("mvalign-syncbox", "daemon/app/mvalign-syncbox"), "--device", f"tcp:127.0.0.1:{uart_port}",
                             "--publish", f"tcp://127.0.0.1:{sync_port}", "--output", "0:follow:0:3/10:0", "--seconds", "90"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    request.addfinalizer(lambda: (link.terminate(), link.communicate(timeout=20)))
    edges, stop = [], threading.Event()

    def listen():  # the box's edges as the test sees them, to say where each pulse fell
        with mvalign.Subscriber(f"tcp://127.0.0.1:{sync_port}") as sub:
            while not stop.is_set():
                m = sub.receive(timeout_s=0.2)
                if m is not None and isinstance(m.payload, mvalign.SyncEvent):
                    edges.append(m.payload)
    listener = threading.Thread(target=listen)
    listener.start()
    d = Daemon(tmp_path, session / "camera.yml", f'inputs.endpoints=["tcp://127.0.0.1:{ports["input"]}", "tcp://127.0.0.1:{sync_port}"]',
               "sync.camera_channel=128", "sync.mocap_channel=0", "sync.camera_offset=0", "sync.mocap_offset=0", ports=ports)
    request.addfinalizer(lambda: d.__exit__())
    try:
        d.pump(3.0)  # the box locks its trigger to the sync and the link has its clock
        report = replay(session / "session.mcap", d.input, "--speed", "4", topics="/mocap,/keypoints")
        d.settle(timeout=120)
    finally:
        stop.set()
        listener.join(timeout=10)
    assert len(d.by_frame) == report["sent"]["/keypoints"]
    sync = sorted((e.counter, e.t_ns) for e in edges if e.channel == 0)
    pulses = sorted((e.counter, e.t_ns) for e in edges if e.channel == 0x80)
    assert len(sync) > 100 and len(pulses) > 30
    # lines through the box's edges (exact on its clock): counter -> box time
    fit = lambda pts: np.polyfit([c for c, _ in pts], [t for _, t in pts], 1)
    sync_line, pulse_line = fit(sync), fit(pulses)
    frames = np.array(sorted(d.by_frame))
    expected_s = (np.polyval(pulse_line, frames) - sync_line[1]) / sync_line[0] / 100.0  # mocap frames at 100 Hz
    got_s = np.array([d.by_frame[v].mocap_time_s for v in frames])
    error_us = np.abs(got_s - expected_s) * 1e6
    print(f"QEMU box -> mvalignd: {len(frames)} frames, mocap time against the box's pulses: max {error_us.max():.3f} us, "
          f"offset from the simulator's own warp {np.median(got_s - frames / 30.0) * 1e3:.1f} ms")
    assert error_us.max() < 1.0, "to within the box's resolution (40 ns) and the fits' rounding"
    assert d.statuses[-1].sync_confidence == 1.0


def test_the_led_in_the_picture_gives_mvalignd_the_camera_offset(tmp_path, request):
    """The studio path on pixels: a simulated session whose box counts from before it (camera
    counters 1000 ahead, mocap 241), its LED drawn in the rendered frames; the frames (JPEG) go
    to mvalign-client detect with --led-region, which measures the LED beside the body's joints,
    and the mocap and the box's edges straight to mvalignd. mvalignd reads the frame code back
    from those levels (the camera's offset) and takes the mocap's from its frames' stamps."""
    import sys
    from daemon_tools import Daemon, replay, synth
    from test_detect import mediapipe_or_skip
    mediapipe_or_skip()
    session = synth(tmp_path / "session", "--duration", "20", "--sync-box", "--video-in-recording")
    region = (session / "led_region.txt").read_text().strip()
    replay_port, detect_port, *ports = free_ports(7)
    ports = dict(zip(("input", "results", "status", "preview", "control"), ports))
    replay_ep, detect_ep = f"tcp://127.0.0.1:{replay_port}", f"tcp://127.0.0.1:{detect_port}"
    d = Daemon(tmp_path, session / "camera.yml", f'inputs.endpoints=["{replay_ep}", "{detect_ep}"]', ports=ports)
    request.addfinalizer(lambda: d.__exit__())
    detect = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "detect", "--subscribe", replay_ep, "--publish", detect_ep,
                               "--led-region", region, "--idle-exit", "5"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    request.addfinalizer(lambda: detect.kill() if detect.poll() is None else None)
    d.pump(3.0)  # the detector's model loads; the daemon connects to both
    # Half speed: the detector keeps up (a frame it has no time for is skipped, as live).
    report = replay(session / "session.mcap", replay_ep, "--speed", "0.5", topics="/mocap,/sync,/video")
    out, err = detect.communicate(timeout=120)
    assert detect.returncode == 0, err[-2000:]
    counts = json.loads(out.strip().splitlines()[-1])
    d.settle(timeout=60)
    status = d.statuses[-1]
    print(f"LED in the picture: {counts['published']} of {report['sent']['/video']} frames detected; {status.message}")
    assert "camera offset +1000 (led code)" in status.message and "mocap offset +241 (host times)" in status.message, status.message
    truth = np.genfromtxt(session / "truth.csv", delimiter=",", skip_header=1)
    frames = np.array(sorted(d.by_frame))
    assert len(frames) >= 0.8 * counts["published"]
    error_ms = np.abs(np.array([d.by_frame[v].mocap_time_s for v in frames]) - truth[frames, 1]) * 1e3
    print(f"  {len(frames)} frames committed, temporal error median {np.median(error_ms):.3f} ms, max {error_ms.max():.3f} ms")
    assert np.median(error_ms) < 0.5, "the box's timestamps, not the motion's"
