"""Python client for mvalign: the wire protocol as typed objects with numpy arrays."""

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
    encode_control_request,
)

__all__ = [
    "JOINT_NAMES", "JOINT_COUNT", "BONES", "AlignmentResult", "ControlReply", "ControlRequest",
    "DecodeError", "Header", "Heartbeat", "KeypointFrame", "Message", "MocapFrame", "Status",
    "SyncEvent", "TruthFrame", "VideoFrame", "decode", "encode_control_request",
]
__version__ = "0.1.0"
