"""Talking to a running mvalignd: the control channel, and subscribers to its results, status and
preview frames that yield typed messages, count gaps from sequence numbers, notice a restarted
daemon, and reconnect by themselves (ZeroMQ does; a restart is told apart by its sequence numbers).
Optional CURVE encryption when the daemon has a key pair (security.curve_key_file); a client on
the daemon's allow-list (security.client_keys) brings its own pair from a key file."""

from __future__ import annotations

import itertools
import os
import pathlib
import time
from dataclasses import dataclass
from typing import Iterator, Optional

import zmq

from mvalign.errors import MvalignError
from mvalign.encoders import encode_control_request
from mvalign.messages import ControlReply, DecodeError, Message, decode


@dataclass
class Endpoints:
    """Where a daemon listens (its [outputs] configuration)."""
    control: str = "tcp://127.0.0.1:5700"
    results: str = "tcp://127.0.0.1:5701"
    status: str = "tcp://127.0.0.1:5702"
    preview: str = "tcp://127.0.0.1:5703"

    @classmethod
    def on_host(cls, host: str = "127.0.0.1", first_port: int = 5700) -> "Endpoints":
        return cls(*(f"tcp://{host}:{first_port + i}" for i in range(4)))


@dataclass
class CurveKeys:
    """Z85 keys: the daemon's public key, and this client's pair (zmq.curve_keypair())."""
    server_public: str
    public: str = ""
    secret: str = ""

    def __post_init__(self):
        if not self.public or not self.secret:
            pub, sec = zmq.curve_keypair()
            self.public, self.secret = pub.decode(), sec.decode()

    @classmethod
    def from_file(cls, server_public: str, path) -> "CurveKeys":
        """This client's pair from a key file (mvalign-client keygen), which others must not read."""
        public, secret = read_key_file(path)
        return cls(server_public, public, secret)

    def apply(self, socket: zmq.Socket) -> None:
        socket.curve_serverkey = self.server_public.encode()
        socket.curve_publickey = self.public.encode()
        socket.curve_secretkey = self.secret.encode()


class KeyFileError(MvalignError, ValueError):
    """A CURVE key file that is missing, malformed or readable by others."""


def _key_line(line: str, name: str) -> Optional[str]:
    key, eq, value = line.partition("=")
    if not eq or key.strip() != name:
        return None
    return value.strip().strip('"')


def read_key_file(path) -> tuple:
    """(public, secret) Z85 keys of a key file (`public-key = "..."`, `secret-key = "..."`, as
    mvalignd --curve-keypair FILE writes it); refused when its group or others may read it."""
    path = pathlib.Path(path)
    try:
        mode = path.stat().st_mode
        text = path.read_text()
    except OSError as e:
        raise KeyFileError(f"{path}: {e.strerror}") from e
    if mode & 0o077:
        raise KeyFileError(f"{path}: a secret key file that its group or others can read or write (mode {mode & 0o7777:04o}): chmod 600 {path}")
    found = {}
    for n, line in enumerate(text.splitlines(), 1):
        for name in ("public-key", "secret-key"):
            value = _key_line(line, name)
            if value is None:
                continue
            if len(value) != 40:
                raise KeyFileError(f"{path}:{n}: {name} is not 40 Z85 characters")
            found[name] = value
    if "secret-key" not in found or "public-key" not in found:
        raise KeyFileError(f"{path}: needs both public-key = \"...\" and secret-key = \"...\" lines")
    return found["public-key"], found["secret-key"]


def write_key_file(path) -> str:
    """A new pair into `path` (mode 0600, never over an existing file); returns the public key."""
    public, secret = (k.decode() for k in zmq.curve_keypair())
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    with os.fdopen(fd, "w") as f:
        f.write(f"# CURVE key pair (mvalign): keep this file private\npublic-key = \"{public}\"\nsecret-key = \"{secret}\"\n")
    return public


class DaemonError(MvalignError, RuntimeError):
    """The daemon did not answer, or refused a command."""


def reply_to(buf: bytes, request_id: int, command: str, check: bool) -> Optional[ControlReply]:
    """The reply to our request in `buf`, or None (another request's, or not a reply)."""
    try:
        reply = decode(buf).payload
    except DecodeError:
        return None
    if not isinstance(reply, ControlReply) or reply.request_id != request_id:
        return None
    if check and not reply.ok:
        raise DaemonError(f"{command}: {reply.message}")
    return reply


def no_reply(command: str, endpoint: str, timeout_s: float) -> DaemonError:
    return DaemonError(f"no reply to {command!r} from {endpoint} within {timeout_s:g} s (is mvalignd running?)")


class ControlClient:
    """Requests over the daemon's control channel (a ROUTER): state, start/stop, reset, load a
    reference, recording start/stop. A request that times out closes the socket and opens a new
    one, so a late reply never answers the next request (the 'lazy pirate' pattern)."""

    def __init__(self, endpoint: str = Endpoints.control, timeout_s: float = 5.0, curve: Optional[CurveKeys] = None,
                 context: Optional[zmq.Context] = None, source: str = "mvalign-client"):
        self.endpoint, self.timeout_s, self.curve, self.source = endpoint, timeout_s, curve, source
        self._ctx = context or zmq.Context.instance()
        self._seq = itertools.count()
        self._ids = itertools.count(1)
        self._socket = None

    def _connect(self) -> zmq.Socket:
        if self._socket is None:
            s = self._ctx.socket(zmq.DEALER)
            s.linger = 0
            if self.curve:
                self.curve.apply(s)
            s.connect(self.endpoint)
            self._socket = s
        return self._socket

    def request(self, command: str, argument: str = "", check: bool = True) -> ControlReply:
        s = self._connect()
        request_id = next(self._ids)
        s.send(encode_control_request(next(self._seq), time.time_ns(), self.source, request_id, command, argument))
        deadline = time.monotonic() + self.timeout_s
        while (left := deadline - time.monotonic()) > 0:
            if not s.poll(int(left * 1000) + 1):
                break
            reply = reply_to(s.recv(), request_id, command, check)
            if reply is not None:
                return reply
        self.close()
        raise no_reply(command, self.endpoint, self.timeout_s)

    def state(self) -> ControlReply:
        return self.request("state_query")

    def start(self) -> ControlReply:
        return self.request("start")

    def stop(self) -> ControlReply:
        return self.request("stop")

    def reset(self) -> ControlReply:
        return self.request("reset")

    def load_reference(self, path) -> ControlReply:
        return self.request("load_reference", os.fspath(path))

    def recording_start(self, path="") -> ControlReply:
        return self.request("recording_start", os.fspath(path))

    def recording_stop(self) -> ControlReply:
        return self.request("recording_stop")

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


@dataclass
class StreamHealth:
    """What a subscriber saw of one sender's sequence numbers."""
    received: int = 0
    gaps: int = 0            # times a sequence number was skipped
    missed: int = 0          # messages skipped in all
    restarts: int = 0        # the sender started again (its sequence went back to near zero)
    undecodable: int = 0
    last_seq: Optional[int] = None
    last_arrival_s: float = 0.0   # time.monotonic() of the last message

    def on(self, seq: int) -> str:
        """'ok', 'gap', 'restart' or 'old' (a late or repeated message)."""
        self.received += 1
        self.last_arrival_s = time.monotonic()
        last, self.last_seq = self.last_seq, seq
        if last is None or seq == last + 1:
            return "ok"
        if seq > last + 1:
            self.gaps += 1
            self.missed += seq - last - 1
            return "gap"
        # Back to the start: a new daemon (its numbers start at 0; a late joiner may miss the first few).
        if seq == 0 or seq < 16 <= last or last - seq > 1000:
            self.restarts += 1
            return "restart"
        self.last_seq = last
        return "old"


MAX_MESSAGE_BYTES = 64 << 20  # as mvalignd's inputs.max_message_bytes: a raw 4K frame fits


def subscribe(socket: zmq.Socket, endpoint: str, topic: str, curve: Optional[CurveKeys], latest_only: bool) -> zmq.Socket:
    """A SUB socket set up as every subscriber here wants it, connected and subscribed; a message
    over MAX_MESSAGE_BYTES makes ZeroMQ drop the connection (it reconnects)."""
    socket.linger = 0
    socket.maxmsgsize = MAX_MESSAGE_BYTES
    socket.rcvhwm = 2 if latest_only else 0  # results: keep all; preview: a slow reader skips
    socket.reconnect_ivl = 100               # [ms] a restarted daemon is found again quickly
    socket.reconnect_ivl_max = 2000
    if curve:
        curve.apply(socket)
    socket.connect(endpoint)
    socket.subscribe(topic.encode())
    return socket


def book(health: dict, parts: list) -> Optional[Message]:
    """The Envelope of [topic, Envelope] (or a bare one), its sequence number booked in `health`
    by sender; None (counted as undecodable) for anything else."""
    try:
        message = decode(parts[-1])
    except DecodeError:
        health.setdefault("?", StreamHealth()).undecodable += 1
        return None
    health.setdefault(message.header.source, StreamHealth()).on(message.header.seq)
    return message


class Subscriber:
    """Messages of one daemon output (results, status or preview) as they arrive:

        with Subscriber(Endpoints().results) as sub:
            for message in sub:
                print(message.payload.video_frame_index, message.payload.mocap_time_s)

    Iteration ends after `idle_timeout_s` without a message if given (None: never). `health`
    counts gaps and restarts from the sequence numbers, per sender."""

    def __init__(self, endpoint: str, topic: str = "", idle_timeout_s: Optional[float] = None, curve: Optional[CurveKeys] = None,
                 latest_only: bool = False, context: Optional[zmq.Context] = None):
        self.endpoint = endpoint
        self.idle_timeout_s = idle_timeout_s
        self.health: dict = {}
        self._socket = subscribe((context or zmq.Context.instance()).socket(zmq.SUB), endpoint, topic, curve, latest_only)

    @property
    def socket(self) -> zmq.Socket:
        return self._socket

    def receive(self, timeout_s: Optional[float] = None) -> Optional[Message]:
        """The next message, or None after `timeout_s` (None: wait)."""
        while True:
            if timeout_s is not None and not self._socket.poll(int(timeout_s * 1000)):
                return None
            message = self.take(self._socket.recv_multipart())
            if message is not None:
                return message

    def take(self, parts: list) -> Optional[Message]:
        """Decodes [topic, Envelope] (or a bare Envelope) and books its sequence number."""
        return book(self.health, parts)

    def __iter__(self) -> Iterator[Message]:
        while True:
            m = self.receive(self.idle_timeout_s)
            if m is None:
                return
            yield m

    def close(self) -> None:
        self._socket.close(linger=0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

