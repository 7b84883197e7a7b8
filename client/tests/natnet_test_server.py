"""A stand-in for OptiTrack Motive's NatNet server, written from the NatNet packet layout
(little endian; a packet is a uint16 message id, a uint16 payload size and the payload), unicast
on a command port: it answers a client's connect with its server info (name, versions, the
high-resolution clock's rate), a model-definition request with its data descriptions (the "all"
marker set, one skeleton's marker set, the skeleton's bones with parents and offsets) and streams
frames of data to every client that connected: marker sets, one skeleton, labelled markers
(occluded flags, residuals) and the frame suffix (SMPTE timecode, timestamp, mid-exposure, received
and transmit stamps). Protocol 3.1 or 4.1 (which adds each section's byte size). The real client
library (natnet on PyPI) parses it, so the bridge's mapping is tested against that parsing.
Not Motive: no rigid bodies, assets, force plates, devices or multicast, and only the commands
the client sends.

The skeleton is built from a recording's 14 joints: each bone's origin is the joint at its
proximal end (Motive's convention), the spine and clavicles between them, every bone turned by its
own smooth rotation; --bones local sends each bone relative to its parent (Motive's "local"
skeleton coordinates), global in world coordinates.

Test controls: lose(n) (Motive skips n frames), change_models() (the next frame says its tracked
models changed), restart(pause_s) (Motive restarts: it forgets its clients, is silent for
pause_s, and counts frames from 1 again), close()."""

from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np

CONNECT, SERVERINFO, REQUEST, RESPONSE, REQUEST_MODELDEF, MODELDEF, FRAMEOFDATA = 0, 1, 2, 3, 4, 5, 7
KEEPALIVE = 10
CLOCK_HZ = 10_000_000                 # the high-resolution clock's ticks a second
RECEIVED_AFTER_S, TRANSMIT_AFTER_S = 0.002, 0.004   # from mid-exposure, on that clock
SKELETON_ID = 1
# (bone, parent, where its origin is): a joint name, or (joint a, joint b, fraction from a to b)
BONES = (
    ("Hip", None, ("r_hip", "l_hip", 0.5)),
    ("Ab", "Hip", ("hips", "neck", 0.15)),
    ("Chest", "Ab", ("hips", "neck", 0.55)),
    ("Neck", "Chest", "neck"),
    ("Head", "Neck", "head"),
    ("LShoulder", "Chest", ("neck", "l_shoulder", 0.2)),
    ("LUArm", "LShoulder", "l_shoulder"),
    ("LFArm", "LUArm", "l_elbow"),
    ("LHand", "LFArm", "l_wrist"),
    ("RShoulder", "Chest", ("neck", "r_shoulder", 0.2)),
    ("RUArm", "RShoulder", "r_shoulder"),
    ("RFArm", "RUArm", "r_elbow"),
    ("RHand", "RFArm", "r_wrist"),
    ("LThigh", "Hip", "l_hip"),
    ("LShin", "LThigh", "l_knee"),
    ("LFoot", "LShin", "l_ankle"),
    ("RThigh", "Hip", "r_hip"),
    ("RShin", "RThigh", "r_knee"),
    ("RFoot", "RShin", "r_ankle"),
)
MARKERS = ("Row", "HeadTop")   # the skeleton's marker set: Row's x is the recording's row [mm]


def cstr(s: str) -> bytes:
    return s.encode() + b"\0"


def packet(message: int, payload: bytes) -> bytes:
    return struct.pack("<HH", message, len(payload)) + payload


def rotation(axis, angle: float) -> np.ndarray:
    a = np.asarray(axis, np.float64) / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


def quaternion(r: np.ndarray) -> tuple:
    """(x, y, z, w) of a rotation matrix."""
    w = np.sqrt(max(0.0, 1 + r[0, 0] + r[1, 1] + r[2, 2])) / 2
    x = np.copysign(np.sqrt(max(0.0, 1 + r[0, 0] - r[1, 1] - r[2, 2])) / 2, r[2, 1] - r[1, 2])
    y = np.copysign(np.sqrt(max(0.0, 1 - r[0, 0] + r[1, 1] - r[2, 2])) / 2, r[0, 2] - r[2, 0])
    z = np.copysign(np.sqrt(max(0.0, 1 - r[0, 0] - r[1, 1] + r[2, 2])) / 2, r[1, 0] - r[0, 1])
    return (x, y, z, w)


def bone_origins(joints: dict) -> np.ndarray:
    """(frames, bones, 3) from {joint: (frames, 3)}."""
    points = dict(joints, hips=(joints["r_hip"] + joints["l_hip"]) / 2)
    out = []
    for _, _, where in BONES:
        if isinstance(where, str):
            out.append(points[where])
        else:
            a, b, f = where
            out.append(points[a] + f * (points[b] - points[a]))
    return np.stack(out, axis=1)


class NatNetTestServer:
    def __init__(self, joints: dict, rate_hz: float = 120.0, version: str = "4.1", bones: str = "global"):
        """joints: {canonical joint: (frames, 3) [m]} of a recording."""
        self.version = tuple(int(v) for v in version.split("."))
        self.rate_hz, self.bones = rate_hz, bones
        self.origins = bone_origins(joints)
        self.rows = len(self.origins)
        self.parent = [next((j for j, b in enumerate(BONES) if b[0] == p), -1) for _, p, _ in BONES]
        self.offsets = self._local(0)[0]
        self.head = [b[0] for b in BONES].index("Head")
        self.frame_number = 1
        self.row = 0
        self.sent: list = []                   # (frame number, row) of every frame sent
        self.clients: set = set()
        self.connects = 0
        self.untracked_rows = range(30, 40)    # LFArm not tracked
        self.occluded_rows = range(50, 60)     # HeadTop occluded
        self._skip = 0
        self._models_changed = False
        self._silent_until = 0.0
        self._stop = False
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.port = self.sock.getsockname()[1]
        self._lock = threading.Lock()
        self._threads = [threading.Thread(target=f, daemon=True) for f in (self._answer, self._stream)]
        for t in self._threads:
            t.start()

    # -- what the recording looks like on the wire ---------------------------------------------
    def _rotations(self, row: int) -> list:
        t = row / self.rate_hz
        return [rotation((np.sin(b + 1), np.cos(b + 1), 0.5), 0.6 * np.sin(0.7 * t + b)) for b in range(len(BONES))]

    def _local(self, row: int) -> tuple:
        """(translations, rotations) of each bone relative to its parent."""
        r = self._rotations(row)
        o = self.origins[row]
        t, q = [], []
        for b, p in enumerate(self.parent):
            if p < 0:
                t.append(o[b])
                q.append(r[b])
            else:
                t.append(r[p].T @ (o[b] - o[p]))
                q.append(r[p].T @ r[b])
        return np.array(t), q

    def server_info(self) -> bytes:
        v = self.version + (0,) * (4 - len(self.version))
        return packet(SERVERINFO, cstr("mvalign NatNet test server").ljust(256, b"\0") + bytes((4, 1, 0, 0)) + bytes(v)
                      + struct.pack("<QHB", CLOCK_HZ, 1511, 0) + bytes(4))

    def _dataset(self, kind: int, body: bytes) -> bytes:
        return struct.pack("<I", kind) + (struct.pack("<I", len(body)) if self.version >= (4, 1) else b"") + body

    def descriptions(self) -> bytes:
        sets = [("all", MARKERS), ("Performer", MARKERS)]
        out = [self._dataset(0, cstr(name) + struct.pack("<I", len(ms)) + b"".join(cstr(m) for m in ms)) for name, ms in sets]
        bones = b""
        for b, ((name, _, _), p) in enumerate(zip(BONES, self.parent)):
            bones += cstr(name) + struct.pack("<II3f", b + 1, p + 1 if p >= 0 else 0, *self.offsets[b])
            if self.version >= (4, 2):
                bones += struct.pack("<4f", 0, 0, 0, 1)
            if self.version >= (3,):
                bones += struct.pack("<I", 0)     # no markers on the bones
        out.append(self._dataset(2, cstr("Performer") + struct.pack("<II", SKELETON_ID, len(BONES)) + bones))
        return packet(MODELDEF, struct.pack("<I", len(out)) + b"".join(out))

    def _section(self, count: int, body: bytes) -> bytes:
        return struct.pack("<I", count) + (struct.pack("<I", len(body)) if self.version >= (4, 1) else b"") + body

    def frame(self, number: int, row: int, models_changed: bool = False) -> bytes:
        markers = np.array([(row / 1000.0, 0.0, 0.0), self.origins[row][self.head] + (0, 0, 0.2)])
        occluded = row in self.occluded_rows
        set_body = b"".join(cstr(n) + struct.pack("<I", len(markers)) + markers.astype("<f4").tobytes() for n in ("all", "Performer"))
        body = struct.pack("<I", number) + self._section(2, set_body) + self._section(0, b"") + self._section(0, b"")
        if self.bones == "local":
            positions, rotations = self._local(row)
        else:
            positions, rotations = self.origins[row], self._rotations(row)
        skeleton = struct.pack("<II", SKELETON_ID, len(BONES))
        for b, (p, r) in enumerate(zip(positions, rotations)):
            tracked = not (BONES[b][0] == "LFArm" and row in self.untracked_rows)
            skeleton += struct.pack("<I3f4ffH", b + 1, *p, *quaternion(r), 0.0005, 1 if tracked else 0)
        body += self._section(1, skeleton)
        if self.version >= (4, 1):
            body += self._section(0, b"")      # assets
        labelled = b"".join(struct.pack("<I3ffHf", (SKELETON_ID << 16) | (k + 1), *m, 0.014, 1 if k == 1 and occluded else 0,
                                        0.0005 * (k + 1)) for k, m in enumerate(markers))
        body += self._section(len(markers), labelled) + self._section(0, b"") + self._section(0, b"")
        t_s = (number - 1) / self.rate_hz
        exposure = int(round(t_s * CLOCK_HZ)) + 12345
        frames_30 = (number - 1) // 4      # 30 fps timecode, 4 subframes at 120 Hz
        tc = ((frames_30 // 108000) << 24) | (((frames_30 // 1800) % 60) << 16) | (((frames_30 // 30) % 60) << 8) | (frames_30 % 30)
        body += struct.pack("<IId3QH", tc, (number - 1) % 4, t_s, exposure, exposure + int(RECEIVED_AFTER_S * CLOCK_HZ),
                            exposure + int(TRANSMIT_AFTER_S * CLOCK_HZ), 0x02 if models_changed else 0)
        return packet(FRAMEOFDATA, body)

    # -- the server's threads ------------------------------------------------------------------
    def _answer(self) -> None:
        while not self._stop:
            try:
                data, addr = self.sock.recvfrom(65536)
            except (socket.timeout, OSError):
                continue
            if len(data) < 4 or time.monotonic() < self._silent_until:
                continue
            message = struct.unpack_from("<H", data)[0]
            if message == CONNECT:
                with self._lock:
                    self.clients.add(addr)
                    self.connects += 1
                self.sock.sendto(self.server_info(), addr)
            elif message == REQUEST_MODELDEF:
                self.sock.sendto(self.descriptions(), addr)
            elif message == REQUEST:
                self.sock.sendto(packet(RESPONSE, struct.pack("<i", 0)), addr)

    def _stream(self) -> None:
        period = 1.0 / self.rate_hz
        next_t = time.monotonic()
        while not self._stop:
            next_t += period
            time.sleep(max(0.0, next_t - time.monotonic()))
            if time.monotonic() < self._silent_until:
                continue
            with self._lock:
                clients = list(self.clients)
                if self._skip:
                    self.frame_number += self._skip
                    self._skip = 0
                number, row = self.frame_number, self.row % self.rows
                changed, self._models_changed = self._models_changed and bool(clients), self._models_changed and not clients
                self.frame_number += 1
                self.row += 1
            if not clients:
                continue
            data = self.frame(number, row, changed)
            self.sent.append((number, row))
            for c in clients:
                try:
                    self.sock.sendto(data, c)
                except OSError:
                    pass

    # -- test controls ---------------------------------------------------------------------------
    def lose(self, n: int) -> None:
        with self._lock:
            self._skip += n

    def change_models(self) -> None:
        with self._lock:
            self._models_changed = True

    def restart(self, pause_s: float = 3.0) -> None:
        with self._lock:
            self.clients.clear()
            self.frame_number = 1
            self._silent_until = time.monotonic() + pause_s

    def close(self) -> None:
        self._stop = True
        for t in self._threads:
            t.join(timeout=2)
        self.sock.close()
