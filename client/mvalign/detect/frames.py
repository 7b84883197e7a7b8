"""A VideoFrame's pixels as a BGR image (numpy, OpenCV's layout), for any format mvalign-capture
publishes. Needs OpenCV (the `detect` extra brings it)."""

from __future__ import annotations

import numpy as np

from mvalign.errors import MvalignError
from mvalign.messages import VideoFrame


class FrameError(MvalignError, ValueError):
    """A frame whose pixels do not match its stated format and size."""


def _cv2():
    import cv2   # the detect extra's OpenCV
    return cv2


# OpenCV names a Bayer pattern by its second row's second and third pixels: RGGB is its BayerBG.
_BAYER = {"bayer_rggb8": "COLOR_BayerBG2BGR", "bayer_bggr8": "COLOR_BayerRG2BGR",
          "bayer_grbg8": "COLOR_BayerGB2BGR", "bayer_gbrg8": "COLOR_BayerGR2BGR"}
_ROW_BYTES = {"gray8": 1, "bgr8": 3, "rgb8": 3, "yuyv": 2, "uyvy": 2, "nv12": 1, "i420": 1, **{k: 1 for k in _BAYER}}


def to_bgr(frame: VideoFrame) -> np.ndarray:
    cv2 = _cv2()
    data = np.frombuffer(frame.data, np.uint8)
    what = f"frame {frame.index} of {frame.camera_id or 'the camera'} ({frame.width}x{frame.height} {frame.pixel_format})"
    if frame.pixel_format == "jpeg":
        image = cv2.imdecode(data, cv2.IMREAD_COLOR)
        if image is None:
            raise FrameError(f"{what}: the JPEG does not decode")
        return image
    if frame.pixel_format not in _ROW_BYTES:
        raise FrameError(f"{what}: cannot convert this pixel format")
    w, h = frame.width, frame.height
    stride = frame.stride_bytes or w * _ROW_BYTES[frame.pixel_format]
    rows = h * 3 // 2 if frame.pixel_format in ("nv12", "i420") else h
    if stride < w * _ROW_BYTES[frame.pixel_format] or len(data) < stride * rows:
        raise FrameError(f"{what}: {len(data)} bytes with rows of {stride}: too few")
    plane = data[: stride * rows].reshape(rows, stride)[:, : w * _ROW_BYTES[frame.pixel_format]]
    f = frame.pixel_format
    if f == "bgr8":
        return plane.reshape(h, w, 3)
    if f == "rgb8":
        return cv2.cvtColor(plane.reshape(h, w, 3), cv2.COLOR_RGB2BGR)
    if f == "gray8":
        return cv2.cvtColor(plane, cv2.COLOR_GRAY2BGR)
    if f in ("yuyv", "uyvy"):
        return cv2.cvtColor(np.ascontiguousarray(plane).reshape(h, w, 2), cv2.COLOR_YUV2BGR_YUYV if f == "yuyv" else cv2.COLOR_YUV2BGR_UYVY)
    if f in ("nv12", "i420"):
        return cv2.cvtColor(np.ascontiguousarray(plane), cv2.COLOR_YUV2BGR_NV12 if f == "nv12" else cv2.COLOR_YUV2BGR_I420)
    return cv2.cvtColor(np.ascontiguousarray(plane), getattr(cv2, _BAYER[f]))
