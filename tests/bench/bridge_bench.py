"""The LSL bridge's cost per 100 Hz stream (`.venv/bin/python tests/bench/bridge_bench.py`): an
LSL outlet in this process sends a full-body stream in real time (14 joint centres and 39
Plug-in-Gait markers, 159 channels, mm) to `mvalign-client bridge lsl` in its own process; we
read the bridge's CPU from /proc over the steady part and its latency (the sample's timestamp
to its MocapFrame's publish) from its summary. The peer, in the same run: a bare pylsl inlet
that only pulls the samples the same way (the floor any Python LSL consumer pays)."""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pylsl

from bridge_process import cpu_s, interrupt, summary_figures

PIG = ("LFHD RFHD LBHD RBHD C7 T10 CLAV STRN RBAK LSHO LUPA LELB LFRM LWRA LWRB LFIN RSHO RUPA RELB RFRM RWRA RWRB RFIN "
       "LASI RASI LPSI RPSI LTHI LKNE LTIB LANK LHEE LTOE RTHI RKNE RTIB RANK RHEE RTOE").split()
JOINTS = ("RShoulder RElbow RWrist LShoulder LElbow LWrist RHip RKnee RAnkle LHip LKnee LAnkle HeadCenter Neck").split()

PEER = """
import sys, pylsl
inlet = pylsl.StreamInlet(pylsl.resolve_byprop("name", sys.argv[1], timeout=10)[0], max_buflen=30, recover=False)
inlet.open_stream(timeout=5)
print("open", flush=True)
n = 0
while True:
    try:
        s, t = inlet.pull_sample(timeout=0.1)
        if s is not None:
            more, _ = inlet.pull_chunk(timeout=0.0)
            n += 1 + len(more)
    except Exception:
        break
"""



def outlet(name: str, rate: float):
    info = pylsl.StreamInfo(name, "Mocap", 3 * (len(JOINTS) + len(PIG)), rate, "float32", name)
    chans = info.desc().append_child("channels")
    for p in JOINTS + PIG:
        for a in "XYZ":
            ch = chans.append_child("channel")
            ch.append_child_value("label", f"{p}_{a}")
            ch.append_child_value("unit", "millimeters")
    return pylsl.StreamOutlet(info)


def measure(cmd: list, ready: str, name: str, rate: float, seconds: float) -> dict:
    out = outlet(name, rate)
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = []
    threading.Thread(target=lambda: log.extend(iter((proc.stderr if ready != "open" else proc.stdout).readline, "")), daemon=True).start()
    end = time.monotonic() + 30
    while not any(ready in l for l in log) and time.monotonic() < end:
        time.sleep(0.05)
    rng = np.random.default_rng(0)
    row = rng.uniform(-1500, 1500, 3 * (len(JOINTS) + len(PIG)))
    t0 = pylsl.local_clock()
    n = int(seconds * rate)
    warm = int(2 * rate)
    c0 = w0 = None
    for i in range(n):
        t = t0 + i / rate
        wait = t - pylsl.local_clock()
        if wait > 0:
            time.sleep(wait)
        out.push_sample((row + i).tolist(), t)
        if i == warm:
            c0, w0 = cpu_s(proc.pid), time.monotonic()
    c1, w1 = cpu_s(proc.pid), time.monotonic()
    time.sleep(0.3)
    stdout = interrupt(proc)
    del out
    return {"cpu_percent_of_a_core": round(100 * (c1 - c0) / (w1 - w0), 2), **summary_figures(stdout)}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--seconds", type=float, default=30)
    ap.add_argument("--rate", type=float, default=100)
    a = ap.parse_args()
    name = f"bench_{os.getpid()}"
    ours = measure([sys.executable, "-m", "mvalign.cli", "bridge", "lsl", "--stream", name + "_a", "--publish", "tcp://127.0.0.1:5799"],
                   "points at", name + "_a", a.rate, a.seconds)
    peer = measure([sys.executable, "-c", PEER, name + "_b"], "open", name + "_b", a.rate, a.seconds)
    ratio = ours["cpu_percent_of_a_core"] / peer["cpu_percent_of_a_core"] if peer["cpu_percent_of_a_core"] > 0 else float("nan")
    print(json.dumps({"rate_hz": a.rate, "channels": 3 * (len(JOINTS) + len(PIG)), "bridge": ours, "bare_pylsl_inlet": peer,
                      "cpu_ratio": round(ratio, 2)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
