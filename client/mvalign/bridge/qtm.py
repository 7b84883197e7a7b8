"""Qualisys Track Manager in: the QTM real-time protocol through Qualisys' own Python SDK
(pip install './client[qtm]': qtm-rt), labelled 3D markers with their residuals, QTM's
skeletons (their segments in world coordinates) and its timecode.

The labels, the skeletons' segments and the capture rate come from QTM's parameters (General,
3D, Skeleton, flat or nested as QTM versions write them); a segment is a point at its origin,
the joint at its proximal end ("Skeleton:LeftArm" is the left shoulder, as the joint aliases
have it). Each frame carries QTM's frame number (kept increasing across a new measurement:
mvalign's frame_number, QTM's as hardware_frame_number), its timestamp (microseconds on QTM's
clock: device_t_ns), its SMPTE timecode where QTM has one, and the 3D component's drop and
out-of-sync rates (the largest seen is in the summary). QTM gives no latency: a frame's host
time is its arrival. Positions are in millimetres, as QTM streams them; an unidentified labelled
marker or an untracked segment comes as NaN (occluded). QTM's 6DOF rigid bodies are props, not
the performer: not read."""

from __future__ import annotations

import asyncio
import queue
import threading
import time
import xml.etree.ElementTree as ET

import numpy as np

from mvalign.bridge.points import Channel
from mvalign.bridge.run import Sample, SourceGone


def _qtm_rt():
    try:
        import qtm_rt
    except ImportError as e:  # pragma: no cover - the extra is not installed
        raise SourceGone(f"qtm-rt is not installed (pip install './client[qtm]'): {e}") from None
    return qtm_rt


SMPTE = 0  # QTM's timecode types: 0 SMPTE, 1 IRIG, 2 camera time


def parameters_of(xml: bytes | str, where: str) -> tuple:
    """(marker labels, frequency [Hz], skeletons: [(name, [(segment id, segment name)])]) from
    QTM's General, 3D and Skeleton parameters."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as e:
        raise SourceGone(f"{where}: its parameters are not XML ({e})") from None
    frequency = root.findtext(".//General/Frequency")
    labels = [(e.text or "").strip() for e in root.findall(".//The_3D/Label/Name")]
    if frequency is None:
        raise SourceGone(f"{where}: its parameters have no General/Frequency")
    skeletons = []
    for sk in root.iter("Skeleton"):
        try:
            segments = [(int(seg.get("ID")), seg.get("Name") or f"segment{seg.get('ID')}") for seg in sk.iter("Segment")]
        except (TypeError, ValueError):
            raise SourceGone(f"{where}: skeleton '{sk.get('Name')}' has a segment without a numeric ID") from None
        if segments:
            skeletons.append((sk.get("Name") or f"skeleton{len(skeletons)}", segments))
    return labels, float(frequency), skeletons


def smpte_of(timecodes) -> tuple:
    """(hours, minutes, seconds, frames, 0) from the first SMPTE entry of QTM's timecode
    component (its low word: hours 5 bits, minutes 6, seconds 6, frame 5)."""
    for t in timecodes or ():
        if t.type == SMPTE:
            return (t.lo & 0x1F, (t.lo >> 5) & 0x3F, (t.lo >> 11) & 0x3F, (t.lo >> 17) & 0x1F, 0)
    return (0, 0, 0, 0, 0)


class QtmSource:
    def __init__(self, host: str, port: int = 22223, version: str = "1.25", timeout_s: float = 5.0):
        self.name = f"qtm:{host}:{port}"
        self.host, self.port, self.version, self.timeout_s = host, port, version, timeout_s
        self._loop = asyncio.new_event_loop()
        threading.Thread(target=self._loop.run_forever, daemon=True).start()
        self._samples: queue.Queue = queue.Queue()
        self._connection = None
        self._gone = ""
        self._markers = 0
        self._segments: list = []   # (skeleton index, segment id) of each segment point
        self.drop_rate_max = self.out_of_sync_rate_max = 0

    def _run(self, coroutine, timeout_s: float):
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(timeout_s)

    def open(self) -> tuple:
        qtm_rt = _qtm_rt()
        self._gone = ""
        try:
            return self._run(self._open(qtm_rt), 3 * self.timeout_s)
        except (asyncio.TimeoutError, TimeoutError, qtm_rt.QRTCommandException) as e:
            self.close()
            raise SourceGone(f"{self.name}: {type(e).__name__} {e}".strip()) from None

    async def _open(self, qtm_rt) -> tuple:
        self._connection = await qtm_rt.connect(self.host, self.port, version=self.version, on_disconnect=self._on_disconnect,
                                                timeout=self.timeout_s)
        if self._connection is None:
            raise SourceGone(f"no QTM answering at {self.name}")
        try:
            xml = await self._connection.get_parameters(parameters=["general", "3d", "skeleton"])
        except qtm_rt.QRTCommandException:  # a QTM before skeletons
            xml = await self._connection.get_parameters(parameters=["general", "3d"])
        labels, frequency, skeletons = parameters_of(xml, self.name)
        self._markers = len(labels)
        self._segments = [(i, sid) for i, (_, segments) in enumerate(skeletons) for sid, _ in segments]
        channels = [Channel(f"{label}_{a}", "mm") for label in labels for a in ("X", "Y", "Z", "Residual")]
        channels += [Channel(f"{name}:{segment}_{a}", "mm") for name, segments in skeletons for _, segment in segments for a in "XYZ"]
        components = ["3dres"] + (["skeleton:global"] if skeletons else [])
        try:
            await self._connection.stream_frames(components=components + ["timecode"], on_packet=self._on_packet)
        except qtm_rt.QRTCommandException:  # no timecode component here
            await self._connection.stream_frames(components=components, on_packet=self._on_packet)
        return channels, frequency

    def _on_disconnect(self, reason) -> None:
        self._gone = f"QTM closed the connection{f' ({reason})' if reason else ''}"

    def _on_packet(self, packet) -> None:
        got = packet.get_3d_markers_residual()
        if got is None:
            return
        header, markers = got
        self.drop_rate_max = max(self.drop_rate_max, header.drop_rate)
        self.out_of_sync_rate_max = max(self.out_of_sync_rate_max, header.out_of_sync_rate)
        values = np.array([(m.x, m.y, m.z, m.residual) for m in markers], np.float64).ravel()
        if self._segments:
            values = np.concatenate([values, self._segment_values(packet.get_skeletons())])
        timecode = packet.get_timecode()
        self._samples.put(Sample(values, packet.timestamp * 1e-6, time.monotonic_ns(), packet.framenumber,
                                 smpte_of(timecode[1]) if timecode else (0, 0, 0, 0, 0)))

    def _segment_values(self, got) -> np.ndarray:
        """The skeletons' segment origins in the parameters' order; NaN for what the frame lacks."""
        out = np.full((len(self._segments), 3), np.nan)
        if got is not None:
            by_id = [{sid: p for sid, p, _ in segments} for segments in got[1]]
            for k, (skeleton, sid) in enumerate(self._segments):
                p = by_id[skeleton].get(sid) if skeleton < len(by_id) else None
                if p is not None:
                    out[k] = (p.x, p.y, p.z)
        return out.ravel()

    def pull(self, timeout_s: float) -> list:
        out = []
        try:
            out.append(self._samples.get(timeout=timeout_s))
            while True:
                out.append(self._samples.get_nowait())
        except queue.Empty:
            pass
        if not out and self._gone:
            raise SourceGone(self._gone)
        return out

    def close(self) -> None:
        connection, self._connection = self._connection, None
        if connection is not None:  # asyncio transports belong to their loop's thread
            self._loop.call_soon_threadsafe(lambda: connection.disconnect() if connection.has_transport() else None)
        while not self._samples.empty():
            self._samples.get_nowait()

    def counters(self) -> dict:
        return {"qtm_drop_rate_max": self.drop_rate_max, "qtm_out_of_sync_rate_max": self.out_of_sync_rate_max}
