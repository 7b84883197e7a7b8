"""A stream's samples as MocapFrames: points that name a joint (by the joint aliases, or the
user's --joints) become the frame's joints, every other point a labelled marker (a stream of
Plug-in-Gait markers alone goes as markers: mvalignd computes their joint centres); NaN (and, by
default, exactly 0, 0, 0, which optical systems send for a marker they lost) is occluded.
Frame numbers come from the timestamps at the stream's nominal rate."""

from __future__ import annotations

import numpy as np

from mvalign.bridge.points import PointLayout
from mvalign.joints import JOINT_COUNT, JOINT_NAMES, assign_joints, has_plugin_gait_markers
from mvalign.messages import MocapFrame


class FrameNumbers:
    """A sample's number is the previous one plus the periods (at least one) from the previous
    frame's *expected* time, which follows the samples slowly (a first-order loop): timestamp
    jitter up to nearly half a period is absorbed (sample to sample it would be twice that), a gap
    skips the frames it lost (counted), and a rate a little off the nominal one is followed
    instead of drifting the numbering. A timestamp that goes back (the source restarted on
    another clock) continues at +1 and counts a restart."""

    FOLLOW = 0.05  # of each sample's departure from its expected time taken into the expectation

    def __init__(self, rate_hz: float):
        if not rate_hz > 0:
            raise ValueError("the stream's rate is unknown (nominal rate 0): give --rate HZ")
        self.rate_hz = rate_hz
        self.expected_t_s = None  # the current frame's time, de-jittered [s]
        self.number = -1
        self.skipped = 0
        self.restarts = 0

    def next(self, t_s: float) -> int:
        period = 1.0 / self.rate_hz
        if self.expected_t_s is None or t_s <= self.expected_t_s - 0.5 * period:
            self.restarts += self.expected_t_s is not None
            self.number += 1
            self.expected_t_s = t_s
            return self.number
        steps = max(1, int(round((t_s - self.expected_t_s) * self.rate_hz)))
        self.skipped += steps - 1
        self.number += steps
        predicted = self.expected_t_s + steps * period
        self.expected_t_s = predicted + self.FOLLOW * (t_s - predicted)
        return self.number


class SourceNumbers:
    """The source's own frame numbers (QTM's), kept increasing for mvalignd: a number that goes
    back (a new measurement started) continues at +1 and counts a restart; a jump forward is
    frames the source lost (counted)."""

    def __init__(self):
        self.offset = 0
        self.last = None
        self.skipped = 0
        self.restarts = 0

    def next(self, source_number: int) -> int:
        n = source_number + self.offset
        if self.last is not None:
            if n <= self.last:
                self.restarts += 1
                self.offset += self.last + 1 - n
                n = self.last + 1
            else:
                self.skipped += n - self.last - 1
        self.last = n
        return n


class FrameMapper:
    def __init__(self, layout: PointLayout, stream: str, overrides: dict | None = None, zero_is_occluded: bool = True):
        self.layout, self.stream, self.zero_is_occluded = layout, stream, zero_is_occluded
        joint_of = assign_joints(layout.names, overrides)
        # Plug-in-Gait markers alone: mvalignd computes the joint centres (as from a C3D file)
        self.plugin_gait = not joint_of and has_plugin_gait_markers(layout.names)
        if not joint_of and not self.plugin_gait:
            raise ValueError(f"stream '{stream}': none of its points is a joint ({', '.join(layout.names[:10])}"
                             f"{' ...' if len(layout.names) > 10 else ''}): name them with --joints joint=point,...")
        self.joint_points = np.array([joint_of.get(j, -1) for j in JOINT_NAMES], np.int64)
        used = set(joint_of.values())
        self.marker_points = np.array([i for i in range(len(layout.names)) if i not in used], np.int64)
        self.marker_names = [layout.names[i] for i in self.marker_points]
        self.missing_joints = [j for j in JOINT_NAMES if j not in joint_of]

    def frame(self, sample, frame_number: int, rate_hz: float, device_t_ns: int, latency_s: float, hardware_frame_number: int = 0,
              timecode: tuple = (0, 0, 0, 0, 0)) -> MocapFrame:
        sample = np.asarray(sample)
        if sample.shape != (self.layout.channel_count,):
            raise ValueError(f"stream '{self.stream}': a sample of {sample.size} channels, the stream has {self.layout.channel_count}")
        p = self.layout.positions_m(sample)
        lost = ~np.isfinite(p).all(axis=1)
        if self.zero_is_occluded:
            lost |= (p == 0).all(axis=1)
        p = np.where(lost[:, None], 0.0, p)
        has = self.joint_points >= 0
        joints = np.zeros((JOINT_COUNT, 3), np.float32)
        joints[has] = p[self.joint_points[has]]
        occluded = np.ones(JOINT_COUNT, bool)
        occluded[has] = lost[self.joint_points[has]]
        m = self.marker_points
        return MocapFrame(frame_number, rate_hz, tuple(timecode), device_t_ns, latency_s, hardware_frame_number, self.stream, joints, occluded,
                          p[m].astype(np.float32), self.layout.residuals_m(sample)[m].astype(np.float32), lost[m], list(self.marker_names))
