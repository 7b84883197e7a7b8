"""OptiTrack Motive in: NatNet (3.x and 4.x) through the `natnet` client library (pip install
'./client[natnet]'), unicast: the client asks the server at --host for its version and its data
descriptions, and the server streams frames to it.

Points: each marker set's markers ("Set:Marker"; not Motive's "all" set, which repeats them) and
each skeleton's bones ("Skeleton:Bone"). A bone's position is its origin, the joint at its
proximal end (upper arm: shoulder, thigh: hip), which is what the joint aliases expect of every
naming convention Motive offers (Motive's LUArm, FBX's LeftArm, BVH's lShldr). Motive streams bones
in world ("global") coordinates or relative to their parent ("local"): local ones are composed
down the hierarchy; which one a server sends is found from the first frame (a local bone's
translation is as long as its description offset, a global one's distance to its parent is) or
given. A bone Motive no longer tracks, and a labelled marker it flags occluded, are occluded; the
labelled markers' residuals go with their marker set's markers.

Time: NatNet's frame number (hardware_frame_number; kept increasing across a restart), its
timestamp [s since Motive started] as device_t_ns, its SMPTE timecode, and its latency: transmit
less mid-exposure on Motive's high-resolution clock, whose rate this client library does not give:
it is measured against the timestamp over the stream (from its first second on, again after
each reconnection; until the first measurement the latency is taken as 0). NatNet gives no
frame rate either: it is measured from the first frames' numbers and timestamps (or given with
--rate). A frame flagged "tracked models changed" ends the stream's layout: the descriptions are
read again (the source reopens)."""

from __future__ import annotations

import queue
import socket
import time
from dataclasses import dataclass, field

import numpy as np

from mvalign.bridge.points import Channel
from mvalign.bridge.run import Sample, SourceGone

RATE_SPAN_S = 0.05        # the first frames' timestamps span this (or RATE_FRAMES) for their rate
RATE_FRAMES = 12
CLOCK_SPAN_S = 1.0        # timestamps spanned before the high-resolution clock's rate is trusted


def _natnet():
    try:
        import natnet
    except ImportError as e:  # pragma: no cover - the extra is not installed
        raise SourceGone(f"natnet is not installed (pip install './client[natnet]'): {e}") from None
    return natnet


def quat_rotate(q, v) -> tuple:
    """v rotated by the unit quaternion q = (x, y, z, w): v + 2w (u x v) + 2 u x (u x v), in plain
    floats (a skeleton's 20-odd bones a frame: numpy's overhead on 3-vectors would be most of it)."""
    x, y, z, w = q
    vx, vy, vz = v
    tx, ty, tz = 2.0 * (y * vz - z * vy), 2.0 * (z * vx - x * vz), 2.0 * (x * vy - y * vx)
    return (vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx))


def quat_multiply(a, b):
    """a then b in the parent-to-child sense: the rotation a * b, (x, y, z, w)."""
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def timecode_of(timecode: int, sub_frame: int) -> tuple:
    """NatNet's packed SMPTE timecode (hours, minutes, seconds, frames a byte each) and subframe."""
    if not timecode:
        return (0, 0, 0, 0, 0)
    return ((timecode >> 24) & 0xFF, (timecode >> 16) & 0xFF, (timecode >> 8) & 0xFF, timecode & 0xFF, sub_frame)


@dataclass
class Bone:
    id: int
    name: str
    parent: int        # index into its skeleton's bones (parents first), -1 for the root
    offset: tuple      # from its parent's origin, in the parent's frame


@dataclass
class SkeletonLayout:
    id: int
    name: str
    bones: list        # [Bone], parents before children
    first_point: int


@dataclass
class MarkerSetLayout:
    name: str
    marker_count: int
    first_point: int
    model_id: int | None   # the skeleton / rigid body whose labelled markers these are


@dataclass
class NatNetLayout:
    """Where each marker set's markers and each skeleton's bones go among the points."""
    marker_sets: list = field(default_factory=list)
    skeletons: list = field(default_factory=list)
    names: list = field(default_factory=list)
    residual: list = field(default_factory=list)   # per point: has a residual channel

    def channel_index(self) -> np.ndarray:
        """Each channel's place in the (points, 4) array of x, y, z, residual."""
        return np.array([4 * i + a for i, r in enumerate(self.residual) for a in range(3 + r)], np.int64)

    def channels(self, unit: str = "m") -> list:
        out = []
        for name, has_residual in zip(self.names, self.residual):
            out += [Channel(f"{name}_{a}", unit) for a in "XYZ"]
            if has_residual:
                out.append(Channel(f"{name}_Residual", unit))
        return out


def _bone_name(skeleton: str, bone: str) -> str:
    """Motive may prefix bone names with their skeleton's ("Skel_LUArm")."""
    for sep in ("_", ":"):
        if bone.startswith(skeleton + sep) and len(bone) > len(skeleton) + 1:
            return bone[len(skeleton) + 1:]
    return bone


def layout_of(descriptions, where: str) -> NatNetLayout:
    layout = NatNetLayout()
    model_ids = {rb.name: rb.id_num for rb in descriptions.rigid_bodies if rb.name}
    model_ids.update({sk.name: sk.id_num for sk in descriptions.skeletons})
    for ms in descriptions.marker_sets:
        if ms.name.lower() == "all" or not ms.marker_names:
            continue
        layout.marker_sets.append(MarkerSetLayout(ms.name, len(ms.marker_names), len(layout.names), model_ids.get(ms.name)))
        layout.names += [f"{ms.name}:{m}" for m in ms.marker_names]
        layout.residual += [True] * len(ms.marker_names)
    for sk in descriptions.skeletons:
        ids = {rb.id_num for rb in sk.rigid_body_descriptions}
        pending = list(sk.rigid_body_descriptions)
        bones: list = []
        index: dict = {}
        while pending:  # parents first, whatever order the server lists them in
            ready = [rb for rb in pending if rb.parent_id not in ids or rb.parent_id in index]
            if not ready:
                raise SourceGone(f"{where}: skeleton '{sk.name}': its bones' parents form a loop")
            for rb in ready:
                index[rb.id_num] = len(bones)
                bones.append(Bone(rb.id_num, _bone_name(sk.name, rb.name or f"bone{rb.id_num}"),
                                  index.get(rb.parent_id, -1), tuple(rb.pos)))
                pending.remove(rb)
        layout.skeletons.append(SkeletonLayout(sk.id_num, sk.name, bones, len(layout.names)))
        layout.names += [f"{sk.name}:{b.name}" for b in bones]
        layout.residual += [False] * len(bones)
    if not layout.names:
        raise SourceGone(f"{where}: its data descriptions have no marker set and no skeleton (is Motive streaming them?)")
    return layout


def motive_shoulders(layout: NatNetLayout) -> dict:
    """Motive names the upper arm LUArm and the clavicle LShoulder, which the joint aliases would
    take for the shoulder joint: the first skeleton's upper arms are the shoulders."""
    names = set(layout.names)
    for sk in layout.skeletons:
        out = {j: f"{sk.name}:{b}" for j, b in (("l_shoulder", "LUArm"), ("r_shoulder", "RUArm")) if f"{sk.name}:{b}" in names}
        if out:
            return out
    return {}


def bones_are_local(layout: NatNetLayout, frame) -> bool:
    """Whether a frame's bones are relative to their parents: a local bone's translation is as
    long as its offset, a global bone's distance from its parent's origin is (the median over
    every bone with a parent decides)."""
    local_err, global_err = [], []
    by_id = {s.id_num: s for s in frame.skeletons or ()}
    for sk in layout.skeletons:
        data = by_id.get(sk.id)
        if data is None:
            continue
        pos = {rb.id_num: np.asarray(rb.pos, np.float64) for rb in data.rigid_bodies}
        for b in sk.bones:
            if b.parent < 0 or b.id not in pos or sk.bones[b.parent].id not in pos:
                continue
            length = np.linalg.norm(b.offset)
            local_err.append(abs(np.linalg.norm(pos[b.id]) - length))
            global_err.append(abs(np.linalg.norm(pos[b.id] - pos[sk.bones[b.parent].id]) - length))
    return bool(local_err) and float(np.median(local_err)) < float(np.median(global_err))


def frame_values(layout: NatNetLayout, frame, local_bones: bool, index: np.ndarray) -> np.ndarray:
    """A NatNet frame as the layout's channel values (positions, residuals; `index` is
    layout.channel_index()): NaN for what is missing, occluded or no longer tracked."""
    per_point = np.full((len(layout.names), 4), np.nan)
    sets = {ms.model_name: ms.marker_pos_list for ms in frame.marker_sets or ()}
    labelled = {m.id_num: m for m in frame.labeled_markers or ()}
    for ms in layout.marker_sets:
        got = sets.get(ms.name)
        if got is None:
            continue
        n = min(len(got), ms.marker_count)
        block = per_point[ms.first_point:ms.first_point + ms.marker_count]
        block[:n, :3] = got[:n]
        if ms.model_id is None:
            continue
        for k in range(ms.marker_count):  # labelled marker id: model id << 16 | marker (from 1)
            m = labelled.get((ms.model_id << 16) | (k + 1))
            if m is None:
                continue
            if m.param is not None and m.param & 0x01:
                block[k, :3] = np.nan
            if m.residual is not None:
                block[k, 3] = m.residual
    skeletons = {s.id_num: s for s in frame.skeletons or ()}
    for sk in layout.skeletons:
        data = skeletons.get(sk.id)
        if data is None:
            continue
        by_id = {rb.id_num: rb for rb in data.rigid_bodies}
        origin: list = [None] * len(sk.bones)
        rotation: list = [None] * len(sk.bones)
        for i, b in enumerate(sk.bones):
            rb = by_id.get(b.id)
            if rb is None:
                continue
            p, q = rb.pos, rb.rot
            if local_bones and b.parent >= 0:
                if origin[b.parent] is None:
                    continue
                turned, base = quat_rotate(rotation[b.parent], p), origin[b.parent]
                p = (base[0] + turned[0], base[1] + turned[1], base[2] + turned[2])
                q = quat_multiply(rotation[b.parent], q)
            origin[i], rotation[i] = p, q
            if rb.tracking_valid is not False:
                per_point[sk.first_point + i, :3] = p
    return per_point.ravel()[index]


def _local_address_towards(host: str) -> str:
    """This host's address on the route to `host` (what the server streams to)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect((host, 9))
            return s.getsockname()[0]
        except OSError:
            return "127.0.0.1"


class NatNetSource:
    def __init__(self, host: str, command_port: int = 1510, timeout_s: float = 3.0, gone_after_s: float = 2.0,
                 bones: str = "auto"):
        self.name = f"natnet:{host}:{command_port}"
        self.host, self.command_port, self.timeout_s, self.gone_after_s = host, command_port, timeout_s, gone_after_s
        if bones not in ("auto", "local", "global"):
            raise ValueError(f"--bones {bones}: one of auto, local, global")
        self.bones = bones
        self._client = None
        self._frames: queue.Queue = queue.Queue()
        self._descriptions: queue.Queue = queue.Queue()
        self._layout: NatNetLayout | None = None
        self._index = np.zeros(0, np.int64)   # the layout's channel_index()
        self._local: bool | None = None
        self._last_frame_at = 0.0
        self._clock_first = None        # (mid-exposure stamp, timestamp [s]) of the first frame with stamps
        self._clock_hz = 0.0
        self.protocol = ""
        self.models_changed = 0
        self._models_changed = False
        self._pending: list = []
        self.default_joints: dict = {}

    # -- the client library's threads call these --------------------------------------------
    def _on_frame(self, frame) -> None:
        self._frames.put((frame, time.monotonic_ns()))

    def _on_descriptions(self, descriptions) -> None:
        self._descriptions.put(descriptions)

    # -- the bridge loop calls these ---------------------------------------------------------
    def open(self) -> tuple:
        natnet = _natnet()
        self.close()
        client = natnet.NatNetClient(server_ip_address=self.host, local_ip_address=_local_address_towards(self.host),
                                     command_port=self.command_port, use_multicast=False)
        client.on_data_frame_received_event.handlers.append(self._on_frame)
        client.on_data_description_received_event.handlers.append(self._on_descriptions)
        try:
            client.connect(timeout=self.timeout_s)
        except TimeoutError:
            raise SourceGone(f"no NatNet server answering at {self.name}") from None
        except OSError as e:
            raise SourceGone(f"{self.name}: {e}") from None
        self._client = client
        self.protocol = str(client.protocol_version)
        client.request_modeldef()
        client.run_async()
        try:
            descriptions = self._descriptions.get(timeout=self.timeout_s)
        except queue.Empty:
            self.close()
            raise SourceGone(f"{self.name}: it sent no data descriptions") from None
        self._layout = layout_of(descriptions, self.name)
        self.default_joints = motive_shoulders(self._layout)
        self._index = self._layout.channel_index()
        first = self._first_frames()
        self._local = self.bones == "local" or (self.bones == "auto" and bones_are_local(self._layout, first[0][0]))
        self._pending = first            # before anything queued since
        self._last_frame_at = time.monotonic()
        numbers = [f.prefix.frame_number for f, _ in first]
        stamps = [f.suffix.timestamp for f, _ in first]
        span = stamps[-1] - stamps[0]
        rate = round((numbers[-1] - numbers[0]) / span, 3) if span > 0 and numbers[-1] > numbers[0] else 0.0
        return self._layout.channels(), rate

    def _first_frames(self) -> list:
        out = []
        end = time.monotonic() + self.timeout_s
        while len(out) < RATE_FRAMES and (len(out) < 2 or out[-1][0].suffix.timestamp - out[0][0].suffix.timestamp < RATE_SPAN_S):
            try:
                out.append(self._frames.get(timeout=max(0.0, end - time.monotonic())))
            except queue.Empty:
                break
        if not out:
            self.close()
            raise SourceGone(f"{self.name}: it answered but sent no frames")
        return out

    def _latency_s(self, frame) -> float:
        s = frame.suffix
        if s.stamp_camera_mid_exposure is None or not s.stamp_transmit:
            return 0.0
        if self._clock_first is None:
            self._clock_first = (s.stamp_camera_mid_exposure, s.timestamp)
        span = s.timestamp - self._clock_first[1]
        if span < 0:  # Motive restarted its clock
            self._clock_first, span = (s.stamp_camera_mid_exposure, s.timestamp), 0.0
        if span >= CLOCK_SPAN_S and s.stamp_camera_mid_exposure > self._clock_first[0]:
            self._clock_hz = (s.stamp_camera_mid_exposure - self._clock_first[0]) / span
        if not self._clock_hz:
            return 0.0
        return max(0.0, (s.stamp_transmit - s.stamp_camera_mid_exposure) / self._clock_hz)

    def pull(self, timeout_s: float) -> list:
        if self._models_changed:
            self._models_changed = False
            raise SourceGone("Motive's tracked models changed: reading its descriptions again")
        got, self._pending = self._pending, []
        try:
            got.append(self._frames.get(timeout=timeout_s if not got else 0.0))
            while True:
                got.append(self._frames.get_nowait())
        except queue.Empty:
            pass
        out = []
        for frame, arrived_ns in got:
            values = frame_values(self._layout, frame, self._local, self._index)
            latency = self._latency_s(frame)
            out.append(Sample(values, frame.suffix.timestamp, arrived_ns - int(round(latency * 1e9)), frame.prefix.frame_number,
                              timecode_of(frame.suffix.timecode, frame.suffix.timecode_sub)))
            if frame.suffix.tracked_models_changed:  # the frames after it may have other points
                self.models_changed += 1
                self._models_changed = True
                break
        if out:
            self._last_frame_at = time.monotonic()
        elif time.monotonic() - self._last_frame_at > self.gone_after_s:
            raise SourceGone(f"no frames for {self.gone_after_s:g} s")
        return out

    def close(self) -> None:
        client, self._client = self._client, None
        if client is not None:
            client.shutdown()
        for q in (self._frames, self._descriptions):
            while not q.empty():
                q.get_nowait()
        self._pending, self._clock_first = [], None

    def counters(self) -> dict:
        return {"natnet_protocol": self.protocol, "natnet_bones": "local" if self._local else "global",
                "natnet_clock_hz": round(self._clock_hz), "natnet_models_changed": self.models_changed}
