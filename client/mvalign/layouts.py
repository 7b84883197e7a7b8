"""Detector point layouts mapped to the canonical joints (mvalign.JOINT_NAMES): each canonical
joint is one source point or the mean of two. The same tables as daemon/core/keypoint_layouts.cpp
(tests/test_detect.py holds them equal)."""

from __future__ import annotations

import numpy as np

from mvalign.joints import JOINT_COUNT

# Canonical order: r_shoulder r_elbow r_wrist l_shoulder l_elbow l_wrist
#                  r_hip r_knee r_ankle l_hip l_knee l_ankle head neck
LAYOUTS = {
    # MediaPipe / BlazePose 33 landmarks (head: the nose; neck: between the shoulders).
    "mediapipe33": (33, ((12,), (14,), (16,), (11,), (13,), (15,), (24,), (26,), (28,), (23,), (25,), (27,), (0,), (11, 12))),
    # OpenPose BODY_25B (COCO order first).
    "body25b": (25, ((6,), (8,), (10,), (5,), (7,), (9,), (12,), (14,), (16,), (11,), (13,), (15,), (0,), (5, 6))),
}


def to_canonical(points: np.ndarray, layout: str) -> np.ndarray:
    """(N, 3) x [px], y [px], confidence in the layout's order -> (14, 3) canonical; a joint
    whose source point is missing (confidence 0 or not finite) gets confidence 0."""
    count, sources = LAYOUTS[layout]
    points = np.asarray(points, np.float32)
    if points.shape != (count, 3):
        raise ValueError(f"{layout} has {count} points, got an array of shape {points.shape}")
    out = np.zeros((JOINT_COUNT, 3), np.float32)
    for j, src in enumerate(sources):
        p = points[list(src)]
        if (p[:, 2] > 0).all() and np.isfinite(p).all():
            out[j, :2] = p[:, :2].mean(axis=0)
            out[j, 2] = min(1.0, float(p[:, 2].min()))
    return out
