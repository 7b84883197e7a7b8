"""A video file to our keypoints CSV (frames from 0, the canonical joints, the file's frame rate),
which `mvalign align --keypoints` reads: a plain video goes to an alignment in two commands. The
CSV appears whole or not at all (written beside, then renamed)."""

from __future__ import annotations

import os
import pathlib
import sys
import time
from typing import Optional

import numpy as np

from mvalign.detect.detectors import Detector
from mvalign.errors import MvalignError
from mvalign.joints import JOINT_NAMES


class VideoError(MvalignError, OSError):
    """A video that cannot be read."""


def csv_header(rate_hz: float, detector: str, source: str) -> str:
    cols = ",".join(f"{j}_{c}" for j in JOINT_NAMES for c in ("x", "y", "c"))
    return f"# rate_hz: {rate_hz:.6g}\n# detector: {detector}\n# source: {source}\nframe,{cols}\n"


def csv_row(frame: int, joints: Optional[np.ndarray]) -> str:
    if joints is None:
        return f"{frame}" + ",,," * len(JOINT_NAMES) + "\n"
    cells = []
    for x, y, c in joints:
        cells.append(f"{x:.2f},{y:.2f},{c:.3f}" if c > 0 else ",,0")
    return f"{frame}," + ",".join(cells) + "\n"


class Progress:
    """One line on stderr, redrawn: frames done of the total, frames per second, time left."""

    def __init__(self, what: str, total: int, out=sys.stderr):
        self.what, self.total, self.out, self.start, self.last = what, total, out, time.monotonic(), 0.0

    def update(self, done: int, final: bool = False) -> None:
        now = time.monotonic()
        if not final and now - self.last < 0.25:
            return
        self.last = now
        fps = done / max(now - self.start, 1e-9)
        if self.total > 0:
            bar = "#" * int(30 * done / self.total)
            left = (self.total - done) / fps if fps > 0 else 0
            line = f"\r{self.what} [{bar:<30}] {done}/{self.total} frames, {fps:.1f} fps, {left:.0f} s left"
        else:
            line = f"\r{self.what}: {done} frames, {fps:.1f} fps"
        self.out.write(line + ("\n" if final else ""))
        self.out.flush()


def detect_file(video: pathlib.Path, out_dir: pathlib.Path, detector: Detector, progress: bool = True) -> dict:
    """Detects every frame of `video` into out_dir/keypoints.csv; returns a summary."""
    import cv2
    video = pathlib.Path(video)
    if not video.is_file():
        raise VideoError(f"{video}: no such file")
    cap = cv2.VideoCapture(str(video))
    ok, image = cap.read() if cap.isOpened() else (False, None)
    if not ok:
        raise VideoError(f"{video}: not a video OpenCV can read (no first frame)")
    rate = cap.get(cv2.CAP_PROP_FPS)
    if not rate or rate <= 0:
        raise VideoError(f"{video}: the file states no frame rate")
    total = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / "keypoints.csv"
    partial = out_dir / ".keypoints.csv.partial"
    bar = Progress(f"detect {video.name}", total) if progress else None
    frames = detected = 0
    try:
        with open(partial, "w") as f:
            f.write(csv_header(rate, detector.name, video.name))
            while ok:
                persons = detector.detect(image)
                f.write(csv_row(frames, persons[0] if persons else None))
                detected += bool(persons)
                frames += 1
                if bar:
                    bar.update(frames)
                ok, image = cap.read()
        os.replace(partial, target)
    finally:
        if partial.exists():
            partial.unlink()
    if bar:
        bar.update(frames, final=True)
    return {"video": str(video), "keypoints": str(target), "frames": frames, "detected": detected, "rate_hz": rate, "detector": detector.name}
