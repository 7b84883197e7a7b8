"""The sync box's LED as the camera saw it: the mean brightness of its region in each frame,
sent with the frame's detections (KeypointFrame.led_level) so that mvalignd reads the box's frame
code back from the video and knows which of the box's pulses exposed each frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LedRegion:
    x: int   # left, in the camera's full-size pixels
    y: int   # top
    w: int
    h: int


def parse_led_region(text: str) -> LedRegion:
    """'X,Y,W,H' in full-size pixels."""
    try:
        x, y, w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"--led-region must be X,Y,W,H in pixels, not {text!r}") from None
    if x < 0 or y < 0 or w <= 0 or h <= 0:
        raise ValueError(f"--led-region {text!r}: X and Y must be >= 0, W and H > 0")
    return LedRegion(x, y, w, h)


def led_level(image: np.ndarray, region: LedRegion, full_size: tuple) -> float:
    """Mean brightness (0-255, the channels averaged) of `region` in `image`, which may be a
    downscaled preview of a full_size (width, height) frame; -1 (not measured) when the region is outside it."""
    height, width = image.shape[:2]
    fw, fh = full_size if full_size and full_size[0] else (width, height)
    sx, sy = width / fw, height / fh
    x0, y0 = int(region.x * sx), int(region.y * sy)
    x1, y1 = max(x0 + 1, int(round((region.x + region.w) * sx))), max(y0 + 1, int(round((region.y + region.h) * sy)))
    x1, y1 = min(x1, width), min(y1, height)
    if x0 >= width or y0 >= height or x1 <= x0 or y1 <= y0:
        return -1.0
    return float(image[y0:y1, x0:x1].mean())
