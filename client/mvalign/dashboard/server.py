"""`mvalign-client dashboard`: a page on localhost with the live (or recorded) session: the video
preview with the projected mocap skeleton and the detected joints over it, the warp so far, error
over time, per-joint residuals, and the daemon's health. Standard library HTTP; the page polls
small JSON documents, so a 60 fps input costs the browser nothing (it shows what is newest)."""

from __future__ import annotations

import json
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Optional
from urllib.parse import parse_qs, urlparse

import zmq

from mvalign.dashboard.view import SessionView
from mvalign.live import CurveKeys, Endpoints, Subscriber
from mvalign.messages import AlignmentResult, Status, VideoFrame
from mvalign.recording import Recording
from mvalign import topics


class LiveSource(threading.Thread):
    """Subscribes to a daemon's results, status and preview and fills the view until stopped."""

    def __init__(self, view: SessionView, endpoints: Endpoints, curve: Optional[CurveKeys] = None):
        super().__init__(daemon=True, name="mvalign-dashboard-live")
        self.view, self.endpoints, self.curve = view, endpoints, curve
        self._stopping = threading.Event()

    def run(self) -> None:
        ctx = zmq.Context.instance()
        subs = [Subscriber(self.endpoints.results, topics.RESULTS, curve=self.curve, context=ctx),
                Subscriber(self.endpoints.status, topics.STATUS, curve=self.curve, context=ctx),
                Subscriber(self.endpoints.preview, topics.PREVIEW, curve=self.curve, latest_only=True, context=ctx)]
        poller = zmq.Poller()
        for s in subs:
            poller.register(s.socket, zmq.POLLIN)
        try:
            while not self._stopping.is_set():
                for sock, _ in poller.poll(200):
                    sub = next(s for s in subs if s.socket is sock)
                    for _ in range(1000):  # drain, then let the others in
                        try:
                            parts = sock.recv_multipart(zmq.NOBLOCK)
                        except zmq.Again:
                            break
                        m = sub.take(parts)
                        if m is None:
                            continue
                        p = m.payload
                        if isinstance(p, AlignmentResult):
                            self.view.add_result(p)
                        elif isinstance(p, Status):
                            self.view.set_status(p)
                        elif isinstance(p, VideoFrame):
                            self.view.add_image(p)
                health = list(subs[0].health.values())
                self.view.gaps = sum(h.gaps for h in health)
                self.view.restarts = sum(h.restarts for h in health)
        finally:
            for s in subs:
                s.close()

    def stop(self) -> None:
        self._stopping.set()


def load_recording(view: SessionView, path) -> None:
    """Fills the view with a whole recording (results, the last status, up to max_images video frames)."""
    rec = Recording(path)
    videos = []
    for r in rec.records((topics.RESULTS, topics.STATUS, topics.VIDEO)):
        p = r.message.payload
        if isinstance(p, AlignmentResult):
            view.add_result(p)
        elif isinstance(p, Status):
            view.set_status(p)
        elif isinstance(p, VideoFrame):
            videos.append(p)
    step = max(1, len(videos) // view.max_images + 1) if len(videos) > view.max_images else 1
    for f in videos[::step]:
        view.add_image(f)
    if rec.truncated:
        view.source += " (cut off: read up to the last complete record)"


def _static(name: str) -> bytes:
    return resources.files("mvalign.dashboard").joinpath("static", name).read_bytes()


class _Handler(BaseHTTPRequestHandler):
    view: SessionView  # set on the server's subclass

    def log_message(self, *args) -> None:  # quiet: the page polls several times a second
        pass

    def _send(self, code: int, body: bytes, mime: str) -> None:
        self.send_response(code)
        self.send_header("Content-Type", mime)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self) -> None:
        url = urlparse(self.path)
        q = parse_qs(url.query)
        index = None
        if "index" in q:
            try:
                index = int(q["index"][0])
            except ValueError:
                return self._send(400, b"index must be an integer", "text/plain")
        try:
            if url.path in ("/", "/index.html"):
                return self._send(200, _static("index.html"), "text/html; charset=utf-8")
            if url.path == "/app.js":
                return self._send(200, _static("app.js"), "text/javascript; charset=utf-8")
            if url.path == "/api/summary":
                return self._send(200, json.dumps(self.view.summary()).encode(), "application/json")
            if url.path == "/api/frame":
                return self._send(200, json.dumps(self.view.frame(index)).encode(), "application/json")
            if url.path == "/api/image":
                img = self.view.image(index)
                return self._send(200, img[1], img[0]) if img else self._send(404, b"no preview image", "text/plain")
        except (BrokenPipeError, ConnectionResetError):
            return
        self._send(404, b"not found", "text/plain")


class Dashboard:
    """The server and its source; `url` once started."""

    def __init__(self, view: SessionView, port: int = 8765, host: str = "127.0.0.1", live: Optional[LiveSource] = None):
        handler = type("Handler", (_Handler,), {"view": view})
        self.httpd = ThreadingHTTPServer((host, port), handler)
        self.httpd.daemon_threads = True
        self.view, self.live = view, live
        self.url = f"http://{host}:{self.httpd.server_address[1]}/"
        self._thread = threading.Thread(target=self.httpd.serve_forever, daemon=True, name="mvalign-dashboard-http")

    def start(self) -> "Dashboard":
        if self.live:
            self.live.start()
        self._thread.start()
        return self

    def stop(self) -> None:
        self.httpd.shutdown()
        self.httpd.server_close()
        if self.live:
            self.live.stop()
            self.live.join(timeout=2)

    def serve_until_interrupted(self) -> None:
        try:
            while True:
                time.sleep(1)
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()


def live_dashboard(endpoints: Endpoints, port: int = 8765, curve: Optional[CurveKeys] = None) -> Dashboard:
    view = SessionView("live", f"mvalignd at {endpoints.results}")
    return Dashboard(view, port, live=LiveSource(view, endpoints, curve))


def recording_dashboard(path, port: int = 8765) -> Dashboard:
    view = SessionView("recording", str(path), max_images=2000)
    load_recording(view, path)
    return Dashboard(view, port)
