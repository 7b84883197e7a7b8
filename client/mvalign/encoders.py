"""Encoders for the messages a process sends into mvalignd (MocapFrame, KeypointFrame,
VideoFrame) and for control requests: the other half of mvalign.messages, so that a detector,
a mocap bridge or a test can be written against this package alone. Each returns the bytes of
one Envelope, which the daemon's verifier accepts (tests/test_encoders.py decodes them with
both the Python decoder and `mvalign inspect`)."""

from __future__ import annotations

from typing import Optional, Union

import flatbuffers
import numpy as np

from mvalign import topics
from mvalign.joints import JOINT_COUNT
from mvalign.messages import (
    CLOCK_SOURCES, CONTROL_COMMANDS, FILE_IDENTIFIER, PIXEL_FORMATS,
    ControlRequest, KeypointFrame, MocapFrame, VideoFrame,
)
from mvalign.proto import (
    ControlRequest as _ControlRequest,
    Envelope as _Envelope,
    KeypointFrame as _KeypointFrame,
    MocapFrame as _MocapFrame,
    Person as _Person,
    VideoFrame as _VideoFrame,
)
from mvalign.proto.Keypoint2 import CreateKeypoint2
from mvalign.proto.Payload import Payload as _Payload
from mvalign.proto.Timecode import CreateTimecode

Encodable = Union[MocapFrame, KeypointFrame, VideoFrame, ControlRequest]


def _index(table: tuple, name: str, what: str) -> int:
    if name not in table:
        raise ValueError(f"{what} {name!r} is not one of {table}")
    return table.index(name)


def _joints_shape(a: np.ndarray, cols: int, what: str) -> np.ndarray:
    a = np.asarray(a, np.float32)
    if a.shape[-2:] != (JOINT_COUNT, cols):
        raise ValueError(f"{what} has shape {a.shape}, expected (..., {JOINT_COUNT}, {cols}) in canonical joint order")
    return a


# The wire layout of the structs Joint3 { Vec3; bool } and Marker3 { Vec3; float; bool } (4-byte
# aligned, padded to 16 and 20 bytes): a frame's structs go into the buffer as one numpy copy
# instead of one Python call per field (a 53-point frame: 0.9 ms -> a tenth of that).
_JOINT3 = np.dtype([("p", "<f4", 3), ("occluded", "u1"), ("pad", "V3")])
_MARKER3 = np.dtype([("p", "<f4", 3), ("residual", "<f4"), ("occluded", "u1"), ("pad", "V3")])
assert _JOINT3.itemsize == 16 and _MARKER3.itemsize == 20


def _struct_vector(b: flatbuffers.Builder, records: np.ndarray) -> int:
    """A vector of structs from a structured array in their wire layout (little endian)."""
    data = records.tobytes()
    b.StartVector(records.dtype.itemsize, len(records), 4)
    b.head = b.head - len(data)
    b.Bytes[b.head:b.head + len(data)] = data
    return b.EndVector()


def _mocap(b: flatbuffers.Builder, f: MocapFrame) -> int:
    pos = _joints_shape(f.joint_in_world_m, 3, "MocapFrame.joint_in_world_m")
    occluded = np.asarray(f.occluded, bool) | ~np.isfinite(pos).all(axis=1)
    subject = b.CreateString(f.subject)
    names = [b.CreateString(n) for n in f.marker_names]
    names_vec = None
    if names:
        _MocapFrame.StartMarkerNamesVector(b, len(names))
        for n in reversed(names):
            b.PrependUOffsetTRelative(n)
        names_vec = b.EndVector()
    markers = np.asarray(f.marker_in_world_m, np.float32).reshape(-1, 3)
    markers_vec = None
    if len(markers):
        m = np.zeros(len(markers), _MARKER3)
        m["p"], m["residual"] = markers, np.asarray(f.marker_residual_m, np.float32).reshape(-1)
        m["occluded"] = np.asarray(f.marker_occluded, bool).reshape(-1)
        markers_vec = _struct_vector(b, m)
    j = np.zeros(JOINT_COUNT, _JOINT3)
    j["p"] = np.where(occluded[:, None], 0.0, pos)
    j["occluded"] = occluded
    joints = _struct_vector(b, j)
    _MocapFrame.Start(b)
    _MocapFrame.AddFrameNumber(b, f.frame_number)
    _MocapFrame.AddRateHz(b, f.rate_hz)
    h, m, s, fr, sub = (tuple(f.timecode) + (0, 0, 0, 0, 0))[:5]
    _MocapFrame.AddTimecode(b, CreateTimecode(b, h, m, s, fr, sub, False, 0, 0))
    _MocapFrame.AddDeviceTNs(b, f.device_t_ns)
    _MocapFrame.AddLatencyS(b, f.latency_s)
    _MocapFrame.AddHardwareFrameNumber(b, f.hardware_frame_number)
    _MocapFrame.AddSubject(b, subject)
    _MocapFrame.AddJoints(b, joints)
    if markers_vec is not None:
        _MocapFrame.AddMarkers(b, markers_vec)
    if names_vec is not None:
        _MocapFrame.AddMarkerNames(b, names_vec)
    return _MocapFrame.End(b)


def _keypoints(b: flatbuffers.Builder, f: KeypointFrame) -> int:
    kp = _joints_shape(f.keypoints, 3, "KeypointFrame.keypoints").reshape(-1, JOINT_COUNT, 3)
    if len(f.person_ids) != len(kp):
        raise ValueError(f"KeypointFrame has {len(kp)} persons but {len(f.person_ids)} person ids")
    persons = []
    for p in range(len(kp)):
        _Person.StartKeypointsVector(b, JOINT_COUNT)
        for j in reversed(range(JOINT_COUNT)):
            x, y, c = map(float, kp[p, j])
            if not (np.isfinite(x) and np.isfinite(y) and np.isfinite(c)) or c <= 0:
                x = y = c = 0.0   # not detected: confidence 0, never a silent position
            CreateKeypoint2(b, x, y, c)
        vec = b.EndVector()
        _Person.Start(b)
        _Person.AddPersonId(b, int(f.person_ids[p]))
        _Person.AddKeypoints(b, vec)
        persons.append(_Person.End(b))
    _KeypointFrame.StartPersonsVector(b, len(persons))
    for p in reversed(persons):
        b.PrependUOffsetTRelative(p)
    persons_vec = b.EndVector()
    detector, camera = b.CreateString(f.detector), b.CreateString(f.camera_id)
    _KeypointFrame.Start(b)
    _KeypointFrame.AddVideoFrameIndex(b, f.video_frame_index)
    _KeypointFrame.AddCaptureTNs(b, f.capture_t_ns)
    _KeypointFrame.AddClock(b, _index(CLOCK_SOURCES, f.clock, "clock"))
    _KeypointFrame.AddDetector(b, detector)
    _KeypointFrame.AddCameraId(b, camera)
    _KeypointFrame.AddPersons(b, persons_vec)
    _KeypointFrame.AddImageWidth(b, int(f.image_size[0]))
    _KeypointFrame.AddImageHeight(b, int(f.image_size[1]))
    if np.isfinite(f.led_level) and f.led_level >= 0:
        _KeypointFrame.AddLedLevel(b, float(f.led_level))
    return _KeypointFrame.End(b)


def _video(b: flatbuffers.Builder, f: VideoFrame) -> int:
    camera = b.CreateString(f.camera_id)
    data = b.CreateNumpyVector(np.frombuffer(f.data, np.uint8)) if f.data else None
    _VideoFrame.Start(b)
    _VideoFrame.AddIndex(b, f.index)
    if f.exposure_start_t_ns is not None:
        _VideoFrame.AddExposureStartTNs(b, f.exposure_start_t_ns)
        _VideoFrame.AddExposureStartKnown(b, True)
    _VideoFrame.AddArrivalTNs(b, f.arrival_t_ns)
    _VideoFrame.AddClock(b, _index(CLOCK_SOURCES, f.clock, "clock"))
    _VideoFrame.AddWidth(b, f.width)
    _VideoFrame.AddHeight(b, f.height)
    _VideoFrame.AddPixelFormat(b, _index(PIXEL_FORMATS, f.pixel_format, "pixel format"))
    _VideoFrame.AddStrideBytes(b, f.stride_bytes)
    _VideoFrame.AddCameraId(b, camera)
    if data is not None:
        _VideoFrame.AddData(b, data)
    _VideoFrame.AddDeviceFrameId(b, f.device_frame_id)
    _VideoFrame.AddDroppedBefore(b, f.dropped_before)
    _VideoFrame.AddSourceDropped(b, f.source_dropped)
    _VideoFrame.AddCaptureDropped(b, f.capture_dropped)
    _VideoFrame.AddArrivalClock(b, _index(CLOCK_SOURCES, f.arrival_clock, "arrival clock"))
    _VideoFrame.AddFullWidth(b, f.full_size[0])
    _VideoFrame.AddFullHeight(b, f.full_size[1])
    return _VideoFrame.End(b)


def _control(b: flatbuffers.Builder, r: ControlRequest) -> int:
    arg = b.CreateString(r.argument)
    _ControlRequest.Start(b)
    _ControlRequest.AddRequestId(b, r.request_id)
    _ControlRequest.AddCommand(b, _index(CONTROL_COMMANDS, r.command, "command"))
    _ControlRequest.AddArgument(b, arg)
    return _ControlRequest.End(b)


_ENCODERS = {
    MocapFrame: (_Payload.MocapFrame, _mocap, topics.MOCAP),
    KeypointFrame: (_Payload.KeypointFrame, _keypoints, topics.KEYPOINTS),
    VideoFrame: (_Payload.VideoFrame, _video, topics.VIDEO),
    ControlRequest: (_Payload.ControlRequest, _control, topics.CONTROL),
}


def topic_of(payload: Encodable) -> str:
    """The topic a payload is published under."""
    return _ENCODERS[type(payload)][2]


def encode(payload: Encodable, seq: int, t_ns: int, source: str, clock: str = "host_monotonic") -> bytes:
    """One Envelope carrying `payload`, number `seq` of its sender `source`, sent at `t_ns` on `clock`."""
    entry = _ENCODERS.get(type(payload))
    if entry is None:
        raise TypeError(f"cannot encode a {type(payload).__name__}; one of {[t.__name__ for t in _ENCODERS]}")
    kind, write, _ = entry
    size = 256 + (len(payload.data) if isinstance(payload, VideoFrame) else 0)
    b = flatbuffers.Builder(size)
    table = write(b, payload)
    src = b.CreateString(source)
    _Envelope.Start(b)
    _Envelope.AddSeq(b, seq)
    _Envelope.AddTNs(b, t_ns)
    _Envelope.AddClock(b, _index(CLOCK_SOURCES, clock, "clock"))
    _Envelope.AddSource(b, src)
    _Envelope.AddPayloadType(b, kind)
    _Envelope.AddPayload(b, table)
    b.Finish(_Envelope.End(b), file_identifier=FILE_IDENTIFIER)
    return bytes(b.Output())


def encode_control_request(seq: int, t_ns: int, source: str, request_id: int, command: str, argument: str = "") -> bytes:
    """A ControlRequest Envelope, for the daemon's control socket."""
    return encode(ControlRequest(request_id, command, argument), seq, t_ns, source)
