"""End to end over loopback: mvalign-sim replay -> mvalignd -> a Python subscriber, with the
accuracy of what comes out, the faults it is told of, its recording, and its config checks."""

import json
import subprocess
import tomllib

import numpy as np
import pytest
from mcap.reader import make_reader

import mvalign
from daemon_tools import TIME_SCALE, Daemon, replay, synth
from sim_tools import ROOT, program

DATA = ROOT.parent / "shared" / "data"


@pytest.fixture(scope="module")
def simultaneous(tmp_path_factory):
    return synth(tmp_path_factory.mktemp("simultaneous"), "--duration", "90")


def errors(by_frame, truth_csv):
    truth = np.genfromtxt(truth_csv, delimiter=",", skip_header=1)
    frames = np.array(sorted(by_frame))
    t = np.array([by_frame[i].mocap_time_s for i in frames])
    proj = np.array([by_frame[i].projected_px for i in frames])
    true_joints = truth[frames, 2:].reshape(-1, 14, 2)
    per_frame = np.nanmean(np.linalg.norm(proj - true_joints, axis=2), axis=1)
    errors.median_px = float(np.nanmedian(per_frame))
    return float(np.nanmean(per_frame)), np.median(np.abs(t - truth[frames, 1])) * 1e3, t


def test_simultaneous_session_live(simultaneous, tmp_path, request):
    d = Daemon(tmp_path, simultaneous / "camera.yml")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    report = replay(simultaneous / "session.mcap", d.input, "--speed", "20")
    d.settle()
    frames = report["sent"]["/keypoints"]
    assert len(d.by_frame) == frames, "an AlignmentResult for every video frame"
    spatial, temporal_ms, _ = errors(d.by_frame, simultaneous / "truth.csv")
    print(f"live simultaneous: spatial mean {spatial:.2f} px, temporal median {temporal_ms:.1f} ms")
    assert spatial < 8.5 and temporal_ms < 33.4
    r = next(iter(d.by_frame.values()))
    assert r.state == "committed" and r.stage_times_ns[0] > 0
    status = d.statuses[-1]
    streams = {s["name"]: s for s in status.streams}
    assert streams["keypoints"]["received"] == frames and streams["mocap"]["received"] == report["sent"]["/mocap"]
    assert status.lag_frames == 60 and status.recording
    reply = d.ask("state_query")
    assert reply.ok and reply.state == "tracking"
    code, err = d.stop()
    assert code == 0, err
    # The recording is complete: every input and every result (a committed one per frame, after the
    # "acquiring" ones of the frames before the first alignment).
    with open(d.recording, "rb") as f:
        counts, states = {}, {}
        for _, channel, message in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/results":
                state = mvalign.decode(message.data).payload.state
                states[state] = states.get(state, 0) + 1
    assert counts["/keypoints"] == frames and counts["/mocap"] == report["sent"]["/mocap"]
    assert states["committed"] == frames and states["acquiring"] >= 20 * 30 - 30 and counts["/results"] == sum(states.values())


def test_sync_box_gives_the_warp(tmp_path, request):
    # A sync box timestamps camera exposures and mocap frames on its clock: the warp is known,
    # the first alignment needs 5 s of video (the camera) instead of 20. The box counts from its
    # own start: the daemon learns which of its pulses each video frame is from the LED code in
    # the keypoint frames, and which mocap frame each sync edge is from the mocap frames' stamps.
    session = synth(tmp_path / "synced", "--duration", "60", "--sync-box")
    d = Daemon(tmp_path, session / "camera.yml")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    report = replay(session / "session.mcap", d.input, "--speed", "20", topics="/mocap,/keypoints,/sync")
    d.settle()
    assert len(d.by_frame) == report["sent"]["/keypoints"]
    spatial, temporal_ms, _ = errors(d.by_frame, session / "truth.csv")
    print(f"live with a sync box: spatial mean {spatial:.2f} px, temporal median {temporal_ms:.2f} ms")
    assert temporal_ms < 0.5 and spatial < 8.5
    status = d.statuses[-1]
    streams = {s["name"]: s for s in status.streams}
    assert streams["sync"]["received"] == report["sent"]["/sync"]
    assert status.sync_confidence == 1.0
    assert "camera offset +1000 (led code)" in status.message and "mocap offset +241 (host times)" in status.message, status.message


def test_online_matches_offline(simultaneous, tmp_path, request):
    spatial_offline, offline_warp = offline_alignment(simultaneous, tmp_path / "offline")
    d = Daemon(tmp_path, simultaneous / "camera.yml")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    replay(simultaneous / "session.mcap", d.input, "--speed", "20")
    d.settle()
    d.stop()
    spatial_online, _, t_online = errors(d.by_frame, simultaneous / "truth.csv")
    within = np.abs(t_online - offline_warp[np.array(sorted(d.by_frame))]) <= 2 / 30
    print(f"online {spatial_online:.2f} px vs offline {spatial_offline:.2f} px; warp within 2 frames: {within.mean():.3f}")
    # The daemon's results do not depend on how fast its worker threads are (the aligner's steps
    # follow a schedule in data time), so these bounds hold under load too. The issue asks for
    # 1.2 x and 95%: 0.99 x and 99.1% here (4.07 vs 4.11 px; the warp is locked to its line
    # from the first alignment on; without the lock 1.07 x and 97.1%).
    assert spatial_online <= 1.2 * spatial_offline
    assert within.mean() >= 0.98
    assert "warp locked to a line" in d.statuses[-1].message


def test_faults_are_survived_and_reported(simultaneous, tmp_path, request):
    d = Daemon(tmp_path, simultaneous / "camera.yml")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    report = replay(simultaneous / "session.mcap", d.input, "--speed", "10", "--seed", "3",
                    "--fault", "drop=0.01", "--fault", "malformed=0.01", "--fault", "truncate=0.005",
                    "--fault", "duplicate=0.01", "--fault", "reorder=0.01", "--fault", "restart=40",
                    "--fault", "clockjump=60:2.5", "--fault", "stall=/keypoints:70:1.5")
    d.settle()
    assert d.proc.poll() is None, "the daemon is still running"
    f = report["faults"]
    assert f["dropped"] > 0 and f["malformed"] > 0 and f["restarts"] == 1 and f["stalled"] > 0
    streams = {s["name"]: s for s in d.statuses[-1].streams}
    rejected = streams["mocap"]["rejected"] + streams["keypoints"]["rejected"]
    # Every malformed buffer is rejected, and most truncated ones (a cut may leave a valid buffer);
    # the one or two more seen in some runs come around the publisher restart.
    assert f["malformed"] <= rejected <= f["malformed"] + f["truncated"] + 2
    assert streams["mocap"]["dropped"] + streams["keypoints"]["dropped"] > 0
    assert streams["mocap"]["duplicated"] + streams["keypoints"]["duplicated"] > 0
    assert streams["mocap"]["reordered"] + streams["keypoints"]["reordered"] > 0
    messages = " ".join(s.message for s in d.statuses)
    assert "publisher restarted" in messages and "clock jumped" in messages and "keypoints stalled" in messages
    # Alignment went on: most frames still have a committed result, and it is still good.
    assert len(d.by_frame) > 0.9 * report["sent"]["/keypoints"]
    spatial, temporal_ms, _ = errors(d.by_frame, simultaneous / "truth.csv")
    print(f"with faults: {len(d.by_frame)} results, spatial mean {spatial:.2f} px (median {errors.median_px:.2f}), "
          f"temporal median {temporal_ms:.1f} ms")
    # What a restart loses depends on timing, and a lost stretch may follow until the warp is
    # acquired again: the typical frame must stay right.
    assert errors.median_px < 12 and temporal_ms < 100
    code, err = d.stop()
    assert code == 0, err


def offline_alignment(session, out):
    """`mvalign align` on a session: its spatial mean error [px] against the truth, and its warp
    (mocap time [s] per video frame)."""
    cli = program("mvalign", "daemon/app/mvalign")
    subprocess.run([cli, "align", "--mocap", str(session / "mocap.c3d"), "--keypoints", str(session / "keypoints.csv"),
                    "--camera", str(session / "camera.yml"), "--out", str(out)], check=True, capture_output=True, timeout=300)
    offline = np.genfromtxt(out / "alignment.csv", delimiter=",", skip_header=1)
    truth = np.genfromtxt(session / "truth.csv", delimiter=",", skip_header=1)
    spatial = float(np.nanmean(np.linalg.norm(offline[:, 2:].reshape(-1, 14, 2) - truth[:, 2:].reshape(-1, 14, 2), axis=2)))
    return spatial, offline[:, 1]


# Recorded apart: the mocap is a file given to the daemon as the reference performance (another
# take of the same performer, or another performer), and only the video's keypoints stream in.
# Held: the spatial ratio to `mvalign align` on the same session, the temporal median [ms] and
# the share of frames within 2 video frames of the offline warp. The issue asks 1.2 x and 95%:
# intra 1.01 x, 97.9%; inter 1.04 x, 95.9% (sessions 19-20: 1.04 x, 98.0%; 1.03 x, 95.4%) (the rest in the last 15 s, half of it in the last
# 2 s, where the other performer stands still and any moment of the standing pose fits); inter
# waits for a first alignment that fits, about 60 s of a smaller, faster performer. Also held:
# the share within 2 video frames of the true warp. Session 21 (the first alignment's rival at
# another place run within 2.5 x of the best screen, was 1.6): intra 10.24 -> 9.85 px, within 2
# frames of the truth 97.9 -> 98.4%, but of the offline warp 98.0 -> 96.1% (offline is 95.4%
# within 2 frames of the truth; inter live 88.0%, offline 86.8%): closer to the truth, further
# from offline.
@pytest.mark.parametrize("pairing, spatial_ratio, temporal_ms, within_share, truth_share",
                         [("intra", 1.2, 40, 0.95, 0.97), ("inter", 1.2, 60, 0.95, 0.85)])
def test_recorded_apart_against_a_reference_file(pairing, spatial_ratio, temporal_ms, within_share, truth_share, tmp_path, request):
    session = synth(tmp_path / pairing, "--duration", "90", "--pairing", pairing)
    d = Daemon(tmp_path, session / "camera.yml", f"alignment.reference={session / 'mocap.c3d'}")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    sim = program("mvalign-sim", "sim/mvalign-sim")
    out = subprocess.run([sim, "replay", str(session / "session.mcap"), "--endpoint", d.input, "--topics", "/keypoints",
                          "--speed", "20"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    frames = json.loads(out.stdout)["sent"]["/keypoints"]
    for _ in range(60):  # the acquisition may wait for the end of the stream
        d.pump(1.0)
        if len(d.by_frame) == frames:
            break
    assert len(d.by_frame) == frames, d.missing_results(frames)
    d.stop()
    spatial, median_ms, t_live = errors(d.by_frame, session / "truth.csv")
    offline, offline_warp = offline_alignment(session, tmp_path / "offline")
    indices = np.array(sorted(d.by_frame))
    truth_t = np.genfromtxt(session / "truth.csv", delimiter=",", skip_header=1)[indices, 1]
    within = np.mean(np.abs(t_live - offline_warp[indices]) <= 2 / 30)
    within_truth, offline_truth = np.mean(np.abs(t_live - truth_t) <= 2 / 30), np.mean(np.abs(offline_warp[indices] - truth_t) <= 2 / 30)
    print(f"live {pairing}: spatial mean {spatial:.2f} px (offline {offline:.2f}, {spatial / offline:.2f} x), "
          f"temporal median {median_ms:.1f} ms, warp within 2 frames of the offline one {within:.3f}, of the true one {within_truth:.3f} "
          f"(offline {offline_truth:.3f})")
    assert spatial <= spatial_ratio * offline
    assert median_ms <= temporal_ms
    assert within >= within_share
    assert within_truth >= truth_share


def test_config_errors_name_the_key(tmp_path):
    daemon = program("mvalignd", "daemon/app/mvalignd")
    bad = tmp_path / "bad.toml"
    bad.write_text('[alignment]\nlag_frames = "soon"\n')
    out = subprocess.run([daemon, "--config", str(bad), "--check-config"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "alignment.lag_frames must be an integer" in out.stderr
    bad.write_text("[alignment]\nlag_frame = 3\n")
    out = subprocess.run([daemon, "--config", str(bad), "--check-config"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "unknown key 'alignment.lag_frame'" in out.stderr
    out = subprocess.run([daemon, "--check-config"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 2 and "camera.calibration" in out.stderr
    out = subprocess.run([daemon, "--print-config", "--set", "camera.width_px=1280", "--set", "camera.height_px=720"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0 and "lag_frames = 60" in out.stdout and "width_px = 1280" in out.stdout
    # With no arguments at all it prints valid TOML (each table once), which reads back as a configuration.
    out = subprocess.run([daemon, "--print-config"], capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr
    printed = tomllib.loads(out.stdout)
    assert printed["alignment"]["lag_frames"] == 60 and printed["offline"]["mcmc"]["clamp_px"] == 100
    good = tmp_path / "printed.toml"
    good.write_text(out.stdout)
    out = subprocess.run([daemon, "--config", str(good), "--set", "camera.width_px=1280", "--set", "camera.height_px=720", "--check-config"],
                         capture_output=True, text=True, timeout=30)
    assert out.returncode == 0, out.stderr


def longest_wrong_s(t, truth_t, rate_hz, tolerance_s=0.5):
    """The longest run of consecutive results more than `tolerance_s` from the true warp [s]."""
    longest = run = 0
    for wrong in np.abs(t - truth_t) > tolerance_s:
        run = run + 1 if wrong else 0
        longest = max(longest, run)
    return longest / rate_hz


# Sessions made to fool the live aligner, the mocap a reference file, each against `mvalign align`
# on the same session: the routine done twice (recorded together: 20 s of video fit either
# repetition; another take: a reacquisition could jump to the other repetition), and another take
# whose tempo swings by up to +-50% (the windows lose the tempo where it turns fast; the loss is
# seen and the video aligned afresh 6 s later). Held: the spatial ratio to offline, the temporal
# median within a video frame of offline's, and no stretch tracked at a wrong place for more
# than 10 s. Measured (session 15): 1.09 x / 5 ms against 0.1 ms / 0 s; 1.22 x / 15 ms against
# 15 ms / 4.4 s; 1.29 x / 26 ms against 37 ms / 4.1 s (before: 2.29 x and 63 s, 1.94 x and 43 s,
# 2.0 x and 18 s); a form (cloud hands) done twice in the video: 1.05 x / 19 ms against 24 ms / 5.3 s.
# Session 16: a form done once more in the mocap (the offline method failed there, 36.4 px, until
# the CTW rounds' second CCA regularisation; live, the window steps' own): 1.17 x / 18 ms against
# 24 ms / 5.7 s (before: 17.3 px, held here to 1.3 x).
# Sessions 19-20 (a window's limb labels matched to the mocap, its open end tried on lines):
# 1.06 x / 0 s, 1.32 x / 6.8 s (1.22 x before: the lines), 0.94 x / 0 s (1.28 x / 4.0 s before),
# 0.96 x / 3.4 s, 1.14 x / 5.9 s.
# Session 21: seed 2 of the routine done twice together, 3.21 x and 79.5 s wrong until the first
# alignment's rival at another place ran within 2.5 x of the best screen (was 1.6): 0.99 x / 0.1 s.
@pytest.mark.parametrize("name, args, rate_hz, spatial_ratio", [
    ("repeated_together", ["--duration", "60", "--repeat", "2"], 30, 1.2),
    ("repeated_together_seed_2", ["--duration", "60", "--repeat", "2", "--seed", "2"], 30, 1.2),
    ("repeated_other_take", ["--duration", "60", "--repeat", "2", "--pairing", "intra"], 30, 1.35),
    ("tempo_swings", ["--duration", "120", "--pairing", "intra", "--tempo-variation", "0.5", "--fps", "25"], 25, 1.45),
    ("form_twice_in_the_video", ["--duration", "90", "--pairing", "intra", "--mistake", "repeat", "--mistake-by", "video"], 30, 1.2),
    ("form_once_more_in_the_mocap", ["--duration", "90", "--pairing", "intra", "--mistake", "repeat"], 30, 1.3),
])
def test_sessions_made_to_fool_it(name, args, rate_hz, spatial_ratio, tmp_path, request):
    fool_it(name, args, rate_hz, spatial_ratio, tmp_path, request)


def test_a_real_routine_done_twice(tmp_path, request):
    """Real mocap: the Bandai "normal" clips chained into a routine, done twice (the same clips
    again, so both repetitions fit exactly: the first alignment waits, then takes the earliest),
    recorded together, the mocap a reference file. Measured: 0.80 px against 0.81 offline, 0.8 ms,
    never at a wrong place."""
    bandai = DATA / "mocap/bvh/bandai"
    if not bandai.is_dir():
        pytest.skip(f"no Bandai clips at {bandai}")
    routine = ["bow", "walk", "guide", "walk-back", "bye", "walk-left", "byebye", "walk-right", "dash", "run"]
    clips = ",".join(str(bandai / f"dataset-1_{m}_normal_001.bvh") for m in routine * 2)
    fool_it("bandai_twice", ["--mocap", clips], 30, 1.2, tmp_path, request)


def fool_it(name, args, rate_hz, spatial_ratio, tmp_path, request):
    session = synth(tmp_path / name, *args)
    d = Daemon(tmp_path, session / "camera.yml", f"alignment.reference={session / 'mocap.c3d'}", f"camera.video_rate_hz={rate_hz}")
    request.addfinalizer(lambda: d.__exit__())
    d.pump(1.0)
    frames = replay(session / "session.mcap", d.input, "--speed", "20", topics="/keypoints")["sent"]["/keypoints"]
    for _ in range(int(240 * TIME_SCALE)):  # reacquisitions hold the windows while frames come 20 x fast
        d.pump(1.0)
        if len(d.by_frame) == frames:
            break
    assert len(d.by_frame) == frames, d.missing_results(frames)
    d.settle()
    message = " ".join(s.message for s in d.statuses if "video on mocap" in s.message)[-400:]
    d.stop()
    spatial, median_ms, t_live = errors(d.by_frame, session / "truth.csv")
    offline, offline_warp = offline_alignment(session, tmp_path / "offline")
    truth = np.genfromtxt(session / "truth.csv", delimiter=",", skip_header=1)
    indices = np.array(sorted(d.by_frame))
    offline_ms = np.median(np.abs(offline_warp[indices] - truth[indices, 1])) * 1e3
    wrong_s = longest_wrong_s(t_live, truth[indices, 1], rate_hz)
    print(f"live {name}: spatial mean {spatial:.2f} px (offline {offline:.2f}, {spatial / offline:.2f} x), temporal median "
          f"{median_ms:.1f} ms (offline {offline_ms:.1f}), longest at a wrong place {wrong_s:.1f} s; {message}")
    assert spatial <= spatial_ratio * offline
    assert median_ms <= offline_ms + 1e3 / rate_hz
    assert wrong_s <= 10
    assert "video on mocap" in message, "Status says what the latest acquisition chose"
