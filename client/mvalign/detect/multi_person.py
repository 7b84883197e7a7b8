"""Several people from a one-person pose model. MediaPipe's Pose (the model its wheel carries) sees
one person; its PoseLandmarker that sees several needs a model downloaded at run time. Here each
person is a track with a Pose of its own, run on a crop around where that person was, and now and
then one more Pose looks for a person not yet tracked in the picture (whole, and in squares of its
height along a wide one) with the tracked ones painted out. A track keeps its id while its person
is seen, and ends (its Pose closed) when its Pose loses them.

The model is a factory `make_pose(video) -> callable(rgb) -> (33, 3) landmarks or None`, x and y
normalised to the image given, so that tests and other one-person models plug in."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, List, Optional

import numpy as np

from mvalign.layouts import to_canonical

Landmarks = Optional[np.ndarray]           # (33, 3): x, y normalised to the image given, visibility
PoseModel = Callable[[np.ndarray], Landmarks]


@dataclass
class Box:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def centre(self):
        return np.array([(self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2])

    @property
    def size(self):
        return np.array([self.x1 - self.x0, self.y1 - self.y0])

    def grown(self, share: float, w: int, h: int, min_side: float = 64) -> "Box":
        """This box with `share` of its size added on each side (at least min_side a side), within the image."""
        c, s = self.centre, np.maximum(self.size * (1 + 2 * share), min_side)
        return Box(max(0.0, c[0] - s[0] / 2), max(0.0, c[1] - s[1] / 2), min(float(w), c[0] + s[0] / 2), min(float(h), c[1] + s[1] / 2))

    def overlap(self, other: "Box") -> float:
        """Intersection over the smaller box's area."""
        ix = max(0.0, min(self.x1, other.x1) - max(self.x0, other.x0))
        iy = max(0.0, min(self.y1, other.y1) - max(self.y0, other.y0))
        smaller = min(np.prod(self.size), np.prod(other.size))
        return float(ix * iy / smaller) if smaller > 0 else 0.0


def box_of(points: np.ndarray, min_visibility: float = 0.3) -> Optional[Box]:
    """The box of the landmarks seen [px] (x, y, visibility rows)."""
    seen = points[points[:, 2] >= min_visibility]
    if len(seen) < 4:
        return None
    return Box(float(seen[:, 0].min()), float(seen[:, 1].min()), float(seen[:, 0].max()), float(seen[:, 1].max()))


@dataclass
class Track:
    id: int
    pose: PoseModel
    crop: Box                # where its Pose looks [px of the full image]
    box: Box                 # where its person was last seen
    points: Optional[np.ndarray] = None  # (33, 3) [px], visibility


class MultiPersonPose:
    """Up to `max_persons` people, each a track (`person_ids` after each `detect` says whose
    detections are whose). A track's crop is its person's box grown by `crop_margin` on each side,
    moved only when the person nears its edge (a moving crop unsettles the Pose's own tracking).
    Every `discover_every` frames while fewer than max_persons are tracked, a Pose in image mode
    looks in the picture with the tracked people painted out; a find over a tracked person's box
    (by `max_overlap`) is that person again, not a new one."""

    def __init__(self, make_pose: Callable[[bool], PoseModel], max_persons: int = 4, discover_every: int = 15,
                 crop_margin: float = 0.35, max_overlap: float = 0.5, name: str = "multi-person"):
        if max_persons < 1 or discover_every < 1:
            raise ValueError("max_persons and discover_every must be >= 1")
        self.name = name
        self.person_ids: List[int] = []
        self._make_pose = make_pose
        self._finder = make_pose(False)
        self._max_persons, self._discover_every = max_persons, discover_every
        self._margin, self._max_overlap = crop_margin, max_overlap
        self._tracks: List[Track] = []
        self._frame = 0
        self._next_id = 0

    def detect(self, image_bgr: np.ndarray) -> List[np.ndarray]:
        h, w = image_bgr.shape[:2]
        rgb = np.ascontiguousarray(image_bgr[:, :, ::-1])
        followed = []
        for t in self._tracks:
            if self._follow(t, rgb, w, h):
                followed.append(t)
            else:
                close_model(t.pose)  # each Pose holds a MediaPipe graph
        self._tracks = followed
        if len(self._tracks) < self._max_persons and (self._frame % self._discover_every == 0 or not self._tracks):
            self._discover(rgb, w, h)
        self._frame += 1
        self.person_ids = [t.id for t in self._tracks]
        return [canonical(t.points, w, h) for t in self._tracks]

    def _follow(self, t: Track, rgb: np.ndarray, w: int, h: int) -> bool:
        """The track's Pose on its crop; False: its person is lost."""
        points = run_on(t.pose, rgb, t.crop)
        box = box_of(points) if points is not None else None
        if box is None:
            return False
        t.points, t.box = points, box
        # Re-centre the crop when the person nears its edge or outgrows it.
        inner = t.crop.grown(-0.12, w, h, min_side=1)
        if box.x0 < inner.x0 or box.y0 < inner.y0 or box.x1 > inner.x1 or box.y1 > inner.y1:
            t.crop = box.grown(self._margin, w, h)
        return True

    def _discover(self, rgb: np.ndarray, w: int, h: int) -> None:
        masked = rgb.copy()
        fill = np.median(rgb.reshape(-1, 3), axis=0).astype(rgb.dtype)
        for t in self._tracks:
            paint_out(masked, t.box, fill)
        # The model scales its input to a small square: in a wide picture of several people each is
        # small, so it also looks in squares of the picture's height, half overlapping.
        windows = search_windows(w, h)
        while len(self._tracks) < self._max_persons:
            for window in windows:
                points = run_on(self._finder, masked, window)
                box = box_of(points) if points is not None else None
                if box is not None and not any(box.overlap(t.box) > self._max_overlap for t in self._tracks):
                    break
            else:
                return
            self._tracks.append(Track(self._next_id, self._make_pose(True), box.grown(self._margin, w, h), box, points))
            self._next_id += 1
            paint_out(masked, box, fill)

    def close(self) -> None:
        for p in [self._finder, *(t.pose for t in self._tracks)]:
            close_model(p)
        self._tracks = []


def close_model(pose: PoseModel) -> None:
    if hasattr(pose, "close"):
        pose.close()


def paint_out(rgb: np.ndarray, box: Box, fill: np.ndarray) -> None:
    """A tracked person's box, a tenth larger each side, filled with `fill` (in place)."""
    h, w = rgb.shape[:2]
    b = box.grown(0.1, w, h, min_side=1)
    rgb[int(b.y0):int(np.ceil(b.y1)), int(b.x0):int(np.ceil(b.x1))] = fill


def search_windows(w: int, h: int) -> List[Box]:
    """The whole picture, then squares of its short side along its long side, half overlapping."""
    side = min(w, h)
    long_side = max(w, h)
    if long_side < 1.5 * side:
        return [Box(0, 0, w, h)]
    starts = list(np.arange(0, long_side - side, side / 2)) + [long_side - side]
    squares = [Box(s, 0, s + side, h) if w >= h else Box(0, s, w, s + side) for s in starts]
    return [Box(0, 0, w, h), *squares]


def run_on(pose: PoseModel, rgb: np.ndarray, crop: Box) -> Optional[np.ndarray]:
    """The model on a crop of the image; its landmarks in the full image's pixels."""
    x0, y0, x1, y1 = int(crop.x0), int(crop.y0), int(np.ceil(crop.x1)), int(np.ceil(crop.y1))
    if x1 - x0 < 8 or y1 - y0 < 8:
        return None
    found = pose(np.ascontiguousarray(rgb[y0:y1, x0:x1]))
    if found is None:
        return None
    points = np.array(found, np.float32, copy=True)
    points[:, 0] = x0 + points[:, 0] * (x1 - x0)
    points[:, 1] = y0 + points[:, 1] * (y1 - y0)
    return points


def canonical(points: np.ndarray, w: int, h: int) -> np.ndarray:
    """MediaPipe's 33 landmarks [px] as our 14 joints; a landmark outside the image is a guess, not a detection."""
    p = points.copy()
    outside = (p[:, 0] < 0) | (p[:, 0] >= w) | (p[:, 1] < 0) | (p[:, 1] >= h)
    p[outside, 2] = 0
    return to_canonical(p, "mediapipe33")
