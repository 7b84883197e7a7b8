"""What the bridge benchmarks share: a process's CPU time from /proc, stopping a bridge, and the
figures of its JSON summary (its last line of output)."""

from __future__ import annotations

import json
import os
import signal
import subprocess


def cpu_s(pid: int) -> float:
    """User + system CPU of a process so far [s]."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def summary_figures(stdout: str) -> dict:
    """published and latency p50/p99 from a bridge's summary ({} when it printed none)."""
    lines = [l for l in (stdout or "").splitlines() if l.startswith("{")]
    if not lines:
        return {}
    summary = json.loads(lines[-1])
    return {k: summary[k] for k in ("published", "latency_ms_p50", "latency_ms_p99") if k in summary}


def interrupt(proc: subprocess.Popen) -> str:
    """Ctrl-C to a bridge (it prints its summary and exits); its stdout."""
    proc.send_signal(signal.SIGINT)
    try:
        stdout, _ = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        stdout, _ = proc.communicate()
    return stdout
