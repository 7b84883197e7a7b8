"""The NatNet bridge's cost per stream (`.venv/bin/python tests/bench/natnet_bridge_bench.py`): the
NatNet test server (client/tests/natnet_test_server.py) in this process streams a skeleton of 19
bones (local coordinates, composed by the bridge) and its marker set at 100 Hz, unicast, to
`mvalign-client bridge natnet` in its own process; we read the bridge's CPU from /proc over the
steady part and its latency from its summary (mid-exposure to publish, which includes the
server's own 4 ms from mid-exposure to transmit: the bridge adds the rest). The peer, in the same
run: a bare `natnet` client that connects the same way and only counts the frames it parses (the
floor any Python NatNet consumer pays)."""

from __future__ import annotations

import argparse
import json
import pathlib
import subprocess
import sys
import threading
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[2] / "client" / "tests"))
from natnet_test_server import TRANSMIT_AFTER_S, NatNetTestServer  # noqa: E402
from bridge_process import cpu_s, interrupt, summary_figures  # noqa: E402
from mvalign.joints import JOINT_NAMES  # noqa: E402

PEER = """
import sys, time
from natnet import NatNetClient
frames = []
c = NatNetClient(server_ip_address="127.0.0.1", local_ip_address="127.0.0.1", command_port=int(sys.argv[1]), use_multicast=False)
c.on_data_frame_received_event.handlers.append(frames.append)
c.connect(timeout=5)
c.request_modeldef()
c.run_async()
print("open", flush=True)
try:
    while True:
        time.sleep(0.1)
        del frames[:]
except KeyboardInterrupt:
    c.shutdown()
"""



def recording(frames: int) -> dict:
    t = np.arange(frames)[:, None] / 100.0
    return {j: np.array([0.1 * i, 0.05 * i, 1.0 + 0.02 * i]) + 0.05 * np.sin(t + i) for i, j in enumerate(JOINT_NAMES)}


def measure(cmd: list, ready_on_stderr: bool, rate: float, seconds: float) -> dict:
    server = NatNetTestServer(recording(6000), rate_hz=rate, version="4.1", bones="local")
    proc = subprocess.Popen([*cmd[:-1], cmd[-1].format(port=server.port)] if "{port}" in cmd[-1] else cmd + [str(server.port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = []
    stream = proc.stderr if ready_on_stderr else proc.stdout
    threading.Thread(target=lambda: log.extend(iter(stream.readline, "")), daemon=True).start()
    end = time.monotonic() + 30
    while not any(("points at" if ready_on_stderr else "open") in l for l in log) and time.monotonic() < end:
        time.sleep(0.05)
    time.sleep(2.0)  # warm-up
    c0, w0 = cpu_s(proc.pid), time.monotonic()
    time.sleep(seconds)
    c1, w1 = cpu_s(proc.pid), time.monotonic()
    stdout = interrupt(proc)
    server.close()
    result = {"cpu_percent_of_a_core": round(100 * (c1 - c0) / (w1 - w0), 2), **summary_figures(stdout)}
    for p in ("p50", "p99"):  # the server's own mid-exposure to transmit taken off
        if f"latency_ms_{p}" in result:
            result[f"added_by_bridge_ms_{p}"] = round(result[f"latency_ms_{p}"] - TRANSMIT_AFTER_S * 1e3, 3)
    return result


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--rate", type=float, default=100)
    a = ap.parse_args()
    ours = measure([sys.executable, "-m", "mvalign.cli", "bridge", "natnet", "--publish", "tcp://127.0.0.1:5798", "--host", "127.0.0.1:{port}"],
                   True, a.rate, a.seconds)
    peer = measure([sys.executable, "-c", PEER], False, a.rate, a.seconds)
    ratio = ours["cpu_percent_of_a_core"] / peer["cpu_percent_of_a_core"] if peer["cpu_percent_of_a_core"] > 0 else float("nan")
    print(json.dumps({"rate_hz": a.rate, "bones": 19, "markers": 2, "bridge": ours, "bare_natnet_client": peer,
                      "cpu_ratio": round(ratio, 2)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
