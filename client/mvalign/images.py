"""Preview frames as images a browser shows: JPEG frames as they are, raw frames (gray, RGB, BGR,
packed and planar YUV, 8-bit Bayer) as PNG (numpy and zlib only; fast enough for a preview at a
few frames a second)."""

from __future__ import annotations

import struct
import zlib
from typing import Optional, Tuple

import numpy as np

from mvalign.messages import VideoFrame


def to_rgb(frame: VideoFrame) -> Optional[np.ndarray]:
    """(H, W, 3) uint8 for the raw formats we can read; None otherwise."""
    w, h, stride = frame.width, frame.height, frame.stride_bytes
    buf = np.frombuffer(frame.data, np.uint8)
    # Planar YUV (NV12, I420): the luma plane, a gray preview. Bayer: each 2x2 cell one colour pixel.
    luma = frame.pixel_format in ("nv12", "i420")
    bayer = {"bayer_rggb8": (0, 1, 3), "bayer_bggr8": (3, 1, 0), "bayer_grbg8": (1, 0, 2), "bayer_gbrg8": (2, 0, 1)}.get(frame.pixel_format)
    bpp = 1 if luma or bayer else {"gray8": 1, "rgb8": 3, "bgr8": 3, "yuyv": 2, "uyvy": 2}.get(frame.pixel_format)
    if bpp is None or w <= 0 or h <= 0:
        return None
    stride = stride or w * bpp
    if buf.size < stride * (h - 1) + w * bpp:
        return None
    rows = np.lib.stride_tricks.as_strided(buf, (h, w * bpp), (stride, 1))
    if frame.pixel_format == "gray8" or luma:
        return np.repeat(rows[:, :, None], 3, axis=2)
    if bayer:
        cells = rows[: h // 2 * 2, : w // 2 * 2].reshape(h // 2, 2, w // 2, 2).transpose(0, 2, 1, 3).reshape(h // 2, w // 2, 4)
        r, g, b = bayer   # which of the cell's 4 sites (row-major) is red, a green, blue
        return np.stack([cells[:, :, r], cells[:, :, g], cells[:, :, b]], axis=2)
    if frame.pixel_format in ("rgb8", "bgr8"):
        rgb = rows.reshape(h, w, 3)
        return rgb if frame.pixel_format == "rgb8" else rgb[:, :, ::-1]
    # 4:2:2 packed: luma only (a preview does not need the colour)
    y = rows.reshape(h, w, 2)[:, :, 0 if frame.pixel_format == "yuyv" else 1]
    return np.repeat(y[:, :, None], 3, axis=2)


def png(rgb: np.ndarray, level: int = 1) -> bytes:
    h, w, _ = rgb.shape
    raw = np.concatenate([np.zeros((h, 1), np.uint8), np.ascontiguousarray(rgb, np.uint8).reshape(h, w * 3)], axis=1)

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF)

    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw.tobytes(), level)) + chunk(b"IEND", b""))


def browser_image(frame: VideoFrame) -> Optional[Tuple[str, bytes]]:
    """(MIME type, bytes), or None for a format we cannot show (H.264)."""
    if frame.pixel_format == "jpeg":
        return "image/jpeg", frame.data
    rgb = to_rgb(frame)
    return ("image/png", png(rgb)) if rgb is not None else None
