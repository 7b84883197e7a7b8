"""The asyncio variant of mvalign.live (zmq.asyncio): the same subscribers and control client,
awaited instead of blocking.

    async for message in AsyncSubscriber(Endpoints().results, "/results"):
        ...
"""

from __future__ import annotations

import asyncio
import itertools
import time
from typing import Optional

import zmq
import zmq.asyncio

from mvalign.live import CurveKeys, Endpoints, book, no_reply, reply_to, subscribe
from mvalign.encoders import encode_control_request
from mvalign.messages import ControlReply, Message


class AsyncSubscriber:
    def __init__(self, endpoint: str, topic: str = "", idle_timeout_s: Optional[float] = None, curve: Optional[CurveKeys] = None,
                 latest_only: bool = False, context: Optional[zmq.asyncio.Context] = None):
        self.idle_timeout_s = idle_timeout_s
        self.health: dict = {}
        self._socket = subscribe((context or zmq.asyncio.Context.instance()).socket(zmq.SUB), endpoint, topic, curve, latest_only)

    async def receive(self, timeout_s: Optional[float] = None) -> Optional[Message]:
        while True:
            try:
                parts = await asyncio.wait_for(self._socket.recv_multipart(), timeout_s)
            except asyncio.TimeoutError:
                return None
            message = book(self.health, parts)
            if message is not None:
                return message

    def __aiter__(self):
        return self

    async def __anext__(self) -> Message:
        m = await self.receive(self.idle_timeout_s)
        if m is None:
            raise StopAsyncIteration
        return m

    def close(self) -> None:
        self._socket.close(linger=0)


class AsyncControlClient:
    def __init__(self, endpoint: str = Endpoints.control, timeout_s: float = 5.0, curve: Optional[CurveKeys] = None,
                 context: Optional[zmq.asyncio.Context] = None, source: str = "mvalign-client"):
        self.endpoint, self.timeout_s, self.curve, self.source = endpoint, timeout_s, curve, source
        self._ctx = context or zmq.asyncio.Context.instance()
        self._seq = itertools.count()
        self._ids = itertools.count(1)
        self._socket = None

    async def request(self, command: str, argument: str = "", check: bool = True) -> ControlReply:
        if self._socket is None:
            self._socket = self._ctx.socket(zmq.DEALER)
            self._socket.linger = 0
            if self.curve:
                self.curve.apply(self._socket)
            self._socket.connect(self.endpoint)
        request_id = next(self._ids)
        await self._socket.send(encode_control_request(next(self._seq), time.time_ns(), self.source, request_id, command, argument))
        deadline = time.monotonic() + self.timeout_s
        while (left := deadline - time.monotonic()) > 0:
            try:
                buf = await asyncio.wait_for(self._socket.recv(), left)
            except asyncio.TimeoutError:
                break
            reply = reply_to(buf, request_id, command, check)
            if reply is not None:
                return reply
        self.close()
        raise no_reply(command, self.endpoint, self.timeout_s)

    async def state(self) -> ControlReply:
        return await self.request("state_query")

    def close(self) -> None:
        if self._socket is not None:
            self._socket.close(linger=0)
            self._socket = None
