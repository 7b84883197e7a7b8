"""The detector interface and MediaPipe Pose behind it. A Detector turns one BGR image into the
persons it sees, each a (14, 3) array of x [px], y [px], confidence in canonical joint order.
Another detector (an ONNX model through OpenCV DNN, a replay of OpenPose JSON) plugs in by
implementing `detect`."""

from __future__ import annotations

from typing import List, Protocol

import numpy as np

from mvalign.errors import MvalignError
from mvalign.layouts import to_canonical

MEDIAPIPE_VERSION = "0.10.21"


class DetectorError(MvalignError, RuntimeError):
    """The detector cannot run (not installed, a model missing)."""


class Detector(Protocol):
    name: str   # e.g. "mediapipe-pose-0.10.21-full": goes into every KeypointFrame

    def detect(self, image_bgr: np.ndarray) -> List[np.ndarray]:
        ...


class MediaPipePose:
    """MediaPipe Pose (BlazePose, the landmark model `full`, the one its wheel carries), tracking
    one person from frame to frame. Several people: MediaPipe's legacy Pose sees one; the newer
    PoseLandmarker that sees several needs a model file downloaded at run time."""

    def __init__(self, video: bool = True, min_confidence: float = 0.5):
        try:
            import mediapipe as mp
        except ImportError as e:
            raise DetectorError("MediaPipe is not installed: pip install './client[detect]'") from e
        if getattr(mp, "__version__", "") != MEDIAPIPE_VERSION or not hasattr(mp, "solutions"):
            raise DetectorError(f"MediaPipe {getattr(mp, '__version__', '?')} found; mvalign uses {MEDIAPIPE_VERSION}, "
                                "whose wheel carries the pose models (later ones download them)")
        self.name = f"mediapipe-pose-{MEDIAPIPE_VERSION}-full"
        self._pose = mp.solutions.pose.Pose(static_image_mode=not video, model_complexity=1, smooth_landmarks=video,
                                            min_detection_confidence=min_confidence, min_tracking_confidence=min_confidence)

    def detect(self, image_bgr: np.ndarray) -> List[np.ndarray]:
        import cv2
        h, w = image_bgr.shape[:2]
        result = self._pose.process(cv2.cvtColor(image_bgr, cv2.COLOR_BGR2RGB))
        if not result.pose_landmarks:
            return []
        points = np.array([(p.x * w, p.y * h, p.visibility) for p in result.pose_landmarks.landmark], np.float32)
        # A landmark outside the image is MediaPipe's guess: not a detection.
        outside = (points[:, 0] < 0) | (points[:, 0] >= w) | (points[:, 1] < 0) | (points[:, 1] >= h)
        points[outside, 2] = 0
        return [to_canonical(points, "mediapipe33")]

    def close(self) -> None:
        self._pose.close()


def make_detector(name: str = "mediapipe", video: bool = True) -> Detector:
    if name == "mediapipe":
        return MediaPipePose(video=video)
    raise DetectorError(f"unknown detector {name!r} (mediapipe)")
