"""Qualisys Track Manager in: the QTM real-time protocol through Qualisys' own Python SDK
(pip install './client[qtm]': qtm-rt), labelled 3D markers with their residuals.

The labels and the capture rate come from QTM's parameters (General, 3D); each frame carries
QTM's frame number (kept increasing across a new measurement: mvalign's frame_number, QTM's as
hardware_frame_number), its timestamp (microseconds on QTM's clock: device_t_ns) and the 3D
component's drop and out-of-sync rates (the largest seen is in the summary). QTM gives no
latency: a frame's host time is its arrival. Positions are in millimetres, as QTM streams them;
an unidentified labelled marker comes as NaN (occluded)."""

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


def parameters_of(xml: bytes | str, where: str) -> tuple:
    """(marker labels, frequency [Hz]) from QTM's General and 3D parameters."""
    try:
        root = ET.fromstring(xml)
    except ET.ParseError as e:
        raise SourceGone(f"{where}: its parameters are not XML ({e})") from None
    frequency = root.findtext(".//General/Frequency")
    labels = [(e.text or "").strip() for e in root.findall(".//The_3D/Label/Name")]
    if frequency is None:
        raise SourceGone(f"{where}: its parameters have no General/Frequency")
    return labels, float(frequency)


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
        labels, frequency = parameters_of(await self._connection.get_parameters(parameters=["general", "3d"]), self.name)
        self._markers = len(labels)
        channels = [Channel(f"{label}_{a}", "mm") for label in labels for a in ("X", "Y", "Z", "Residual")]
        await self._connection.stream_frames(components=["3dres"], on_packet=self._on_packet)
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
        self._samples.put(Sample(values, packet.timestamp * 1e-6, time.monotonic_ns(), packet.framenumber))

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
