"""The topics of every stream, defined once for the Python side: the first frame of each
[topic, Envelope] message and the channel names of recordings. They mirror
daemon/io/transport/topics.hpp (tests/test_encoders.py holds the two lists equal)."""

MOCAP = "/mocap"
KEYPOINTS = "/keypoints"
VIDEO = "/video"
SYNC = "/sync"
TRUTH = "/truth"
RESULTS = "/results"
STATUS = "/status"
CONTROL = "/control"
PREVIEW = "/preview"   # the daemon's latest-only copy of the video

ALL = (MOCAP, KEYPOINTS, VIDEO, SYNC, TRUTH, RESULTS, STATUS, CONTROL, PREVIEW)
