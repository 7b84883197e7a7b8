"""mvalign-sim's recordings are MCAP that the `mcap` package reads, with every stream and the
ground truth; replay publishes them over ZeroMQ, with the faults it reports."""

import csv
import json
import subprocess

import numpy as np
import pytest
import zmq
from mcap.reader import NonSeekingReader, make_reader

import mvalign
from sim_tools import free_port, program


def subscriber(*topics):
    """A SUB socket on a free loopback port (the replay binds it), keeping everything it gets."""
    port = free_port()
    sub = zmq.Context.instance().socket(zmq.SUB)
    sub.setsockopt(zmq.RCVHWM, 0)
    sub.connect(f"tcp://127.0.0.1:{port}")
    for t in topics:
        sub.setsockopt(zmq.SUBSCRIBE, t)
    return port, sub


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    out = tmp_path_factory.mktemp("session")
    sim = program("mvalign-sim", "sim/mvalign-sim")
    subprocess.run([sim, "synth", "--duration", "30", "--no-openpose", "--out", str(out)], check=True, timeout=120,
                   stdout=subprocess.DEVNULL)
    return out


def test_recording_reads_with_the_mcap_package(session):
    with open(session / "session.mcap", "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 0
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        assert schemas == {"mvalign.proto.Envelope": "flatbuffer"}
        counts = {}
        truth_times = []
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "flatbuffer"
            m = mvalign.decode(message.data)
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/truth":
                assert isinstance(m.payload, mvalign.TruthFrame)
                truth_times.append(m.payload.mocap_time_s)
            elif channel.topic == "/mocap":
                assert isinstance(m.payload, mvalign.MocapFrame)
            elif channel.topic == "/keypoints":
                assert isinstance(m.payload, mvalign.KeypointFrame)
    with open(session / "truth_frames.csv") as f:
        frames = list(csv.DictReader(f))
    assert counts["/truth"] == counts["/keypoints"] == len(frames)
    assert counts["/mocap"] > 3000  # 100 Hz for the whole performance
    assert np.all(np.diff(truth_times) >= 0), "the true warp of a simultaneous session is monotonic"
    np.testing.assert_allclose(truth_times, [float(r["mocap_time_s"]) for r in frames], atol=1e-6)


def test_a_cut_off_recording_keeps_its_complete_records(session, tmp_path):
    data = (session / "session.mcap").read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2 + 7])  # as after a crash mid-write
    seen = 0
    with open(cut, "rb") as f:
        try:
            for record in NonSeekingReader(f).iter_messages(log_time_order=False):
                mvalign.decode(record[2].data)
                seen += 1
        except Exception:  # the reader stops at the cut record
            pass
    assert seen > 1000
    # Our own reader says where it stopped, and replays the rest.
    sim = program("mvalign-sim", "sim/mvalign-sim")
    port, sub = subscriber(b"")
    proc = subprocess.run([sim, "replay", str(cut), "--endpoint", f"tcp://127.0.0.1:{port}", "--speed", "max", "--wait-s", "10"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "cut off at byte" in proc.stderr
    report = json.loads(proc.stdout)
    received = 0
    while sub.poll(1000):
        sub.recv_multipart()
        received += 1
    sub.close()
    assert received == sum(report["sent"].values())
    assert received >= seen


def test_replay_with_faults_reports_what_it_did(session):
    sim = program("mvalign-sim", "sim/mvalign-sim")
    port, sub = subscriber(b"/keypoints", b"/mocap")
    proc = subprocess.Popen([sim, "replay", str(session / "session.mcap"), "--endpoint", f"tcp://127.0.0.1:{port}", "--speed", "max",
                             "--fault", "drop=0.02", "--fault", "malformed=0.01@/keypoints", "--fault", "duplicate=0.01",
                             "--fault", "reorder=0.01", "--seed", "4", "--topics", "/mocap,/keypoints"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    received = {"/mocap": 0, "/keypoints": 0}
    rejected = 0
    seqs = {"/mocap": [], "/keypoints": []}
    while True:
        if not sub.poll(3000):
            break
        topic, buf = sub.recv_multipart()
        received[topic.decode()] += 1
        try:
            seqs[topic.decode()].append(mvalign.decode(buf).header.seq)
        except mvalign.DecodeError:
            rejected += 1
    out, err = proc.communicate(timeout=30)
    sub.close()
    assert proc.returncode == 0, err
    report = json.loads(out)
    assert received == report["sent"], "as fast as the receiver takes it: nothing lost on the way"
    f = report["faults"]
    assert f["dropped"] > 0 and f["duplicated"] > 0 and f["reordered"] > 0 and f["malformed"] > 0
    assert rejected == f["malformed"], "a malformed buffer never decodes"
    mocap = np.array(seqs["/mocap"])
    assert (np.diff(mocap) < 0).sum() > 0, "reordered messages arrive out of order"
    assert (np.diff(mocap) == 0).sum() > 0, "duplicates arrive twice"
    assert (np.diff(mocap) > 1).sum() > 0, "drops leave gaps"
