"""Detector frames per second on one core (`taskset -c 0 .venv/bin/python tests/bench/detect_bench.py VIDEO`):
MediaPipe Pose on the first N frames of a video, at its own size and downscaled to 1080p and 720p
(16:9 height), frames decoded beforehand so that only detection is timed."""

import argparse
import sys
import time

import cv2

from mvalign.detect.detectors import MediaPipePose


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("video")
    ap.add_argument("--frames", type=int, default=300)
    a = ap.parse_args()
    cap = cv2.VideoCapture(a.video)
    frames = []
    while len(frames) < a.frames:
        ok, image = cap.read()
        if not ok:
            break
        frames.append(image)
    if not frames:
        print(f"{a.video}: no frames", file=sys.stderr)
        return 1
    h, w = frames[0].shape[:2]
    for label, height in (("1080p", 1080), ("720p", 720)):
        scale = height / min(h, w)
        sized = [cv2.resize(f, (round(w * scale), round(h * scale)), interpolation=cv2.INTER_AREA) for f in frames]
        detector = MediaPipePose(video=True)
        detector.detect(sized[0])   # the first frame loads the models
        t0 = time.perf_counter()
        found = sum(bool(detector.detect(f)) for f in sized[1:])
        dt = time.perf_counter() - t0
        detector.close()
        print(f"{label} ({sized[0].shape[1]}x{sized[0].shape[0]}): {(len(sized) - 1) / dt:.1f} frames/s, "
              f"{1e3 * dt / (len(sized) - 1):.1f} ms a frame, a person in {found}/{len(sized) - 1}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
