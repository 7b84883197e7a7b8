"""Benchmark of mvalignd with the simulator (figures go to the README's performance table).

    .venv/bin/python tests/bench/daemon_bench.py [--minutes M] [--fps F] [--speed S] [--routine-minutes R]

Synthesises a session (default 5 minutes, 60 fps video, 100 Hz mocap; a longer one is the
routine of about R minutes, default 5, repeated with walks back to the start between, as a
long class would be; --routine-minutes 0: one routine stretched to M minutes), starts mvalignd, replays
mocap and keypoints into it at S x real time, and reports: per-frame processing p50/p99 and
ingest-to-publish p99 beyond the lag (from the daemon's own Status), whether every video frame
got its result (no loss), and the daemon's resident memory over the run (sampled from /proc).
"""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import threading
import time

import numpy as np
import zmq

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "client"))
sys.path.insert(0, str(ROOT / "client" / "tests"))
import mvalign  # noqa: E402
from sim_tools import free_ports  # noqa: E402

BUILD = ROOT / "build"
LAG_FRAMES = 60  # the daemon's alignment.lag_frames here (its default)


def rss_mb(pid):
    for line in open(f"/proc/{pid}/status"):
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=5)
    ap.add_argument("--fps", type=float, default=60)
    ap.add_argument("--speed", default="20")
    ap.add_argument("--routine-minutes", type=float, default=5, help="a longer session repeats the routine (0: stretch it)")
    ap.add_argument("--waits", type=int, default=0, help="list this many of the longest waits beyond the lag")
    ap.add_argument("--waits-after", type=int, default=0, help="... among frames after this one (past the acquisition)")
    ap.add_argument("--daemon", default=str(BUILD / "daemon/app/mvalignd"), help="the mvalignd to measure (another build's, to compare)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="a daemon setting (repeatable)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        t0 = time.time()
        repeat = max(1, round(args.minutes / args.routine_minutes)) if args.routine_minutes > 0 else 1
        subprocess.run([BUILD / "sim/mvalign-sim", "synth", "--duration", str(args.minutes * 60 / repeat), "--repeat", str(repeat),
                        "--fps", str(args.fps), "--no-openpose", "--out", tmp / "s"], check=True, stdout=subprocess.DEVNULL)
        synth_s = time.time() - t0
        inp, res, st, ctl, pre = free_ports(5)
        daemon = subprocess.Popen([args.daemon, "--set", f"camera.calibration={tmp / 's/camera.yml'}",
                                   "--set", f"camera.video_rate_hz={args.fps}", "--set", f"alignment.lag_frames={LAG_FRAMES}",
                                   "--set", f'inputs.endpoints=["tcp://127.0.0.1:{inp}"]', "--set", f"recording.path={tmp / 'd.mcap'}",
                                   "--set", f"outputs.results=tcp://127.0.0.1:{res}", "--set", f"outputs.status=tcp://127.0.0.1:{st}",
                                   "--set", f"outputs.control=tcp://127.0.0.1:{ctl}", "--set", f"outputs.preview=tcp://127.0.0.1:{pre}",
                                   *[a for kv in args.set for a in ("--set", kv)]],
                                  stderr=subprocess.DEVNULL)
        ctx = zmq.Context()
        results = ctx.socket(zmq.SUB)
        results.setsockopt(zmq.RCVHWM, 0)
        results.connect(f"tcp://127.0.0.1:{res}")
        results.setsockopt(zmq.SUBSCRIBE, b"")
        status = ctx.socket(zmq.SUB)
        status.connect(f"tcp://127.0.0.1:{st}")
        status.setsockopt(zmq.SUBSCRIBE, b"")
        memory, got, last, stamps, first = [], set(), [None], {}, {}
        done = threading.Event()

        def watch():
            while not done.is_set():
                memory.append(rss_mb(daemon.pid))
                time.sleep(0.5)

        def listen():
            poller = zmq.Poller()
            poller.register(results, zmq.POLLIN)
            poller.register(status, zmq.POLLIN)
            while not done.is_set():
                for sock, _ in poller.poll(100):
                    _, buf = sock.recv_multipart()
                    m = mvalign.decode(buf).payload
                    if sock is results:
                        # [received, published] of each frame's first result ("acquiring" until the first
                        # alignment) and of its committed one
                        first.setdefault(m.video_frame_index, (m.stage_times_ns[0], m.stage_times_ns[3], m.state))
                        if m.state == "committed":
                            got.add(m.video_frame_index)
                            stamps[m.video_frame_index] = (m.stage_times_ns[0], m.stage_times_ns[3])
                    else:
                        last[0] = m

        threads = [threading.Thread(target=watch), threading.Thread(target=listen)]
        for t in threads:
            t.start()
        time.sleep(1.0)
        t0 = time.time()
        out = subprocess.run([BUILD / "sim/mvalign-sim", "replay", tmp / "s/session.mcap", "--endpoint", f"tcp://127.0.0.1:{inp}",
                              "--speed", args.speed, "--topics", "/mocap,/keypoints"], capture_output=True, text=True, check=True)
        replay_s = time.time() - t0
        # Until every result is in, or none came for 20 s (a daemon running behind still delivers; at the
        # end of input it finishes inline what its workers held, a reacquisition included).
        frames = json.loads(out.stdout)["sent"]["/keypoints"]
        last_count, last_change = -1, time.time()
        while len(got) < frames and time.time() - last_change < 20.0:
            time.sleep(0.2)
            if len(got) != last_count:
                last_count, last_change = len(got), time.time()
        drained_s = last_change - t0 - replay_s  # when the last result seen came
        time.sleep(1.0)
        done.set()
        for t in threads:
            t.join()
        daemon.terminate()
        daemon.wait(timeout=30)
        report = json.loads(out.stdout)
        lat = {x["name"]: x for x in last[0].latencies}
        print(f"mvalignd, {args.minutes:g}-minute session ({repeat} x the routine), video {args.fps:g} fps + mocap 100 Hz, replayed at {args.speed} x "
              f"({report['log_span_s'] / replay_s:.1f} x real time achieved; synth {synth_s:.1f} s):")
        print(f"  per-frame processing p50 {lat['align']['p50_ms']:.3f} ms, p99 {lat['align']['p99_ms']:.3f} ms")
        print(f"  ingest-to-publish beyond the lag p50 {lat['ingest_to_publish']['p50_ms']:.3f} ms, p99 {lat['ingest_to_publish']['p99_ms']:.3f} ms"
              f" (a frame's first result); ingest-to-commit p50 {lat['ingest_to_commit']['p50_ms']:.3f} ms, p99 {lat['ingest_to_commit']['p99_ms']:.3f} ms")
        for stage in ("window_step", "camera_step", "acquisition"):
            if stage in lat:
                print(f"  {stage} solve on its worker p50 {lat[stage]['p50_ms']:.1f} ms, p99 {lat[stage]['p99_ms']:.1f} ms")
        print(f"  results {len(got)} of {frames} video frames ({'no loss' if len(got) == frames else 'LOSS'}), "
              f"not taken by the daemon {report['not_taken']}; the last came {drained_s:.1f} s after the replay ended")
        # Over the whole run, from the results' own stamps: publish of v minus receipt of v + lag [ms].
        def beyond_lag(table, frames_):
            return np.array([(table[v][1] - first[v + LAG_FRAMES][0]) * 1e-6 for v in frames_ if v + LAG_FRAMES in first])
        announced = [v for v in first if first[v][2] == "acquiring"]
        tracked = [v for v in stamps if first[v][2] == "committed"]
        w_first, w_tracked, w_announced = beyond_lag(first, list(first)), beyond_lag(stamps, tracked), beyond_lag(stamps, announced)
        print(f"  over every frame: first result beyond the lag p99 {np.percentile(w_first, 99):.2f} ms, max {w_first.max():.1f} ms; "
              f"committed, frames tracked ({len(tracked)}): p99 {np.percentile(w_tracked, 99):.2f} ms, max {w_tracked.max():.1f} ms; "
              f"committed after an 'acquiring' result ({len(announced)} frames): max {w_announced.max() if len(w_announced) else 0:.0f} ms")
        if args.waits:
            # From the results' own stamps: publish of v minus receipt of v + lag [ms], the worst ones.
            waits = sorted(((stamps[v][1] - stamps[v + LAG_FRAMES][0]) * 1e-6, v) for v in stamps if v + LAG_FRAMES in stamps and v > args.waits_after)
            print("  longest waits beyond the lag [ms, frame]:", [(round(w, 1), v) for w, v in waits[-args.waits:]])
        missing = sorted(set(range(frames)) - got)
        if missing:
            print(f"  missing frames: {len(missing)}, first {missing[:5]}, last {missing[-5:]}")
        print(f"  daemon says: {last[0].message}")
        print(f"  resident memory: start {memory[1]:.0f} MB, peak {max(memory):.0f} MB, end {memory[-1]:.0f} MB")


if __name__ == "__main__":
    main()
