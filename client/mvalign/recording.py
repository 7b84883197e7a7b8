"""Recordings (MCAP files of Envelope messages, as mvalignd, mvalign-sim and `mvalign-client
record` write them): read, also when cut off by a crash, and write."""

from __future__ import annotations

import pathlib
import time
from dataclasses import dataclass
from importlib import resources
from typing import Iterator, Optional

from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader
from mcap.writer import CompressionType, Writer

from mvalign.messages import AlignmentResult, DecodeError, Message, Status, TruthFrame, VideoFrame, decode
from mvalign.results import ResultTable
from mvalign import topics

SCHEMA_NAME = "mvalign.proto.Envelope"   # as the C++ recorder names it


def binary_schema() -> bytes:
    """The Envelope's binary FlatBuffers schema (flatc --binary --schema), for the Schema record."""
    return resources.files("mvalign.proto").joinpath("mvalign.bfbs").read_bytes()


@dataclass
class Record:
    topic: str
    log_time_ns: int
    message: Message


class Recording:
    """A recording read front to back. A file cut off mid-record (a crash) yields every complete
    record before the cut; `truncated` then says so. Undecodable messages are counted, not raised."""

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not self.path.exists():
            raise FileNotFoundError(f"{self.path}: no such recording")
        self.truncated = False
        self.undecodable = 0

    def records(self, topics: Optional[tuple] = None) -> Iterator[Record]:
        self.truncated = False
        self.undecodable = 0
        with open(self.path, "rb") as f:
            reader = NonSeekingReader(f, validate_crcs=False)
            try:
                # In file order: sorting by log time would hold everything back until the end.
                for _schema, channel, message in reader.iter_messages(topics=list(topics) if topics else None, log_time_order=False):
                    try:
                        yield Record(channel.topic, message.log_time, decode(message.data))
                    except DecodeError:
                        self.undecodable += 1
            except Exception as e:  # the mcap package raises several kinds at a cut-off record
                if not _is_truncation(e):
                    raise ValueError(f"{self.path}: {type(e).__name__}: {e}") from None
                self.truncated = True

    def results(self) -> ResultTable:
        return ResultTable.from_results((r.message.payload for r in self.records((topics.RESULTS,))
                                         if isinstance(r.message.payload, AlignmentResult)), str(self.path))

    def statuses(self) -> list:
        return [r.message.payload for r in self.records((topics.STATUS,)) if isinstance(r.message.payload, Status)]

    def truth(self) -> list:
        return [r.message.payload for r in self.records((topics.TRUTH,)) if isinstance(r.message.payload, TruthFrame)]

    def video_frames(self) -> Iterator[VideoFrame]:
        for r in self.records((topics.VIDEO,)):
            if isinstance(r.message.payload, VideoFrame):
                yield r.message.payload


def _is_truncation(e: Exception) -> bool:
    if isinstance(e, EndOfFile):
        return True
    text = f"{type(e).__name__} {e}".lower()  # struct and length errors of a record cut short
    return any(w in text for w in ("end of", "truncat", "not enough", "unpack requires"))


class RecordingWriter:
    """Writes Envelope messages by topic to an MCAP file (flatbuffer profile, our binary schema)."""

    def __init__(self, path, metadata: Optional[dict] = None):
        self.path = pathlib.Path(path)
        self._file = open(self.path, "wb")
        # Unchunked and uncompressed: every message is on disk as it is written (a crash loses at
        # most the last one), and mvalign's own reader takes it.
        self._writer = Writer(self._file, compression=CompressionType.NONE, use_chunking=False)
        self._writer.start(profile="", library="mvalign-client")
        self._schema = self._writer.register_schema(SCHEMA_NAME, "flatbuffer", binary_schema())
        self._channels = {}
        self.count = 0
        if metadata:
            self._writer.add_metadata("mvalign", {str(k): str(v) for k, v in metadata.items()})

    def write(self, topic: str, envelope: bytes, log_time_ns: Optional[int] = None) -> None:
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(topic, "flatbuffer", self._schema)
        t = time.time_ns() if log_time_ns is None else log_time_ns
        self._writer.add_message(self._channels[topic], log_time=t, data=envelope, publish_time=t)
        self.count += 1

    def close(self) -> None:
        if self._file.closed:
            return
        self._writer.finish()
        self._file.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
