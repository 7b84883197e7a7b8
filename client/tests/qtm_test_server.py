"""A stand-in for Qualisys Track Manager's RT server, written from the RT protocol's description
(version 1.25, little endian, port 22223 in QTM): 8-byte packet headers (size, type), commands
and their answers as NUL-terminated text, parameters as XML, and data frames of labelled 3D
markers with residuals (component 3DRes), a skeleton's segments in world coordinates (component
Skeleton, asked for as skeleton:global; its segments in the Skeleton parameters, nested as QTM
2019 and later writes them) and an SMPTE timecode (component Timecode) streamed at the capture
rate from a recording. The real client library (qtm-rt) talks to it, so the bridge's mapping is
tested against QTM's own parsing. Not a copy of QTM: only the commands the bridge uses, and no
2D, 6DOF, analog or events.

Test controls: new_measurement() (frame numbers start again), lose(n) (QTM skips n frames),
drop_clients() (the connection closes), close() (QTM gone)."""

from __future__ import annotations

import asyncio
import struct
import threading
import time

import numpy as np

ERROR, COMMAND, XML, DATA, NO_MORE_DATA = 0, 1, 2, 3, 4
COMPONENT_3D_RESIDUAL, COMPONENT_TIMECODE, COMPONENT_SKELETON = 9, 17, 18
TIMECODE_FPS = 25


def packet(kind: int, payload: bytes) -> bytes:
    return struct.pack("<II", 8 + len(payload), kind) + payload


def text(kind: int, s: str) -> bytes:
    return packet(kind, s.encode() + b"\0")


class QtmTestServer:
    def __init__(self, labels: list, positions_mm: np.ndarray, residuals_mm: np.ndarray, rate_hz: float, drop_rate: int = 3,
                 skeleton: tuple | None = None):
        """positions_mm: (frames, markers, 3), NaN where a marker was not identified; skeleton:
        (name, [(segment id, name, parent id or None)], (frames, segments, 3) [mm] NaN untracked)."""
        self.labels, self.positions, self.residuals, self.rate_hz, self.drop_rate = labels, positions_mm, residuals_mm, rate_hz, drop_rate
        self.skeleton = skeleton
        self.components: list = []
        self.frame_number = 1                 # QTM counts from 1 in a measurement
        self.row = 0                          # the recording's next row
        self.sent = []                        # (qtm frame number, row) of every data packet sent
        self._skip = 0
        self._clients: set = set()
        self._loop = asyncio.new_event_loop()
        threading.Thread(target=self._loop.run_forever, daemon=True).start()
        self._server = asyncio.run_coroutine_threadsafe(asyncio.start_server(self._client, "127.0.0.1", 0), self._loop).result(5)
        self.port = self._server.sockets[0].getsockname()[1]
        self.commands: list = []

    def parameters_xml(self) -> str:
        labels = "".join(f"<Label><Name>{l}</Name><RGBColor>16711680</RGBColor></Label>" for l in self.labels)
        return (f"<QTM_Parameters_Ver_1.25><General><Frequency>{self.rate_hz:g}</Frequency><Capture_Time>60</Capture_Time></General>"
                f"<The_3D><AxisUpwards>+Z</AxisUpwards><Calibration_Time>2026-12-21 10:00:00</Calibration_Time>"
                f"<Labels>{len(self.labels)}</Labels>{labels}</The_3D>{self.skeleton_xml()}</QTM_Parameters_Ver_1.25>")

    def skeleton_xml(self) -> str:
        if self.skeleton is None:
            return "<Skeletons/>"
        name, segments, _ = self.skeleton

        def nested(parent):
            return "".join(f'<Segment Name="{n}" ID="{i}"><Position X="0" Y="0" Z="0"/><Rotation X="0" Y="0" Z="0" W="1"/>'
                           f"{nested(i)}</Segment>" for i, n, p in segments if p == parent)
        return f'<Skeletons><Skeleton Name="{name}"><Solver>Global Optimization</Solver><Scale>1</Scale><Segments>{nested(None)}</Segments></Skeleton></Skeletons>'

    def _component(self, kind: int, body: bytes) -> bytes:
        return struct.pack("<II", 8 + len(body), kind) + body

    def frame_packet(self) -> bytes:
        row = self.row % len(self.positions)
        markers = np.concatenate([self.positions[row], self.residuals[row][:, None]], axis=1).astype("<f4")
        components = [self._component(COMPONENT_3D_RESIDUAL, struct.pack("<Ihh", len(self.labels), self.drop_rate, 0) + markers.tobytes())]
        if "skeleton:global" in self.components and self.skeleton is not None:
            _, segments, positions = self.skeleton
            body = struct.pack("<ii", 1, len(segments))
            for (sid, _, _), p in zip(segments, positions[row]):
                body += struct.pack("<i3f4f", sid, *p, 0, 0, 0, 1)
            components.append(self._component(COMPONENT_SKELETON, body))
        if "timecode" in self.components:
            tc = int((self.frame_number - 1) * TIMECODE_FPS / self.rate_hz)   # frames at 25 fps
            h, m, sec, f = tc // (3600 * TIMECODE_FPS), tc // (60 * TIMECODE_FPS) % 60, tc // TIMECODE_FPS % 60, tc % TIMECODE_FPS
            components.append(self._component(COMPONENT_TIMECODE, struct.pack("<iiII", 1, 0, 0, h | m << 5 | sec << 11 | f << 17)))
        timestamp_us = int(round((self.frame_number - 1) * 1e6 / self.rate_hz))
        self.sent.append((self.frame_number, row))
        return packet(DATA, struct.pack("<qII", timestamp_us, self.frame_number, len(components)) + b"".join(components))

    async def _stream(self, writer):
        period, next_t = 1.0 / self.rate_hz, time.monotonic()
        while not writer.is_closing():
            if self._skip:
                self.frame_number += self._skip
                self.row += self._skip
                self._skip = 0
            writer.write(self.frame_packet())
            self.frame_number += 1
            self.row += 1
            next_t += period
            await asyncio.sleep(max(0.0, next_t - time.monotonic()))

    async def _client(self, reader, writer):
        self._clients.add(writer)
        writer.write(text(COMMAND, "QTM RT Interface connected"))
        streaming = None
        try:
            while True:
                header = await reader.readexactly(8)
                size, kind = struct.unpack("<II", header)
                body = (await reader.readexactly(size - 8)).rstrip(b"\0").decode()
                self.commands.append(body)
                words = body.lower().split()
                if words[:1] == ["version"]:
                    writer.write(text(COMMAND, f"Version set to {words[1]}"))
                elif words == ["qtmversion"]:
                    writer.write(text(COMMAND, "QTM Version is 2024.1 (mvalign test server)"))
                elif words == ["byteorder"]:
                    writer.write(text(COMMAND, "Byte order is little endian"))
                elif words[:1] == ["getparameters"] and set(words[1:]) <= {"general", "3d", "skeleton", "all"}:
                    writer.write(text(XML, self.parameters_xml()))
                elif words[:2] == ["streamframes", "stop"]:
                    if streaming:
                        streaming.cancel()
                    streaming = None
                elif words[:1] == ["streamframes"] and "3dres" in words[2:] and set(words[2:]) <= {"3dres", "timecode", "skeleton:global"}:
                    self.components = words[2:]
                    streaming = asyncio.ensure_future(self._stream(writer))
                else:
                    writer.write(text(ERROR, "Parse error"))
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            if streaming:
                streaming.cancel()
            self._clients.discard(writer)
            writer.close()

    def _call(self, fn):
        self._loop.call_soon_threadsafe(fn)

    def new_measurement(self):
        self._call(lambda: setattr(self, "frame_number", 1))

    def lose(self, frames: int):
        self._call(lambda: setattr(self, "_skip", frames))

    def drop_clients(self):
        self._call(lambda: [w.close() for w in list(self._clients)])

    def close(self):
        async def shut():
            self._server.close()
            for w in list(self._clients):
                w.close()
        asyncio.run_coroutine_threadsafe(shut(), self._loop).result(5)
