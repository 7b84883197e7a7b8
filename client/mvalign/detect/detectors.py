"""The detector interface and MediaPipe Pose behind it. A Detector turns one BGR image into the
persons it sees, each a (14, 3) array of x [px], y [px], confidence in canonical joint order.
Another detector (an ONNX model through OpenCV DNN, a replay of OpenPose JSON) plugs in by
implementing `detect`."""

from __future__ import annotations

from typing import List, Protocol

import numpy as np

from mvalign.detect.multi_person import Box, MultiPersonPose, canonical, run_on
from mvalign.errors import MvalignError

MEDIAPIPE_VERSION = "0.10.21"


class DetectorError(MvalignError, RuntimeError):
    """The detector cannot run (not installed, a model missing)."""


class Detector(Protocol):
    name: str   # e.g. "mediapipe-pose-0.10.21-full": goes into every KeypointFrame
    person_ids: List[int]  # after detect: the id of each person it returned (a track's, kept while seen)

    def detect(self, image_bgr: np.ndarray) -> List[np.ndarray]:
        ...


def _mediapipe():
    try:
        import mediapipe as mp
    except ImportError as e:
        raise DetectorError("MediaPipe is not installed: pip install './client[detect]'") from e
    if getattr(mp, "__version__", "") != MEDIAPIPE_VERSION or not hasattr(mp, "solutions"):
        raise DetectorError(f"MediaPipe {getattr(mp, '__version__', '?')} found; mvalign uses {MEDIAPIPE_VERSION}, "
                            "whose wheel carries the pose models (later ones download them)")
    return mp


class MediaPipeModel:
    """MediaPipe Pose (BlazePose, the landmark model `full`, the one its wheel carries) on RGB
    images: 33 landmarks normalised to the image, or None. `video`: it tracks its person from
    frame to frame (and smooths); else every image is looked at afresh."""

    def __init__(self, video: bool = True, min_confidence: float = 0.5):
        mp = _mediapipe()
        self._pose = mp.solutions.pose.Pose(static_image_mode=not video, model_complexity=1, smooth_landmarks=video,
                                            min_detection_confidence=min_confidence, min_tracking_confidence=min_confidence)

    def __call__(self, rgb: np.ndarray):
        result = self._pose.process(rgb)
        if not result.pose_landmarks:
            return None
        return np.array([(p.x, p.y, p.visibility) for p in result.pose_landmarks.landmark], np.float32)

    def close(self) -> None:
        self._pose.close()


class MediaPipePose:
    """One person: MediaPipe Pose on the whole picture, tracking its person from frame to frame.
    Several people: make_detector(persons=N), a MultiPersonPose over the same model."""

    def __init__(self, video: bool = True, min_confidence: float = 0.5):
        self.name = f"mediapipe-pose-{MEDIAPIPE_VERSION}-full"
        self.person_ids = [0]
        self._model = MediaPipeModel(video, min_confidence)

    def detect(self, image_bgr: np.ndarray) -> List[np.ndarray]:
        h, w = image_bgr.shape[:2]
        points = run_on(self._model, np.ascontiguousarray(image_bgr[:, :, ::-1]), Box(0, 0, w, h))
        return [] if points is None else [canonical(points, w, h)]

    def close(self) -> None:
        self._model.close()


def make_detector(name: str = "mediapipe", video: bool = True, persons: int = 1) -> Detector:
    """`persons` > 1: up to that many people, each with an id of its own (multi_person.py)."""
    if name != "mediapipe":
        raise DetectorError(f"unknown detector {name!r} (mediapipe)")
    if persons < 1:
        raise DetectorError(f"persons must be >= 1, not {persons}")
    if persons == 1:
        return MediaPipePose(video=video)
    _mediapipe()  # say now if it cannot run
    return MultiPersonPose(lambda tracking: MediaPipeModel(video=tracking), max_persons=persons,
                           name=f"mediapipe-pose-{MEDIAPIPE_VERSION}-full-multi{persons}")
