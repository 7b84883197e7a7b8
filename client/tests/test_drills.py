"""Fault drills against a real mvalignd over loopback. Each test's docstring says what it proves.
Timings are printed, never asserted (the benchmarks hold the bars)."""

import os
import resource
import subprocess
import threading
import time

import numpy as np
import pytest
import zmq

import mvalign
from daemon_tools import Daemon, replay, synth
from mvalign.proto import Envelope as _Envelope, KeypointFrame as _KeypointFrame, Person as _Person
from mvalign.proto.Keypoint2 import CreateKeypoint2
from mvalign.proto.Payload import Payload as _Payload
from sim_tools import free_port, program


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    return synth(tmp_path_factory.mktemp("drills"), "--duration", "40")


def keypoint_count(session):
    return sum(1 for _ in mvalign.Recording(session / "session.mcap").records(topics=("/keypoints",)))


def peak_rss_mb(pid):
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def test_kill_9_keeps_the_recording_and_a_restarted_daemon_starts_a_new_one(session, tmp_path, request):
    """Proves: mvalignd killed with SIGKILL mid-session leaves a recording that reads to its last
    complete record, holding every result a client got before the kill; a daemon restarted on the
    same ports and recording path writes a new file beside it (the first is not touched), and a
    client subscribed throughout follows it: it sees the restart and the new daemon's results."""
    first = Daemon(tmp_path, session / "camera.yml")
    request.addfinalizer(first.__exit__)
    sub = mvalign.Subscriber(first.endpoints.results, "/results")
    request.addfinalizer(sub.close)
    time.sleep(0.5)
    sim = program("mvalign-sim", "sim/mvalign-sim")
    replayer = subprocess.Popen([sim, "replay", str(session / "session.mcap"), "--endpoint", first.input,
                                 "--topics", "/mocap,/keypoints", "--speed", "4"], stdout=subprocess.DEVNULL)
    request.addfinalizer(replayer.kill)
    got = []
    end = time.monotonic() + 30.0  # the first alignment (20 s of video at 4 x), then some tracking
    while len(got) < 90 and time.monotonic() < end:
        m = sub.receive(timeout_s=0.1)
        if m is not None and m.payload.state == "committed":
            got.append(m.payload.video_frame_index)
    first.proc.kill()
    first.proc.wait(timeout=10)
    alive = replayer.poll() is None
    replayer.kill()
    while sub.receive(timeout_s=0.5) is not None:  # what the killed daemon sent before it died
        pass
    assert len(got) >= 90 and alive, "killed mid-session, after results came"
    rec = mvalign.Recording(first.recording)
    records = list(rec.records())
    recorded = {r.message.payload.video_frame_index for r in records
                if r.topic == "/results" and r.message.payload.state == "committed"}
    # A result is recorded right after it is sent: the kill may fall between the two for the last.
    assert len(set(got) - recorded) <= 1, f"{len(set(got) - recorded)} results a client got are not in the recording"
    assert sum(r.topic == "/keypoints" for r in records) >= len(recorded)
    size_after_kill = first.recording.stat().st_size
    print(f"kill -9 after {len(got)} results: {len(records)} records read back ({size_after_kill} bytes, cut off: {rec.truncated})")

    second = Daemon(tmp_path, session / "camera.yml", ports=first.ports)
    request.addfinalizer(second.__exit__)
    time.sleep(1.0)
    sent = replay(session / "session.mcap", second.input, "--speed", "20")["sent"]["/keypoints"]
    after = []
    end = time.monotonic() + 30
    while len(after) < sent and time.monotonic() < end:
        m = sub.receive(timeout_s=0.5)
        if m is not None and m.payload.state == "committed":
            after.append(m)
    assert len(after) == sent, "the client follows the restarted daemon"
    assert sub.health["mvalignd"].restarts == 1
    second.settle()
    assert second.statuses[-1].recording_path.endswith("daemon-2.mcap")
    assert first.recording.stat().st_size == size_after_kill, "the killed daemon's recording is kept as it was"
    code, err = second.stop()
    assert code == 0, err
    assert sum(1 for r in mvalign.Recording(tmp_path / "daemon-2.mcap").records(topics=("/keypoints",))) == sent


def test_subscribers_that_stall_or_churn_do_not_hold_up_the_loop(session, tmp_path, request):
    """Proves: a subscriber that never reads (results and preview) and clients that connect and
    disconnect in a loop (results, status, control) cost the other subscribers nothing: every
    result still reaches a well-behaved subscriber, the daemon's memory stays bounded, and its
    per-frame loop time (p99, printed) stays at its usual level."""
    d = Daemon(tmp_path, session / "camera.yml")
    request.addfinalizer(d.__exit__)
    ctx = zmq.Context.instance()
    stuck = []
    for endpoint in (d.endpoints.results, d.endpoints.preview):
        s = ctx.socket(zmq.SUB)
        s.setsockopt(zmq.RCVHWM, 1)
        s.setsockopt(zmq.SUBSCRIBE, b"")
        s.connect(endpoint)
        stuck.append(s)
    request.addfinalizer(lambda: [s.close(linger=0) for s in stuck])
    stop = threading.Event()
    churned = [0]

    def churn():
        while not stop.is_set():
            for endpoint, kind in ((d.endpoints.results, zmq.SUB), (d.endpoints.status, zmq.SUB), (d.endpoints.control, zmq.DEALER)):
                s = ctx.socket(kind)
                if kind == zmq.SUB:
                    s.setsockopt(zmq.SUBSCRIBE, b"")
                s.connect(endpoint)
                if kind == zmq.DEALER:
                    s.send(mvalign.encode_control_request(0, time.time_ns(), "churn", 1, "state_query"))
                time.sleep(0.005)
                s.close(linger=0)
                churned[0] += 1

    churner = threading.Thread(target=churn, daemon=True)
    churner.start()
    request.addfinalizer(stop.set)
    d.pump(1.0)
    sent = replay(session / "session.mcap", d.input, "--speed", "20")["sent"]["/keypoints"]
    d.settle()
    stop.set()
    churner.join(timeout=10)
    assert len(d.by_frame) == sent, "every result reaches the subscriber that reads"
    rss = peak_rss_mb(d.proc.pid)
    align = {x["name"]: x for x in d.statuses[-1].latencies}["align"]
    print(f"stalled + churning subscribers ({churned[0]} connections): per-frame loop p50 {align['p50_ms']:.2f} ms, "
          f"p99 {align['p99_ms']:.2f} ms; peak RSS {rss:.0f} MB")
    assert rss < 400, f"the daemon's memory grew to {rss:.0f} MB"
    code, err = d.stop()
    assert code == 0, err


# ---- a flood of bad input ----------------------------------------------------------------------

def keypoints_envelope(index, persons, joints, seq, source, x=100.0):
    """A KeypointFrame as bytes, with any number of persons and joints (the encoder refuses those)."""
    b = mvalign.encoders.flatbuffers.Builder(1024)
    ps = []
    for _ in range(persons):
        _Person.StartKeypointsVector(b, joints)
        for _ in range(joints):
            CreateKeypoint2(b, x, 200.0, 0.9)
        vec = b.EndVector()
        _Person.Start(b)
        _Person.AddKeypoints(b, vec)
        ps.append(_Person.End(b))
    _KeypointFrame.StartPersonsVector(b, len(ps))
    for p in reversed(ps):
        b.PrependUOffsetTRelative(p)
    vec = b.EndVector()
    _KeypointFrame.Start(b)
    _KeypointFrame.AddVideoFrameIndex(b, index)
    _KeypointFrame.AddPersons(b, vec)
    table = _KeypointFrame.End(b)
    src = b.CreateString(source)
    _Envelope.Start(b)
    _Envelope.AddSeq(b, seq)
    _Envelope.AddSource(b, src)
    _Envelope.AddPayloadType(b, _Payload.KeypointFrame)
    _Envelope.AddPayload(b, table)
    b.Finish(_Envelope.End(b), file_identifier=mvalign.messages.FILE_IDENTIFIER)
    return bytes(b.Output())


def mocap_envelope(number, rate_hz, seq, source, scale=1.0):
    f = mvalign.MocapFrame(number, rate_hz, (0, 0, 0, 0, 0), 0, 0.0, 0, "",
                           np.full((14, 3), 0.5 * scale, np.float32), np.zeros(14, bool),
                           np.zeros((0, 3), np.float32), np.zeros(0, np.float32), np.zeros(0, bool), [])
    return mvalign.encode(f, seq, time.time_ns(), source)


def flood_kinds(real_mocap, real_keypoints):
    """Every kind of bad input, by name: a function of a sequence number and a random generator
    giving (topic, bytes). Malformed, oversized, and valid but absurd, most under the real streams'
    own source names (with sequence numbers far from theirs)."""
    leap = 1 << 40
    kp, mo = real_keypoints, real_mocap
    return {
        "noise": lambda q, r: (b"/keypoints", r.bytes(int(r.integers(1, 400)))),
        "cut off": lambda q, r: (b"/keypoints", keypoints_envelope(5, 1, 14, q, kp)[:60]),
        "bare header": lambda q, r: (b"/mocap", b"MVA1" * 8),
        "5000 joints": lambda q, r: (b"/keypoints", keypoints_envelope(5, 1, 5000, q, kp)),
        "2000 persons": lambda q, r: (b"/keypoints", keypoints_envelope(5, 2000, 14, q, kp)),
        "negative index": lambda q, r: (b"/keypoints", keypoints_envelope(-7, 1, 14, q, kp)),
        "2^40 leaps": lambda q, r: (b"/keypoints", keypoints_envelope(leap + int(r.integers(0, 1 << 20)), 1, 14, q, kp)),
        "NaN keypoints": lambda q, r: (b"/keypoints", keypoints_envelope(5, 1, 14, q, "nan-detector", x=float("nan"))),
        "beyond any image": lambda q, r: (b"/keypoints", keypoints_envelope(5, 1, 14, q, kp, x=3e12)),
        "10^9 Hz": lambda q, r: (b"/mocap", mocap_envelope(10, 1e9, q, mo)),
        "NaN rate": lambda q, r: (b"/mocap", mocap_envelope(10, float("nan"), q, mo)),
        "NaN joints": lambda q, r: (b"/mocap", mocap_envelope(10, 100.0, q, mo, scale=float("nan"))),
        "millimetres": lambda q, r: (b"/mocap", mocap_envelope(10, 100.0, q, mo, scale=3000)),
        "negative frame": lambda q, r: (b"/mocap", mocap_envelope(-3, 100.0, q, mo)),
        "second mocap": lambda q, r: (b"/mocap", mocap_envelope(int(r.integers(0, 10000)), 100.0, q, "stray-bridge")),
        "second keypoints": lambda q, r: (b"/keypoints", keypoints_envelope(int(r.integers(0, 1000)), 1, 14, q, "stray-detector")),
    }


def flood_messages(real_mocap, real_keypoints, kinds=None, variants=8):
    """The flood as a list of turns: in each, one (topic, bytes) of every kind (`variants` messages
    of each, made once), and every 400th turn one message over the size limit (ZeroMQ closes the
    connection on it: what follows waits for the reconnection). Sent again and again."""
    seq = iter(range(1 << 50, (1 << 50) + 10_000_000))
    rng = np.random.default_rng(7)
    made = [[m(next(seq), rng) for _ in range(variants)]
            for name, m in flood_kinds(real_mocap, real_keypoints).items() if kinds is None or name in kinds]
    turns = [[messages[t % variants] for messages in made] for t in range(400)]
    if kinds is None or "oversized" in kinds:
        turns[-1].append((b"/video", b"\x00" * (2 << 20)))
    return turns


def test_a_flood_of_bad_input_is_counted_and_refused_and_the_results_do_not_change(session, tmp_path, request):
    """Proves: malformed, oversized (over inputs.max_message_bytes) and valid-but-absurd envelopes
    (thousands of joints or persons, NaN, negative frame indices, indices leaping by 2^40, mocap at
    10^9 Hz or in millimetres, a second mocap and keypoint source), sent from another publisher
    from the first frames of a session to its end (about 5000 a second), are refused and counted in
    Status with their reasons; the daemon's memory stays bounded; and the results of the real
    stream are those of the same session without the flood (a result for every frame, the same
    warp)."""
    clean_dir = tmp_path / "clean"
    clean_dir.mkdir()
    clean = Daemon(clean_dir, session / "camera.yml")
    request.addfinalizer(clean.__exit__)
    clean.pump(1.0)
    sent = replay(session / "session.mcap", clean.input, "--speed", "10")["sent"]["/keypoints"]
    clean.settle()
    clean.stop()
    assert len(clean.by_frame) == sent

    sources = {t: next(mvalign.Recording(session / "session.mcap").records(topics=(t,))).message.header.source for t in ("/mocap", "/keypoints")}
    flood_endpoint = f"tcp://127.0.0.1:{free_port()}"
    ctx = zmq.Context.instance()
    flood = ctx.socket(zmq.PUB)
    flood.setsockopt(zmq.SNDHWM, 1000)
    flood.bind(flood_endpoint)
    request.addfinalizer(lambda: flood.close(linger=0))
    # A studio names the sources it aligns (else the first plausible one is followed, which a
    # stray publisher that starts first would be).
    d = Daemon(tmp_path, session / "camera.yml", "inputs.max_message_bytes=1048576", f'inputs.mocap_source="{sources["/mocap"]}"',
               f'inputs.keypoints_source="{sources["/keypoints"]}"', extra_inputs=(flood_endpoint,))
    request.addfinalizer(d.__exit__)
    stop = threading.Event()
    flooded, flood_s = [0], [0.0]

    turns = flood_messages(sources["/mocap"], sources["/keypoints"])  # made before the session starts

    def send_flood():
        t0 = time.monotonic()
        for topic, body in (m for n in range(10 ** 9) for m in turns[n % len(turns)]):
            if stop.is_set():
                flood_s[0] = time.monotonic() - t0
                return
            try:
                flood.send_multipart([topic, body], zmq.NOBLOCK)
                flooded[0] += 1
            except zmq.Again:
                time.sleep(0.001)
            if flooded[0] % 16 == 0:
                time.sleep(0.0005)

    flooder = threading.Thread(target=send_flood, daemon=True)
    request.addfinalizer(stop.set)
    d.pump(1.0)
    sim = program("mvalign-sim", "sim/mvalign-sim")
    replayer = subprocess.Popen([sim, "replay", str(session / "session.mcap"), "--endpoint", d.input, "--topics", "/mocap,/keypoints",
                                 "--speed", "10"], stdout=subprocess.DEVNULL)
    request.addfinalizer(replayer.kill)
    # From the stream's first frames on: a source's first frame sets its numbering, and a flood
    # there first would make the real stream's first 29 frames the leap (DESIGN: the input gate).
    while not any(s["name"] == "keypoints" and s["received"] > 30 for st in d.statuses[-1:] for s in st.streams):
        d.pump(0.1)
    flooder.start()
    while replayer.poll() is None:
        d.pump(0.2)
    stop.set()
    flooder.join(timeout=10)
    d.settle()
    status = d.statuses[-1]
    rss = peak_rss_mb(d.proc.pid)
    refused = sum(s["rejected"] for s in status.streams)
    print(f"flood: {flooded[0]} bad messages sent in {flood_s[0]:.1f} s, {refused} refused by the daemon (the rest dropped by "
          f"ZeroMQ at the high-water mark and with the closed connections); peak RSS {rss:.0f} MB; status: {status.message}")
    assert flooded[0] > 1000, "the flood was sent"
    assert len(d.by_frame) == sent, "a result for every real frame"
    shift_ms = np.array([abs(d.by_frame[i].mocap_time_s - clean.by_frame[i].mocap_time_s) * 1e3 for i in clean.by_frame])
    assert np.mean(shift_ms < 1.0) > 0.99, f"the warp moved under the flood: median {np.median(shift_ms):.2f} ms"
    for said in ("rejected buffers", "implausible inputs", "inputs refused", "input connections dropped"):
        assert said in status.message, f"Status says nothing of {said!r}: {status.message}"
    code, log = d.stop()
    assert code == 0, log
    for said in ("5000 joints", "persons in one keypoint frame", "is negative", "jumps by", "not metres", "mocap rate",
                 "not the mocap source configured", "not the keypoints source configured", "beyond any image"):
        assert said in log, f"the daemon's log says nothing of {said!r}"
    streams = {s["name"]: s for s in status.streams}
    assert streams["keypoints"]["rejected"] > 100 and streams["mocap"]["rejected"] > 100
    assert rss < 400, f"the daemon's memory grew to {rss:.0f} MB under the flood"


# ---- a disk that fills -------------------------------------------------------------------------

def small_disk(tmp_path, request, size_kb):
    """A directory on a tmpfs of `size_kb` (as root), else None."""
    if os.geteuid() != 0:
        return None
    where = tmp_path / "small-disk"
    where.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kb}k", "tmpfs", str(where)], capture_output=True).returncode != 0:
        return None
    request.addfinalizer(lambda: subprocess.run(["umount", "-l", str(where)], capture_output=True))
    return where


def test_a_disk_that_fills_while_recording_ends_the_recording_cleanly_and_alignment_goes_on(session, tmp_path, request):
    """Proves: when the recording's disk fills (a 512 KB tmpfs as root; else the file-size limit,
    RLIMIT_FSIZE), the recording stops at its last whole record and reads back, Status says that it
    stopped and why (and no longer reports a recording), and every frame is still aligned."""
    disk = small_disk(tmp_path, request, 512)
    limit = None
    if disk is None:
        disk, limit = tmp_path, 512 * 1024
    preexec = (lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))) if limit else None
    d = Daemon(disk, session / "camera.yml", preexec_fn=preexec)
    request.addfinalizer(d.__exit__)
    d.pump(1.0)
    sent = replay(session / "session.mcap", d.input, "--speed", "20")["sent"]["/keypoints"]
    d.settle()
    status = d.statuses[-1]
    print(f"disk full ({'tmpfs' if limit is None else 'RLIMIT_FSIZE'}): {status.message}")
    assert len(d.by_frame) == sent, "alignment goes on without its recording"
    assert "recording stopped" in status.message and ("No space left" in status.message or "too large" in status.message)
    assert not status.recording
    rec = mvalign.Recording(d.recording)
    kept = list(rec.records())
    assert len(kept) > 100 and not rec.undecodable
    assert d.recording.stat().st_size <= 512 * 1024
    code, err = d.stop()
    assert code == 0, err
