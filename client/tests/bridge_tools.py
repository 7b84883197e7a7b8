"""A mocap bridge as a process (mvalign-client bridge KIND ...), with a subscriber to what it publishes."""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time

import mvalign
from sim_tools import free_port

CLIENT = [sys.executable, "-m", "mvalign.cli"]


class Bridge:
    """mvalign-client bridge lsl (or KIND ARGS ...) as a process, with a subscriber to what it publishes."""

    def __init__(self, stream, *args, kind=None):
        self.endpoint = f"tcp://127.0.0.1:{free_port()}"
        source = kind or ["lsl", "--stream", stream]
        self.proc = subprocess.Popen([*CLIENT, "bridge", *source, "--publish", self.endpoint, *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.log = []
        self._reader = threading.Thread(target=lambda: self.log.extend(iter(self.proc.stderr.readline, "")), daemon=True)
        self._reader.start()
        self.sub = mvalign.Subscriber(self.endpoint)
        self.frames = []

    def wait_log(self, text, timeout=20.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if any(text in line for line in self.log):
                return
            assert self.proc.poll() is None or any(text in line for line in self.log), "".join(self.log)
            time.sleep(0.05)
        raise AssertionError(f"bridge never said '{text}': {''.join(self.log)}")

    def receive(self, until_count, timeout=20.0):
        end = time.monotonic() + timeout
        while len(self.frames) < until_count and time.monotonic() < end:
            m = self.sub.receive(0.2)
            if m is not None and isinstance(m.payload, mvalign.MocapFrame):
                self.frames.append((m.header, m.payload))
        return self.frames

    def wait_reopened(self, opens=2, timeout=20.0):
        """Until the bridge has opened its source `opens` times (it lost it and connected again)."""
        end = time.monotonic() + timeout
        while sum("points at" in l for l in self.log) < opens and time.monotonic() < end:
            time.sleep(0.05)

    def wait_exit(self, timeout=30):
        """(exit code, summary) of a bridge that stops by itself (its source gone for --lost-exit)."""
        code = self.proc.wait(timeout=timeout)
        out = self.proc.stdout.read()
        return code, json.loads(out.strip().splitlines()[-1])

    def finish(self, timeout=30):
        self.proc.send_signal(2)
        out, _ = self.proc.communicate(timeout=timeout)
        self.sub.close()
        return json.loads(out.strip().splitlines()[-1]) if out.strip() else None
