"""Exposure-to-result latency of the studio chain (`.venv/bin/python tests/bench/capture_chain_bench.py [--seconds S]`):
the simulator's rendered video played at real time through mvalign-capture (a file paced by the
pipeline clock stands in for a camera), mvalign-client detect (MediaPipe, live: it skips what it
cannot keep up with) and mvalignd (the mocap as the reference file). Each frame's capture time is
when mvalign-capture had it (CLOCK_MONOTONIC, as a camera's would be); a result's time is when
this process received it. Reported: from frame v's capture to its first result, and beyond the
lag (from the capture of frame v + lag, which makes v due, to v's first result)."""

import argparse
import json
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np
import zmq

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "client" / "tests"))
import mvalign  # noqa: E402
from sim_tools import free_ports  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=60)
    ap.add_argument("--build", default=str(ROOT / "build"))
    a = ap.parse_args()
    build = pathlib.Path(a.build)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="mvalign-chain-"))
    session = tmp / "session"
    subprocess.run([build / "sim/mvalign-sim", "synth", "--out", session, "--duration", str(a.seconds), "--video", "--no-openpose",
                    "--no-recording"], check=True, stdout=subprocess.DEVNULL)
    cap_port, det_port, res, sta, pre, ctl = free_ports(6)
    lag = 60
    daemon = subprocess.Popen([build / "daemon/app/mvalignd", "--set", f"camera.calibration={session / 'camera.yml'}",
                               "--set", f"alignment.reference={session / 'mocap.c3d'}", "--set", f'inputs.endpoints=["tcp://127.0.0.1:{det_port}"]',
                               "--set", f"outputs.results=tcp://127.0.0.1:{res}", "--set", f"outputs.status=tcp://127.0.0.1:{sta}",
                               "--set", f"outputs.preview=tcp://127.0.0.1:{pre}", "--set", f"outputs.control=tcp://127.0.0.1:{ctl}",
                               "--set", f"alignment.lag_frames={lag}", "--set", "recording.enabled=false"], stdout=subprocess.DEVNULL)
    detect = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "detect", "--subscribe", f"tcp://127.0.0.1:{cap_port}",
                               "--publish", f"tcp://127.0.0.1:{det_port}", "--idle-exit", "5"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    results = mvalign.Subscriber(f"tcp://127.0.0.1:{res}")
    frames = mvalign.Subscriber(f"tcp://127.0.0.1:{cap_port}")
    time.sleep(2)
    capture = subprocess.Popen([build / "daemon/app/mvalign-capture", "--source", f"gst:filesrc location={session / 'video.avi'} ! decodebin ! identity sync=true",
                                "--publish", f"tcp://127.0.0.1:{cap_port}", "--set", "capture.keep_all=false"], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    captured, first_result, committed = {}, {}, {}
    poller = zmq.Poller()
    poller.register(results.socket, zmq.POLLIN)
    poller.register(frames.socket, zmq.POLLIN)
    idle_since = time.monotonic()
    while time.monotonic() - idle_since < 8:
        for sock, _ in poller.poll(200):
            idle_since = time.monotonic()
            now = time.monotonic_ns()
            sub = results if sock is results.socket else frames
            m = sub.take(sock.recv_multipart())
            if m is None:
                continue
            p = m.payload
            if isinstance(p, mvalign.VideoFrame):
                captured[p.index] = p.arrival_t_ns
            elif isinstance(p, mvalign.AlignmentResult):
                first_result.setdefault(p.video_frame_index, now)
                if p.state == "committed":
                    committed.setdefault(p.video_frame_index, now)
    capture_report = json.loads(capture.communicate(timeout=60)[0].strip().splitlines()[-1])
    detect_counts = json.loads(detect.communicate(timeout=60)[0].strip().splitlines()[-1])
    daemon.terminate()
    daemon.wait(timeout=30)
    total = np.array([first_result[v] - captured[v] for v in first_result if v in captured]) * 1e-6
    beyond = np.array([first_result[v] - captured[v + lag] for v in first_result if v + lag in captured]) * 1e-6
    beyond_commit = np.array([committed[v] - captured[v + lag] for v in committed if v + lag in captured]) * 1e-6
    print(f"{a.seconds:.0f} s at real time: captured {capture_report['published']}, detected {detect_counts['published']} "
          f"(skipped {detect_counts['skipped']}), results for {len(first_result)} frames, committed {len(committed)}")
    print(f"capture to first result: p50 {np.percentile(total, 50):.0f} ms, p99 {np.percentile(total, 99):.0f} ms (lag {lag} frames = {lag / 30 * 1e3:.0f} ms)")
    print(f"beyond the lag, first result: p50 {np.percentile(beyond, 50):.1f} ms, p99 {np.percentile(beyond, 99):.1f} ms")
    if len(beyond_commit):
        print(f"beyond the lag, committed results: p50 {np.percentile(beyond_commit, 50):.1f} ms, p99 {np.percentile(beyond_commit, 99):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
