"""The live sidecar: VideoFrames from mvalign-capture in, KeypointFrames to mvalignd out, each
with its frame's index and timestamps (the exposure start where the capture knew it). A frame the
detector has no time for is skipped (the newest waiting one is taken), unless `keep_all`: then
every frame is detected (a file played through the chain). Ends when the capture says it stopped."""

from __future__ import annotations

import time
from typing import Optional

import numpy as np
import zmq

from mvalign.detect.detectors import Detector
from mvalign.detect.frames import FrameError, to_bgr
from mvalign.detect.led import LedRegion, led_level
from mvalign.live import Subscriber
from mvalign.messages import KeypointFrame, Status, VideoFrame
from mvalign.publisher import Publisher


def keypoint_frame(frame: VideoFrame, persons: list, detector: str, led_level: float = -1.0,
                   person_ids: Optional[list] = None) -> KeypointFrame:
    """The detections of one frame, in the frame's full-size pixels (a downscaled preview is scaled
    back); `person_ids` the detector's ids of the persons (default 0, 1, ...)."""
    w, h = frame.full_size if frame.full_size[0] else (frame.width, frame.height)
    scale = np.array([w / frame.width, h / frame.height, 1.0], np.float32)
    kp = np.stack([p * scale for p in persons]) if persons else np.zeros((0, 14, 3), np.float32)
    t = frame.exposure_start_t_ns if frame.exposure_start_t_ns is not None else frame.arrival_t_ns
    clock = frame.clock if frame.exposure_start_t_ns is not None or frame.arrival_clock == "unknown" else frame.arrival_clock
    ids = list(person_ids) if person_ids is not None and len(person_ids) == len(kp) else list(range(len(kp)))
    return KeypointFrame(frame.index, t, clock, detector, frame.camera_id, (w, h), ids, kp, led_level)


def run_live(subscribe: str, publish: str, detector: Detector, keep_all: bool = False, source: str = "detect0",
             idle_exit_s: Optional[float] = None, max_frames: int = 0, log=print, led_region: Optional[LedRegion] = None) -> dict:
    """`led_region`: where the sync box's LED is in the picture; its brightness goes with each frame."""
    counts = {"received": 0, "detected_frames": 0, "published": 0, "skipped": 0, "bad_frames": 0}
    ctx = zmq.Context.instance()
    # A short receive queue: live, the newest frame is near; keeping all, the capture waits for us.
    with Subscriber(subscribe, latest_only=True, context=ctx) as sub, Publisher(publish, source, keep_all=keep_all, send_hwm=10000, context=ctx) as pub:
        if keep_all:
            pub.wait_for_subscriber(30.0)
        last = time.monotonic()
        while True:
            m = sub.receive(0.2)
            if m is None:
                if idle_exit_s is not None and time.monotonic() - last > idle_exit_s:
                    break
                continue
            last = time.monotonic()
            if isinstance(m.payload, Status):
                if m.payload.state == "stopped":
                    break
                continue
            if not isinstance(m.payload, VideoFrame):
                continue
            frame = m.payload
            counts["received"] += 1
            stopped = False
            if not keep_all:   # take the newest frame waiting: a slow detector skips, never lags
                while sub.socket.poll(0):
                    newer = sub.take(sub.socket.recv_multipart())
                    if newer is None:
                        continue
                    if isinstance(newer.payload, VideoFrame):
                        frame = newer.payload
                        counts["received"] += 1
                        counts["skipped"] += 1
                    elif isinstance(newer.payload, Status) and newer.payload.state == "stopped":
                        stopped = True
            try:
                image = to_bgr(frame)
            except FrameError as e:
                counts["bad_frames"] += 1
                log(f"mvalign-client detect: {e}")
                continue
            persons = detector.detect(image)
            counts["detected_frames"] += bool(persons)
            level = led_level(image, led_region, frame.full_size) if led_region else -1.0
            counts["published"] += pub.publish(keypoint_frame(frame, persons, detector.name, level, getattr(detector, "person_ids", None)))
            if stopped or (max_frames and counts["published"] >= max_frames):
                break
    return counts
