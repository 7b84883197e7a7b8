"""A daemon under test and the simulator around it: synthesise a session, run mvalignd on free
loopback ports with subscribers to its outputs, replay into it."""

import json
import os
import signal
import subprocess
import time

import zmq

import mvalign
from sim_tools import free_ports, program

# Sanitizer builds run several times slower (tests/sanitize/run.sh sets this): replays go slower
# and waits last longer by this factor, so that the daemon's results are those of a normal build.
TIME_SCALE = float(os.environ.get("MVALIGN_TEST_TIME_SCALE", "1"))


def synth(out, *args):
    sim = program("mvalign-sim", "sim/mvalign-sim")
    subprocess.run([sim, "synth", "--no-openpose", "--out", str(out), *args], check=True, timeout=300, stdout=subprocess.DEVNULL)
    return out


class Daemon:
    """mvalignd on free loopback ports, with subscribers to its results and status."""

    def __init__(self, tmp, calibration, *settings, ports=None, extra_inputs=(), preexec_fn=None):
        """`ports`: the input and output ports of an earlier Daemon (a restart); default free ones.
        `extra_inputs`: more endpoints to subscribe to; `preexec_fn`: run in the child (limits)."""
        names = ("input", "results", "status", "preview", "control")
        ports = dict(ports) if ports else dict(zip(names, free_ports(len(names))))
        self.ports = dict(ports)
        self.input = f"tcp://127.0.0.1:{ports.pop('input')}"
        self.endpoints = mvalign.Endpoints(**{k: f"tcp://127.0.0.1:{p}" for k, p in ports.items()})
        self.recording = tmp / "daemon.mcap"
        args = [program("mvalignd", "daemon/app/mvalignd"), "--set", f"camera.calibration={calibration}",
                "--set", "inputs.endpoints=[" + ", ".join(f'"{e}"' for e in (self.input, *extra_inputs)) + "]", "--set", f"recording.path={self.recording}",
                "--set", "inputs.stall_s=0.5"]
        for k, p in ports.items():
            args += ["--set", f"outputs.{k}=tcp://127.0.0.1:{p}"]
        for s in settings:
            args += ["--set", s]
        self.proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
        ctx = zmq.Context.instance()
        self.results = ctx.socket(zmq.SUB)
        self.results.setsockopt(zmq.RCVHWM, 0)
        self.results.connect(f"tcp://127.0.0.1:{ports['results']}")
        self.results.setsockopt(zmq.SUBSCRIBE, b"")
        self.status = ctx.socket(zmq.SUB)
        self.status.connect(f"tcp://127.0.0.1:{ports['status']}")
        self.status.setsockopt(zmq.SUBSCRIBE, b"")
        self.control = ctx.socket(zmq.DEALER)
        self.control.connect(f"tcp://127.0.0.1:{ports['control']}")
        self.by_frame = {}       # committed results
        self.acquiring = set()   # frames that had an "acquiring" result
        self.statuses = []

    def pump(self, seconds):
        """Collects results and status for `seconds`."""
        end = time.time() + seconds
        poller = zmq.Poller()
        poller.register(self.results, zmq.POLLIN)
        poller.register(self.status, zmq.POLLIN)
        while time.time() < end:
            events = dict(poller.poll(100))
            if self.results in events:
                while True:
                    try:
                        _, buf = self.results.recv_multipart(zmq.NOBLOCK)
                    except zmq.Again:
                        break
                    r = mvalign.decode(buf).payload
                    if r.state == "acquiring":  # before the first alignment, once per frame, ahead of its committed one
                        assert r.video_frame_index not in self.by_frame and r.video_frame_index not in self.acquiring
                        self.acquiring.add(r.video_frame_index)
                        continue
                    assert r.video_frame_index not in self.by_frame, "committed results are sent once"
                    self.by_frame[r.video_frame_index] = r
            if self.status in events:
                _, buf = self.status.recv_multipart()
                self.statuses.append(mvalign.decode(buf).payload)

    def missing_results(self, frames):
        """Why fewer than `frames` committed results came: for an assertion's message."""
        missing = sorted(set(range(frames)) - set(self.by_frame))
        alive = "running" if self.proc.poll() is None else f"exited with {self.proc.returncode}"
        status = self.statuses[-1].message if self.statuses else "no status"
        return (f"{len(self.by_frame)} committed results of {frames} frames (missing {missing[:3]} .. {missing[-3:]}); "
                f"mvalignd {alive}; its last status: {status}")

    def settle(self, timeout=30.0):
        """Pumps until the daemon has digested its input: no new results over half a second and its
        two newest statuses count the same input. (A loaded machine digests a 20 x replay seconds
        after it ends, and statuses published meanwhile arrive late.)"""
        timeout *= TIME_SCALE
        end = time.time() + timeout
        counts = lambda s: [(x["name"], x["received"], x["rejected"]) for x in s.streams]
        while time.time() < end:
            results, statuses = len(self.by_frame), len(self.statuses)
            self.pump(0.5)
            if (len(self.by_frame) == results and len(self.statuses) >= statuses + 1 and len(self.statuses) >= 2
                    and counts(self.statuses[-1]) == counts(self.statuses[-2])):
                return
        raise AssertionError(f"the daemon did not settle within {timeout} s")

    def ask(self, command, argument=""):
        self.control.send(mvalign.encode_control_request(1, time.time_ns(), "test", 7, command, argument))
        assert self.control.poll(5000), "the daemon answers its control channel"
        return mvalign.decode(self.control.recv()).payload

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate(timeout=30)

    def stop(self):
        self.proc.send_signal(signal.SIGTERM)
        _, err = self.proc.communicate(timeout=30 * TIME_SCALE)
        for s in (self.results, self.status, self.control):
            s.close(linger=0)
        return self.proc.returncode, err


def replay(source, endpoint, *args, topics="/mocap,/keypoints"):
    sim = program("mvalign-sim", "sim/mvalign-sim")
    args = list(args)
    if "--speed" in args and TIME_SCALE != 1:
        at = args.index("--speed") + 1
        args[at] = str(float(args[at]) / TIME_SCALE)
    out = subprocess.run([sim, "replay", str(source), "--endpoint", endpoint, "--topics", topics, *args],
                         capture_output=True, text=True, timeout=300 * TIME_SCALE)
    assert out.returncode == 0, out.stderr
    return json.loads(out.stdout)
