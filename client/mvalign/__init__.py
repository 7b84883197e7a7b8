"""Python client for mvalign: the wire protocol as typed objects with numpy arrays, live
subscribers and control (mvalign.live, mvalign.aio), recordings and align outputs as one result
table (mvalign.results, mvalign.recording), plots and the dashboard."""

from mvalign.errors import MvalignError
from mvalign.joints import JOINT_NAMES, JOINT_COUNT, BONES
from mvalign.messages import (
    AlignmentResult,
    ControlReply,
    ControlRequest,
    DecodeError,
    Header,
    Heartbeat,
    KeypointFrame,
    Message,
    MocapFrame,
    Status,
    SyncEvent,
    TruthFrame,
    VideoFrame,
    decode,
)
from mvalign.encoders import encode, encode_control_request, topic_of
from mvalign import topics
from mvalign.live import ControlClient, CurveKeys, DaemonError, Endpoints, StreamHealth, Subscriber
from mvalign.results import ResultTable, open_results, read_alignment
from mvalign.recording import Recording, RecordingWriter

__all__ = [
    "MvalignError", "JOINT_NAMES", "JOINT_COUNT", "BONES", "AlignmentResult", "ControlReply", "ControlRequest",
    "DecodeError", "Header", "Heartbeat", "KeypointFrame", "Message", "MocapFrame", "Status",
    "SyncEvent", "TruthFrame", "VideoFrame", "decode", "encode", "encode_control_request", "topic_of", "topics",
    "ControlClient", "CurveKeys", "DaemonError", "Endpoints", "StreamHealth", "Subscriber",
    "ResultTable", "open_results", "read_alignment", "Recording", "RecordingWriter",
]
__version__ = "0.1.0"
