"""Decoding of the mvalign Envelope (proto/mvalign.fbs); mvalign.encoders is the other direction.

The Python FlatBuffers runtime has no verifier, so every read happens inside one guard: a
truncated or malformed buffer raises DecodeError naming what failed, never a stray IndexError.
Joint arrays come out as numpy arrays in canonical order (mvalign.JOINT_NAMES).
"""

from __future__ import annotations

import re
import struct
from dataclasses import dataclass, field
from typing import Optional, Union

import numpy as np

from mvalign.joints import JOINT_COUNT
from mvalign.proto import (
    AlignmentResult as _AlignmentResult,
    ControlReply as _ControlReply,
    ControlRequest as _ControlRequest,
    Envelope as _Envelope,
    Heartbeat as _Heartbeat,
    KeypointFrame as _KeypointFrame,
    MocapFrame as _MocapFrame,
    Status as _Status,
    SyncEvent as _SyncEvent,
    TruthFrame as _TruthFrame,
    VideoFrame as _VideoFrame,
)
from mvalign.errors import MvalignError
from mvalign.proto.ClockSource import ClockSource as _ClockSource
from mvalign.proto.ControlCommand import ControlCommand as _ControlCommand
from mvalign.proto.DaemonState import DaemonState as _DaemonState
from mvalign.proto.JointFlag import JointFlag as _JointFlag
from mvalign.proto.Payload import Payload as _Payload
from mvalign.proto.PixelFormat import PixelFormat as _PixelFormat
from mvalign.proto.ResultState import ResultState as _ResultState
from mvalign.proto.Quat import Quat as _Quat
from mvalign.proto.Vec2 import Vec2 as _Vec2
from mvalign.proto.Vec3 import Vec3 as _Vec3
from mvalign.proto.Vec3d import Vec3d as _Vec3d

FILE_IDENTIFIER = b"MVA1"
MAX_MESSAGE_BYTES = 64 << 20

def _enum_names(enum: type) -> tuple:
    """The schema's enum (a generated class) as snake_case names indexed by value."""
    members = {v: k for k, v in vars(enum).items() if not k.startswith("_") and isinstance(v, int)}
    if sorted(members) != list(range(len(members))):
        raise ValueError(f"{enum.__name__} values must run 0, 1, ...: the schema changed in a way this module does not read")
    return tuple(re.sub(r"(?<!^)(?=[A-Z])", "_", members[i]).lower() for i in range(len(members)))


# Names of the schema's enums, for display and for encoding by name.
CLOCK_SOURCES = _enum_names(_ClockSource)
RESULT_STATES = _enum_names(_ResultState)
DAEMON_STATES = _enum_names(_DaemonState)
CONTROL_COMMANDS = _enum_names(_ControlCommand)
PIXEL_FORMATS = _enum_names(_PixelFormat)

# JointFlag bits.
MEASURED, FILLED, SWAPPED, REJECTED = _JointFlag.Measured, _JointFlag.Filled, _JointFlag.Swapped, _JointFlag.Rejected


class DecodeError(MvalignError, ValueError):
    """A buffer that is not a valid mvalign Envelope."""


@dataclass
class Header:
    seq: int
    t_ns: int
    clock: str
    source: str


@dataclass
class MocapFrame:
    frame_number: int
    rate_hz: float
    timecode: tuple           # (hours, minutes, seconds, frames, sub_frame)
    device_t_ns: int
    latency_s: float
    hardware_frame_number: int
    subject: str
    joint_in_world_m: np.ndarray   # (14, 3) float32 [m]
    occluded: np.ndarray           # (14,) bool
    marker_in_world_m: np.ndarray  # (M, 3) float32 [m]
    marker_residual_m: np.ndarray  # (M,) float32, negative unknown
    marker_occluded: np.ndarray    # (M,) bool
    marker_names: list


@dataclass
class KeypointFrame:
    video_frame_index: int
    capture_t_ns: int
    clock: str
    detector: str
    camera_id: str
    image_size: tuple
    person_ids: list
    keypoints: np.ndarray          # (persons, 14, 3): x [px], y [px], confidence (0 = missing)
    led_level: float = -1.0        # the sync box LED's region, mean brightness (0-255); negative: not measured


@dataclass
class VideoFrame:
    index: int
    exposure_start_t_ns: Optional[int]
    arrival_t_ns: int
    clock: str
    width: int
    height: int
    pixel_format: str
    stride_bytes: int
    camera_id: str
    data: bytes
    device_frame_id: int = -1      # the source's own frame number (V4L2 sequence, GigE block id); -1 none
    dropped_before: int = 0        # frames lost just before this one
    source_dropped: int = 0        # lost so far before the host had them (driver, network, device)
    capture_dropped: int = 0       # skipped so far by the capture process (its publisher was behind)
    arrival_clock: str = "unknown"  # clock of arrival_t_ns when not `clock` ("unknown": the same)
    full_size: tuple = (0, 0)      # the image's size before a preview downscale; (0, 0): width x height


@dataclass
class SyncEvent:
    channel: int
    rising: bool
    counter: int
    t_ns: int                       # the sync box's clock [ns]
    host_t_ns: int = 0              # the same instant on host_clock [ns]
    host_uncertainty_ns: int = -1   # of host_t_ns; -1: no clock model yet
    host_clock: str = "Unknown"
    box_id: int = 0


@dataclass
class AlignmentResult:
    video_frame_index: int
    mocap_time_s: float
    state: str
    intrinsics: dict               # width_px, height_px, fx_px, fy_px, cx_px, cy_px, distortion
    cam_from_world_q: np.ndarray   # (4,) w, x, y, z
    cam_from_world_t_m: np.ndarray  # (3,)
    rotation_sd_deg: float
    position_sd_m: float
    focal_estimated: bool
    offset_px: np.ndarray          # (2,)
    projected_px: np.ndarray       # (14, 2) float32
    detected_px: np.ndarray        # (14, 2) float32
    residual_px: np.ndarray        # (14,) float32, negative where nothing was detected
    confidence: np.ndarray         # (14,) float32
    flags: np.ndarray              # (14,) uint8, MEASURED | FILLED | SWAPPED | REJECTED
    temporal_confidence: float
    spatial_confidence: float
    mean_residual_px: float
    stage_times_ns: tuple          # received, cleaned, aligned, published


@dataclass
class Status:
    state: str
    uptime_s: float
    streams: list                  # dicts: name, rate_hz, received, dropped, reordered, duplicated, rejected, last_t_ns, stalled
    latencies: list                # dicts: name, p50_ms, p99_ms
    sync_confidence: float
    camera_rotation_sd_deg: float
    camera_position_sd_m: float
    lag_frames: int
    recording: bool
    recording_path: str
    message: str


@dataclass
class ControlRequest:
    request_id: int
    command: str
    argument: str


@dataclass
class ControlReply:
    request_id: int
    ok: bool
    message: str
    state: str


@dataclass
class Heartbeat:
    period_ms: int


@dataclass
class TruthFrame:
    """Ground truth of one simulated video frame (mvalign-sim)."""
    video_frame_index: int
    video_time_s: float
    mocap_time_s: float
    intrinsics: dict
    cam_from_world_q: np.ndarray   # (4,) w, x, y, z
    cam_from_world_t_m: np.ndarray  # (3,)
    joints_px: np.ndarray          # (14, 3) x, y, confidence (0: outside the image)
    hidden: np.ndarray             # (14,) bool
    dropped_before: int
    duplicate: bool


Payload = Union[MocapFrame, KeypointFrame, VideoFrame, SyncEvent, AlignmentResult, Status,
                ControlRequest, ControlReply, Heartbeat, TruthFrame]


@dataclass
class Message:
    header: Header
    payload: Payload = field(repr=False)


def _name(table: tuple, value: int) -> str:
    return table[value] if 0 <= value < len(table) else f"unknown({value})"


def _str(b: Optional[bytes]) -> str:
    return b.decode("utf-8", errors="replace") if b else ""


def _check_joints(n: int, what: str) -> None:
    if n != JOINT_COUNT:
        raise DecodeError(f"{what} has {n} joints, expected {JOINT_COUNT}")


def _mocap(t) -> MocapFrame:
    f = _MocapFrame.MocapFrame()
    f.Init(t.Bytes, t.Pos)
    _check_joints(f.JointsLength(), "MocapFrame.joints")
    pos = np.zeros((JOINT_COUNT, 3), np.float32)
    occ = np.zeros(JOINT_COUNT, bool)
    for j in range(JOINT_COUNT):
        jt = f.Joints(j)
        p = jt.PositionM(_Vec3())
        pos[j] = (p.X(), p.Y(), p.Z())
        occ[j] = jt.Occluded() or not np.isfinite(pos[j]).all()
    n = f.MarkersLength()
    mpos = np.zeros((n, 3), np.float32)
    mres = np.zeros(n, np.float32)
    mocc = np.zeros(n, bool)
    for i in range(n):
        m = f.Markers(i)
        p = m.PositionM(_Vec3())
        mpos[i] = (p.X(), p.Y(), p.Z())
        mres[i] = m.ResidualM()
        mocc[i] = m.Occluded()
    names = [_str(f.MarkerNames(i)) for i in range(f.MarkerNamesLength())]
    if n and names and len(names) != n:
        raise DecodeError(f"MocapFrame.marker_names has {len(names)} names for {n} markers")
    tc = f.Timecode()
    timecode = (tc.Hours(), tc.Minutes(), tc.Seconds(), tc.Frames(), tc.SubFrame()) if tc else (0, 0, 0, 0, 0)
    return MocapFrame(f.FrameNumber(), f.RateHz(), timecode, f.DeviceTNs(), f.LatencyS(),
                      f.HardwareFrameNumber(), _str(f.Subject()), pos, occ, mpos, mres, mocc, names)


def _keypoints(t) -> KeypointFrame:
    f = _KeypointFrame.KeypointFrame()
    f.Init(t.Bytes, t.Pos)
    n = f.PersonsLength()
    kp = np.zeros((n, JOINT_COUNT, 3), np.float32)
    ids = []
    for i in range(n):
        p = f.Persons(i)
        _check_joints(p.KeypointsLength(), "KeypointFrame.persons[].keypoints")
        ids.append(p.PersonId())
        for j in range(JOINT_COUNT):
            k = p.Keypoints(j)
            kp[i, j] = (k.XPx(), k.YPx(), k.Confidence())
    bad = ~np.isfinite(kp).all(axis=2)
    kp[bad] = 0
    return KeypointFrame(f.VideoFrameIndex(), f.CaptureTNs(), _name(CLOCK_SOURCES, f.Clock()), _str(f.Detector()),
                         _str(f.CameraId()), (f.ImageWidth(), f.ImageHeight()), ids, kp, f.LedLevel())


def _video(t) -> VideoFrame:
    f = _VideoFrame.VideoFrame()
    f.Init(t.Bytes, t.Pos)
    data = f.DataAsNumpy()
    return VideoFrame(f.Index(), f.ExposureStartTNs() if f.ExposureStartKnown() else None, f.ArrivalTNs(),
                      _name(CLOCK_SOURCES, f.Clock()), f.Width(), f.Height(), _name(PIXEL_FORMATS, f.PixelFormat()),
                      f.StrideBytes(), _str(f.CameraId()), bytes(data) if isinstance(data, np.ndarray) else b"",
                      f.DeviceFrameId(), f.DroppedBefore(), f.SourceDropped(), f.CaptureDropped(),
                      _name(CLOCK_SOURCES, f.ArrivalClock()), (f.FullWidth(), f.FullHeight()))


def _sync(t) -> SyncEvent:
    f = _SyncEvent.SyncEvent()
    f.Init(t.Bytes, t.Pos)
    return SyncEvent(f.Channel(), f.Edge() == 0, f.Counter(), f.TNs(), f.HostTNs(), f.HostUncertaintyNs(),
                     _name(CLOCK_SOURCES, f.HostClock()), f.BoxId())


def _camera(cam):
    """(intrinsics, q, t, rotation_sd_deg, position_sd_m, focal_estimated) of a Camera table."""
    intr, q, tr = {}, np.array([1.0, 0, 0, 0]), np.zeros(3)
    if cam is None:
        return intr, q, tr, -1.0, -1.0, False
    i = cam.Intrinsics()
    if i is not None:
        intr = dict(width_px=i.WidthPx(), height_px=i.HeightPx(), fx_px=i.FxPx(), fy_px=i.FyPx(),
                    cx_px=i.CxPx(), cy_px=i.CyPx(), distortion=(i.K1(), i.K2(), i.P1(), i.P2(), i.K3()))
    p = cam.CamFromWorld()
    if p is not None:
        r = p.Rotation(_Quat())
        q = np.array([r.W(), r.X(), r.Y(), r.Z()])
        tm = p.TranslationM(_Vec3d())
        tr = np.array([tm.X(), tm.Y(), tm.Z()])
    return intr, q, tr, cam.RotationSdDeg(), cam.PositionSdM(), cam.FocalEstimated()


def _result(t) -> AlignmentResult:
    f = _AlignmentResult.AlignmentResult()
    f.Init(t.Bytes, t.Pos)
    _check_joints(f.JointsLength(), "AlignmentResult.joints")
    proj = np.zeros((JOINT_COUNT, 2), np.float32)
    det = np.zeros((JOINT_COUNT, 2), np.float32)
    res = np.zeros(JOINT_COUNT, np.float32)
    conf = np.zeros(JOINT_COUNT, np.float32)
    flags = np.zeros(JOINT_COUNT, np.uint8)
    for j in range(JOINT_COUNT):
        x = f.Joints(j)
        pp, dp = x.ProjectedPx(_Vec2()), x.DetectedPx(_Vec2())
        proj[j] = (pp.X(), pp.Y())
        det[j] = (dp.X(), dp.Y())
        res[j] = x.ResidualPx()
        conf[j] = x.Confidence()
        flags[j] = x.Flags()
    intr, q, tr, rot_sd, pos_sd, focal_est = _camera(f.Camera())
    off = f.OffsetPx()
    st = f.StageTimes()
    return AlignmentResult(
        f.VideoFrameIndex(), f.MocapTimeS(), _name(RESULT_STATES, f.State()), intr, q, tr, rot_sd, pos_sd, focal_est,
        np.array([off.X(), off.Y()], np.float32) if off else np.zeros(2, np.float32), proj, det, res, conf, flags,
        f.TemporalConfidence(), f.SpatialConfidence(), f.MeanResidualPx(),
        (st.ReceivedTNs(), st.CleanedTNs(), st.AlignedTNs(), st.PublishedTNs()) if st else (0, 0, 0, 0))


def _status(t) -> Status:
    f = _Status.Status()
    f.Init(t.Bytes, t.Pos)
    streams = []
    for i in range(f.StreamsLength()):
        s = f.Streams(i)
        streams.append(dict(name=_str(s.Name()), rate_hz=s.RateHz(), received=s.Received(), dropped=s.Dropped(),
                            reordered=s.Reordered(), duplicated=s.Duplicated(), rejected=s.Rejected(),
                            last_t_ns=s.LastTNs(), stalled=s.Stalled()))
    lat = []
    for i in range(f.LatenciesLength()):
        s = f.Latencies(i)
        lat.append(dict(name=_str(s.Name()), p50_ms=s.P50Ms(), p99_ms=s.P99Ms()))
    return Status(_name(DAEMON_STATES, f.State()), f.UptimeS(), streams, lat, f.SyncConfidence(),
                  f.CameraRotationSdDeg(), f.CameraPositionSdM(), f.LagFrames(), f.Recording(),
                  _str(f.RecordingPath()), _str(f.Message()))


def _control_request(t) -> ControlRequest:
    f = _ControlRequest.ControlRequest()
    f.Init(t.Bytes, t.Pos)
    return ControlRequest(f.RequestId(), _name(CONTROL_COMMANDS, f.Command()), _str(f.Argument()))


def _control_reply(t) -> ControlReply:
    f = _ControlReply.ControlReply()
    f.Init(t.Bytes, t.Pos)
    return ControlReply(f.RequestId(), f.Ok(), _str(f.Message()), _name(DAEMON_STATES, f.State()))


def _heartbeat(t) -> Heartbeat:
    f = _Heartbeat.Heartbeat()
    f.Init(t.Bytes, t.Pos)
    return Heartbeat(f.PeriodMs())


def _truth(t) -> TruthFrame:
    f = _TruthFrame.TruthFrame()
    f.Init(t.Bytes, t.Pos)
    _check_joints(f.JointsPxLength(), "TruthFrame.joints_px")
    _check_joints(f.HiddenLength(), "TruthFrame.hidden")
    kp = np.zeros((JOINT_COUNT, 3), np.float32)
    for j in range(JOINT_COUNT):
        k = f.JointsPx(j)
        kp[j] = (k.XPx(), k.YPx(), k.Confidence())
    hidden = np.array([f.Hidden(j) for j in range(JOINT_COUNT)], bool)
    intr, q, tr, _, _, _ = _camera(f.Camera())
    return TruthFrame(f.VideoFrameIndex(), f.VideoTimeS(), f.MocapTimeS(), intr, q, tr, kp, hidden,
                      f.DroppedBefore(), f.Duplicate())


_DECODERS = {
    _Payload.MocapFrame: _mocap, _Payload.KeypointFrame: _keypoints, _Payload.VideoFrame: _video,
    _Payload.SyncEvent: _sync, _Payload.AlignmentResult: _result, _Payload.Status: _status,
    _Payload.ControlRequest: _control_request, _Payload.ControlReply: _control_reply, _Payload.Heartbeat: _heartbeat,
    _Payload.TruthFrame: _truth,
}


def decode(buf: bytes) -> Message:
    """Decodes one Envelope; raises DecodeError for anything that is not one."""
    buf = bytes(buf)
    if len(buf) < 8:
        raise DecodeError(f"message of {len(buf)} bytes is too short for an Envelope")
    if len(buf) > MAX_MESSAGE_BYTES:
        raise DecodeError(f"message of {len(buf)} bytes exceeds the limit of {MAX_MESSAGE_BYTES}")
    if buf[4:8] != FILE_IDENTIFIER:
        raise DecodeError('message does not carry the Envelope identifier "MVA1"')
    try:
        env = _Envelope.Envelope.GetRootAs(buf, 0)
        header = Header(env.Seq(), env.TNs(), _name(CLOCK_SOURCES, env.Clock()), _str(env.Source()))
        kind = env.PayloadType()
        table = env.Payload()
        if kind == _Payload.NONE or table is None:
            raise DecodeError("Envelope has no payload")
        decoder = _DECODERS.get(kind)
        if decoder is None:
            raise DecodeError(f"Envelope payload type {kind} is unknown to this client (newer sender?)")
        return Message(header, decoder(table))
    except DecodeError:
        raise
    except (IndexError, struct.error, ValueError, TypeError, AttributeError, OverflowError) as e:
        raise DecodeError(f"malformed Envelope: {type(e).__name__}: {e}") from None

