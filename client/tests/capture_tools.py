"""mvalign-capture and Aravis' loopback GigE Vision fake camera, run as real processes."""

import json
import os
import pathlib
import shutil
import signal
import subprocess
import time

import pytest

import mvalign
from mvalign import topics
from sim_tools import free_port, program

FAKE_CAMERA = "Aravis-Fake-GV01"   # the name arv-fake-gv-camera-0.8 answers to (not Aravis-GV01)


def running(name: str) -> bool:
    """Whether a process with `name` in its command line runs (from /proc: no procps needed)."""
    for cmdline in pathlib.Path("/proc").glob("[0-9]*/cmdline"):
        if cmdline.parent.name == str(os.getpid()):
            continue
        try:
            if name.encode() in cmdline.read_bytes():
                return True
        except OSError:
            pass
    return False


class FakeGigECamera:
    """arv-fake-gv-camera-0.8 on 127.0.0.1: a GigE Vision camera over loopback. It keeps its
    registers across client connections, so every test starts its own."""

    def __init__(self):
        exe = shutil.which("arv-fake-gv-camera-0.8")
        if not exe:
            pytest.skip("arv-fake-gv-camera-0.8 not installed (Debian package aravis-tools)")
        self.exe = exe
        self.proc = None
        self.start()

    def start(self):
        if running("arv-fake-gv-camera"):
            pytest.fail("another arv-fake-gv-camera-0.8 is running: it would answer in this test's place")
        self.proc = subprocess.Popen([self.exe, "-i", "127.0.0.1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(1.0)   # it answers discovery once its GVCP socket is bound
        if self.proc.poll() is not None:
            pytest.skip("arv-fake-gv-camera-0.8 exited at start (is port 3956 on 127.0.0.1 taken?)")

    def kill(self):
        self.proc.kill()
        self.proc.wait(timeout=10)

    def close(self):
        if self.proc and self.proc.poll() is None:
            self.kill()


class Capture:
    """mvalign-capture publishing on a free loopback port, with a subscriber to everything it sends."""

    def __init__(self, source, *settings, prefix=(), record=None):
        self.endpoint = f"tcp://127.0.0.1:{free_port()}"
        args = [*prefix, program("mvalign-capture", "daemon/app/mvalign-capture"), "--source", source, "--publish", self.endpoint]
        if record:
            args += ["--record", str(record)]
        for s in settings:
            args += ["--set", s]
        self.sub = mvalign.Subscriber(self.endpoint)
        self.proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.frames, self.statuses = [], []

    def collect(self, seconds, until=None):
        """Frames and statuses for `seconds`, or until `until(self)` is true."""
        end = time.time() + seconds
        while time.time() < end:
            m = self.sub.receive(0.2)
            if m is None:
                if self.proc.poll() is not None:
                    break
                continue
            p = m.payload
            if isinstance(p, mvalign.VideoFrame):
                p.data = len(p.data)   # keep the size, not the pixels
                self.frames.append(p)
            elif isinstance(p, mvalign.Status):
                self.statuses.append(p)
            if until and until(self):
                return True
        return False

    def kill(self):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate(timeout=10)
        self.sub.close()

    def finish(self, timeout=30):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
        out, err = self.proc.communicate(timeout=timeout)
        self.collect(0.5)
        self.sub.close()
        assert self.proc.returncode == 0, err
        return json.loads(out.strip().splitlines()[-1]), err


def without_net_raw():
    """As root, aravissrc streams only without CAP_NET_RAW (its packet socket listens on the wrong
    interface for a loopback camera): the command prefix that drops it."""
    if os.geteuid() != 0:
        return ()
    setpriv = shutil.which("setpriv")
    if not setpriv:
        pytest.skip("setpriv (util-linux) is needed to drop CAP_NET_RAW for aravissrc as root")
    return (setpriv, "--inh-caps=-net_raw", "--bounding-set=-net_raw")
