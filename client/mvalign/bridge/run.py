"""The bridge loop shared by every source: open the source (and again after it goes away),
map each sample to a MocapFrame, publish it, count what happened, and say so at the end.

A source gives its channels and nominal rate when opened, then samples: values, the source's
timestamp [s, its clock] and that moment on this host's CLOCK_MONOTONIC [ns] (its clock model).
Each frame goes out stamped with its publish time, carrying in latency_s how long after its
sample that was, so that stamp - latency is the sample's host time (what mvalignd's sync box
clock matches mocap frames by). The marker names go with the first frame after the source opens
and then once a second (the schema lets them be sent only when they change; once a second, a
subscriber that joins late or a recording read from the middle learns them soon): strings in
every frame were most of the bridge's CPU."""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Callable, Optional, Protocol

import numpy as np

from mvalign.bridge.frames import FrameMapper, FrameNumbers, SourceNumbers
from mvalign.bridge.points import Channel, LayoutError, point_layout
from mvalign.publisher import Publisher


NAMES_EVERY_S = 1.0


class SourceGone(Exception):
    """The source is not there (yet, or any more): wait for it."""


@dataclass
class Sample:
    values: np.ndarray
    source_t_s: float      # the source's timestamp, its clock [s]
    host_t_ns: int         # the same moment on this host's CLOCK_MONOTONIC [ns]
    frame_number: Optional[int] = None  # the source's own (QTM's, NatNet's); None: numbered from the timestamps
    timecode: tuple = (0, 0, 0, 0, 0)   # SMPTE (hours, minutes, seconds, frames, subframe) where the source has one


class Source(Protocol):
    name: str
    # optional: default_joints, {joint: point} the source knows better than the joint aliases
    # (the user's --joints win over it)

    def open(self) -> tuple:  # (channels: list[Channel], nominal rate [Hz]); raises SourceGone
        ...

    def pull(self, timeout_s: float) -> list:  # [Sample]; raises SourceGone
        ...

    def close(self) -> None:
        ...


@dataclass
class BridgeOptions:
    publish: str
    source_name: str = "bridge0"
    joints: Optional[dict] = None          # canonical joint -> point name (--joints)
    unit: Optional[str] = None             # overrides the channels' units
    rate_hz: Optional[float] = None        # overrides the nominal rate
    seconds: float = 0                     # stop after (0: until stopped)
    frames: int = 0                        # stop after this many frames (0: no limit)
    lost_exit_s: float = 0                 # exit non-zero when the source is gone this long (0: wait)
    zero_is_occluded: bool = True


def parse_joint_map(text: str) -> dict:
    """'r_shoulder=RSJC,l_shoulder=LSJC' -> {joint: point}."""
    out = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        joint, sep, point = item.partition("=")
        if not sep or not joint.strip() or not point.strip():
            raise ValueError(f"--joints: '{item}' is not joint=point")
        out[joint.strip()] = point.strip()
    return out


def run_bridge(source: Source, o: BridgeOptions, log: Callable[[str], None] = print, stop: Callable[[], bool] = lambda: False) -> dict:
    """Runs until `o.seconds`, `o.frames`, `stop()` or a source gone for `o.lost_exit_s`; returns
    the summary (`exit_code` 1 when it gave up on the source, 2 when the stream cannot be used)."""
    counts = {"stream": source.name, "published": 0, "dropped_by_publisher": 0, "frames_skipped": 0, "source_restarts": 0,
              "losses": 0, "opens": 0, "bad_samples": 0, "exit_code": 0}
    latencies_ms: list = []
    numbers: Optional[FrameNumbers] = None
    own_numbers = SourceNumbers()
    mapper: Optional[FrameMapper] = None
    rate = 0.0
    started, cpu0 = time.monotonic(), time.process_time()
    gone_since: Optional[float] = started
    last_problem = ""
    names_sent_at = -1e9  # when the marker names last went out [s, monotonic]
    with Publisher(o.publish, o.source_name) as pub:
        while not stop():
            now = time.monotonic()
            if (o.seconds and now - started >= o.seconds) or (o.frames and counts["published"] >= o.frames):
                break
            if mapper is None:
                try:
                    channels, nominal = source.open()
                    layout = point_layout(channels, source.name, o.unit)
                    joints = {**getattr(source, "default_joints", {}), **(o.joints or {})}
                    mapper = FrameMapper(layout, source.name, joints, o.zero_is_occluded)
                except SourceGone as e:
                    if str(e) != last_problem:
                        log(f"mvalign-client bridge: {e} (waiting for it)")
                    last_problem = str(e)
                    if o.lost_exit_s and now - gone_since >= o.lost_exit_s:
                        log(f"mvalign-client bridge: {source.name}: gone for {o.lost_exit_s:.0f} s: giving up")
                        counts["exit_code"] = 1
                        break
                    time.sleep(0.2)
                    continue
                except (LayoutError, ValueError) as e:
                    log(f"mvalign-client bridge: {e}")
                    counts["exit_code"] = 2
                    break
                rate = o.rate_hz or nominal
                if numbers is None or abs(numbers.rate_hz - rate) > 1e-9:
                    try:
                        numbers = FrameNumbers(rate)
                    except ValueError as e:
                        log(f"mvalign-client bridge: {source.name}: {e}")
                        counts["exit_code"] = 2
                        break
                counts["opens"] += 1
                gone_since, last_problem, names_sent_at = None, "", -1e9
                joints_said = ("from its Plug-in-Gait markers, in mvalignd" if mapper.plugin_gait else
                               f"{14 - len(mapper.missing_joints)}/14" + (f" (none for {', '.join(mapper.missing_joints)})" if mapper.missing_joints else ""))
                log(f"mvalign-client bridge: {source.name}: {len(layout.names)} points at {rate:g} Hz, joints {joints_said}"
                    + f", {len(mapper.marker_names)} markers" + (f"; channels ignored: {', '.join(layout.unused[:6])}" if layout.unused else ""))
            try:
                samples = source.pull(0.1)
            except SourceGone as e:
                counts["losses"] += 1
                log(f"mvalign-client bridge: {source.name}: lost ({e}); waiting for it to come back")
                source.close()
                mapper, gone_since = None, time.monotonic()
                continue
            for s in samples:
                n = numbers.next(s.source_t_s) if s.frame_number is None else own_numbers.next(s.frame_number)
                t = time.monotonic_ns()
                try:
                    frame = mapper.frame(s.values, n, rate, int(round(s.source_t_s * 1e9)), (t - s.host_t_ns) * 1e-9, s.frame_number or 0,
                                         s.timecode)
                except ValueError as e:
                    counts["bad_samples"] += 1
                    if counts["bad_samples"] <= 3:
                        log(f"mvalign-client bridge: {e}")
                    continue
                if t * 1e-9 - names_sent_at < NAMES_EVERY_S:
                    frame.marker_names = []
                else:
                    names_sent_at = t * 1e-9
                if pub.publish(frame, t_ns=t):
                    counts["published"] += 1
                    latencies_ms.append((t - s.host_t_ns) * 1e-6)
                else:
                    counts["dropped_by_publisher"] += 1
        source.close()
    wall = time.monotonic() - started
    counts["frames_skipped"] = (numbers.skipped if numbers else 0) + own_numbers.skipped
    counts["source_restarts"] = (numbers.restarts if numbers else 0) + own_numbers.restarts
    counts.update(getattr(source, "counters", lambda: {})())
    if latencies_ms:
        counts["latency_ms_p50"] = round(float(np.percentile(latencies_ms, 50)), 3)
        counts["latency_ms_p99"] = round(float(np.percentile(latencies_ms, 99)), 3)
    counts["cpu_percent"] = round(100 * (time.process_time() - cpu0) / wall, 2) if wall > 0 else 0.0
    counts["seconds"] = round(wall, 2)
    return counts
