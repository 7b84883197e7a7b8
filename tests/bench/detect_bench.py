"""Detector frames per second on one core (`taskset -c 0 .venv/bin/python tests/bench/detect_bench.py VIDEO`):
MediaPipe Pose on the first N frames of a video, at its own size and downscaled to 1080p and 720p
(16:9 height), frames decoded beforehand so that only detection is timed. `--persons N`: N copies
of each frame side by side (every other one mirrored), N people, through the multi-person
detector (make_detector(persons=N)) and, in the same run, the one-person detector on them."""

import argparse
import sys
import time

import cv2

import numpy as np

from mvalign.detect.detectors import make_detector


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("video")
    ap.add_argument("--frames", type=int, default=300)
    ap.add_argument("--persons", type=int, default=1, help="people side by side in each frame")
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
        if a.persons > 1:
            sized = [np.hstack([f if i % 2 == 0 else cv2.flip(f, 1) for i in range(a.persons)]) for f in sized]
        for persons in sorted({1, a.persons}):
            detector = make_detector(persons=persons)
            detector.detect(sized[0])   # the first frame loads the models
            t0 = time.perf_counter()
            found = [len(detector.detect(f)) for f in sized[1:]]
            dt = time.perf_counter() - t0
            detector.close()
            print(f"{label} ({sized[0].shape[1]}x{sized[0].shape[0]}), {detector.name}: {(len(sized) - 1) / dt:.1f} frames/s, "
                  f"{1e3 * dt / (len(sized) - 1):.1f} ms a frame, persons found per frame {np.bincount(found).tolist()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
