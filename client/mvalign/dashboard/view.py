"""What the dashboard shows, kept up to date by a source (a live daemon or a recording) and read
by the web server's threads: results by video frame, the latest status, recent preview images."""

from __future__ import annotations

import bisect
import threading
import time
from collections import OrderedDict
from dataclasses import asdict
from typing import Optional

import numpy as np

from mvalign.images import browser_image
from mvalign.joints import BONES, JOINT_COUNT, JOINT_NAMES
from mvalign.messages import AlignmentResult, Status, VideoFrame


def _finite_list(a: np.ndarray) -> list:
    """Nested lists with None for NaN (JSON has no NaN)."""
    return [None if not np.isfinite(v) else round(float(v), 2) for v in a.reshape(-1)]


class SessionView:
    def __init__(self, mode: str, source: str, max_frames: int = 500_000, max_images: int = 64, daemon_timeout_s: float = 3.0):
        self.mode, self.source = mode, source
        self.max_frames, self.max_images, self.daemon_timeout_s = max_frames, max_images, daemon_timeout_s
        self._lock = threading.Lock()
        self._frames: list = []        # video frame indices, ascending
        self._rows: dict = {}          # frame -> (mocap_time_s, projected (14,2), detected (14,2), residual (14,))
        self._sum = np.zeros(JOINT_COUNT)
        self._sumsq = np.zeros(JOINT_COUNT)
        self._located = np.zeros(JOINT_COUNT, np.int64)
        self._status: Optional[Status] = None
        self._status_at = 0.0          # time.monotonic()
        self._images: OrderedDict = OrderedDict()  # frame index -> VideoFrame (converted on demand)
        self._image_cache: dict = {}
        self.started = time.monotonic()
        self.results_received = 0
        self.image_size = None         # [width, height] of the camera [px], from the results
        self.gaps = 0
        self.restarts = 0

    # -- filled by a source ----------------------------------------------------------------
    def add_result(self, r: AlignmentResult) -> None:
        residual = np.where(r.residual_px < 0, np.nan, r.residual_px).astype(float)
        detected = np.where((r.confidence > 0)[:, None], r.detected_px, np.nan)
        with self._lock:
            self.results_received += 1
            if r.intrinsics.get("width_px"):
                self.image_size = [r.intrinsics["width_px"], r.intrinsics["height_px"]]
            if r.video_frame_index not in self._rows:
                bisect.insort(self._frames, r.video_frame_index)
            else:  # replaced: take the old one out of the per-joint sums
                self._account(self._rows[r.video_frame_index][3], -1)
            self._rows[r.video_frame_index] = (float(r.mocap_time_s), np.asarray(r.projected_px, float), detected, residual)
            self._account(residual, +1)
            while len(self._frames) > self.max_frames:
                old = self._frames.pop(0)
                self._account(self._rows.pop(old)[3], -1)

    def _account(self, residual: np.ndarray, sign: int) -> None:
        ok = ~np.isnan(residual)
        self._sum[ok] += sign * residual[ok]
        self._sumsq[ok] += sign * residual[ok] ** 2
        self._located[ok] += sign

    def set_status(self, s: Status) -> None:
        with self._lock:
            self._status, self._status_at = s, time.monotonic()

    def add_image(self, f: VideoFrame) -> None:
        with self._lock:
            self._images[f.index] = f
            while len(self._images) > self.max_images:
                old, _ = self._images.popitem(last=False)
                self._image_cache.pop(old, None)

    # -- read by the web server ------------------------------------------------------------
    def summary(self, max_points: int = 1500) -> dict:
        with self._lock:
            frames = list(self._frames)
            step = max(1, len(frames) // max_points)
            picked = frames[::step]
            if frames and picked[-1] != frames[-1]:
                picked.append(frames[-1])
            # An "acquiring" result has no mocap time yet (NaN; JSON has none: null).
            warp = [[f, round(self._rows[f][0], 4) if np.isfinite(self._rows[f][0]) else None] for f in picked]
            error = []
            for f in picked:
                res = self._rows[f][3]
                error.append([f, None if np.all(np.isnan(res)) else round(float(np.nanmean(res)), 2)])
            mean = np.where(self._located > 0, self._sum / np.maximum(self._located, 1), np.nan)
            sd = np.sqrt(np.maximum(np.where(self._located > 0, self._sumsq / np.maximum(self._located, 1), np.nan) - mean ** 2, 0))
            per_joint = [{"joint": JOINT_NAMES[j], "mean_px": None if np.isnan(mean[j]) else round(float(mean[j]), 2),
                          "sd_px": None if np.isnan(sd[j]) else round(float(sd[j]), 2),
                          "located_pct": round(100.0 * self._located[j] / len(frames), 1) if frames else 0.0}
                         for j in range(JOINT_COUNT)]
            status = asdict(self._status) if self._status else None
            status_age = time.monotonic() - self._status_at if self._status else None
        daemon = None
        if self.mode == "live":
            alive = status_age is not None and status_age < self.daemon_timeout_s
            if alive:
                message = "connected"
            elif status_age is None:
                message = f"waiting for mvalignd (nothing heard for {time.monotonic() - self.started:.0f} s)"
            else:
                message = f"mvalignd is not responding: no status for {status_age:.0f} s"
            daemon = {"alive": alive, "status_age_s": status_age, "message": message}
        return {"mode": self.mode, "source": self.source, "frames": len(frames),
                "first": frames[0] if frames else None, "last": frames[-1] if frames else None,
                "results_received": self.results_received, "gaps": self.gaps, "restarts": self.restarts,
                "image_size": self.image_size, "warp": warp, "error": error, "per_joint": per_joint, "status": status, "daemon": daemon,
                "bones": [list(b) for b in BONES], "joints": list(JOINT_NAMES)}

    def frame(self, index: Optional[int]) -> Optional[dict]:
        """The result at a video frame (the nearest one at or before it; the newest if None)."""
        with self._lock:
            if not self._frames:
                return None
            i = len(self._frames) - 1 if index is None else max(0, bisect.bisect_right(self._frames, index) - 1)
            f = self._frames[i]
            t, projected, detected, residual = self._rows[f]
            image = self._nearest_image(f)
        return {"video_frame": f, "mocap_time_s": round(t, 4) if np.isfinite(t) else None, "projected": _finite_list(projected),
                "detected": _finite_list(detected), "residual": _finite_list(residual),
                "image_frame": image}

    def _nearest_image(self, f: int) -> Optional[int]:
        keys = [k for k in self._images if k <= f]
        return max(keys) if keys else (min(self._images) if self._images else None)

    def image(self, index: Optional[int]):
        """(MIME type, bytes) of the preview nearest a frame, or None."""
        with self._lock:
            if not self._images:
                return None
            k = self._nearest_image(index if index is not None else max(self._images))
            cached = self._image_cache.get(k)
            frame = self._images.get(k)
        if cached is None and frame is not None:
            cached = browser_image(frame)
            with self._lock:
                if k in self._images:
                    self._image_cache[k] = cached
        return cached
