"""The sending end of a stream, for Python processes that feed mvalignd (the detector sidecar,
mocap bridges, tests): [topic, Envelope] messages on a bound PUB socket, numbered per payload
kind so that the daemon sees gaps, the topic taken from the payload. The same contract as the
C++ transport::Publisher (daemon/io/transport/publisher.hpp).

A PUB drops at its high-water mark without telling (live sources must not wait for a slow
receiver); `keep_all=True` makes it an XPUB that refuses instead, and publish() waits for room
(files: nothing may be lost)."""

from __future__ import annotations

import time
from typing import Optional

import zmq

from mvalign.encoders import Encodable, encode, topic_of


class Publisher:
    def __init__(self, endpoint: str, source: str, *, bind: bool = True, keep_all: bool = False, send_hwm: int = 1000,
                 clock: str = "host_monotonic", context: Optional[zmq.Context] = None):
        self.endpoint, self.source, self.clock, self.keep_all = endpoint, source, clock, keep_all
        self._socket = (context or zmq.Context.instance()).socket(zmq.XPUB if keep_all else zmq.PUB)
        if keep_all:
            self._socket.setsockopt(zmq.XPUB_NODROP, 1)
        self._socket.setsockopt(zmq.SNDHWM, send_hwm)
        self._socket.setsockopt(zmq.LINGER, 2000)
        (self._socket.bind if bind else self._socket.connect)(endpoint)
        self._seq: dict = {}
        self.sent = 0
        self.dropped = 0

    def wait_for_subscriber(self, timeout_s: float) -> bool:
        """XPUB (keep_all) only: waits for a first subscription (ZeroMQ drops what nobody subscribed to)."""
        if not self.keep_all:
            return True
        poller = zmq.Poller()
        poller.register(self._socket, zmq.POLLIN)
        until = time.monotonic() + timeout_s
        while time.monotonic() < until:
            if poller.poll(50):
                msg = self._socket.recv()
                if msg[:1] == b"\x01":
                    return True
        return False

    def publish(self, payload: Encodable, t_ns: Optional[int] = None, wait_s: float = 10.0) -> bool:
        """Sends one payload as an Envelope from this publisher's source; False when it was dropped."""
        kind = type(payload)
        seq = self._seq.get(kind, 0)
        self._seq[kind] = seq + 1
        stamp = time.monotonic_ns() if t_ns is None else t_ns
        parts = [topic_of(payload).encode(), encode(payload, seq, stamp, self.source, self.clock)]
        until = time.monotonic() + (wait_s if self.keep_all else 0)
        while True:
            try:
                self._socket.send_multipart(parts, flags=zmq.NOBLOCK)
                self.sent += 1
                return True
            except zmq.Again:
                if time.monotonic() >= until:
                    self.dropped += 1
                    return False
                self._drain_subscriptions()
                time.sleep(0.005)

    def _drain_subscriptions(self) -> None:
        try:
            while True:
                self._socket.recv(zmq.NOBLOCK)
        except zmq.Again:
            pass

    def close(self) -> None:
        self._socket.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
