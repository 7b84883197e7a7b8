"""Lab Streaming Layer in: an LSL stream of 3D positions, found by name (pip install
'./client[lsl]': pylsl, whose wheel carries liblsl).

Channels come from the stream's description (<channels><channel><label>, <unit>, <type>), as the
LSL apps of Qualisys, OptiTrack and Vicon write it. A sample's LSL timestamp is on the sender's
clock (liblsl's local_clock); the inlet's time correction, refreshed every 2 s, puts it on ours,
which on Linux is CLOCK_MONOTONIC: the MocapFrame keeps the sender's time as device_t_ns and goes
out with its latency from that moment."""

from __future__ import annotations

import time

import numpy as np

from mvalign.bridge.points import Channel, LayoutError
from mvalign.bridge.run import Sample, SourceGone

_CORRECTION_EVERY_S = 2.0


def _pylsl():
    try:
        import pylsl
    except ImportError as e:  # pragma: no cover - the extra is not installed
        raise SourceGone(f"pylsl is not installed (pip install './client[lsl]'): {e}") from None
    return pylsl


def _errors(pylsl):
    util = getattr(pylsl, "util", pylsl)
    return getattr(pylsl, "LostError", None) or util.LostError, getattr(pylsl, "TimeoutError", None) or util.TimeoutError


def channels_of(info) -> list:
    """The channels an LSL StreamInfo (with its description) declares; unlabelled ones for the
    rest of channel_count, so that a description shorter than the stream is caught by name."""
    out = []
    ch = info.desc().child("channels").child("channel")
    while not ch.empty() and len(out) < info.channel_count():
        out.append(Channel(ch.child_value("label"), ch.child_value("unit"), ch.child_value("type")))
        ch = ch.next_sibling("channel")
    out += [Channel("") for _ in range(info.channel_count() - len(out))]
    return out


class LslSource:
    def __init__(self, stream: str, resolve_timeout_s: float = 1.0):
        self.name = stream
        self.resolve_timeout_s = resolve_timeout_s
        self._inlet = None
        self._correction_s = 0.0
        self._corrected_at = 0.0

    def open(self) -> tuple:
        pylsl = _pylsl()
        found = pylsl.resolve_byprop("name", self.name, minimum=1, timeout=self.resolve_timeout_s)
        if not found:
            raise SourceGone(f"no LSL stream named '{self.name}'")
        lost_error, timeout_error = _errors(pylsl)
        try:
            inlet = pylsl.StreamInlet(found[0], max_buflen=30, recover=False)
            info = inlet.info(timeout=5.0)
            if info.channel_format() not in (pylsl.cf_float32, pylsl.cf_double64):
                raise LayoutError(f"stream '{self.name}': channel format {info.channel_format()} is not float32 or double64 positions")
            inlet.open_stream(timeout=5.0)
            self._correction_s = inlet.time_correction(timeout=2.0)
        except timeout_error as e:
            raise SourceGone(f"stream '{self.name}' found but not answering ({e})") from None
        except lost_error:  # the resolver still knew an outlet that has just gone
            raise SourceGone(f"stream '{self.name}' went away as it was opened") from None
        self._inlet, self._corrected_at = inlet, time.monotonic()
        return channels_of(info), info.nominal_srate()

    def pull(self, timeout_s: float) -> list:
        pylsl = _pylsl()
        lost_error, timeout_error = _errors(pylsl)
        try:
            # One sample as soon as it comes, then what else is waiting (a chunk pull with a
            # timeout would wait for the whole chunk: tens of ms of latency).
            first, t = self._inlet.pull_sample(timeout=timeout_s)
            values, stamps = ([first], [t]) if first is not None else ([], [])
            if first is not None:
                more, more_t = self._inlet.pull_chunk(timeout=0.0, max_samples=1024)
                values += more
                stamps += more_t
            if time.monotonic() - self._corrected_at > _CORRECTION_EVERY_S:
                try:
                    self._correction_s = self._inlet.time_correction(timeout=0.5)
                except timeout_error:
                    pass  # keep the last one: the sender is slow to answer, not gone
                self._corrected_at = time.monotonic()
        except lost_error as e:
            raise SourceGone(str(e) or "the outlet went away") from None
        return [Sample(np.asarray(v, np.float64), float(t), int(round((t + self._correction_s) * 1e9))) for v, t in zip(values, stamps)]

    def close(self) -> None:
        if self._inlet is not None:
            try:
                self._inlet.close_stream()
            except Exception:  # noqa: BLE001 - closing a stream that is already gone
                pass
            self._inlet = None
