"""One table of alignment results, whatever they came from: a live daemon, a recording, or the
output folder of `mvalign align`. Columns are numpy arrays, one row per video frame."""

from __future__ import annotations

import csv
import json
import pathlib
from dataclasses import dataclass
from typing import Iterable, Optional

import numpy as np

from mvalign.joints import JOINT_COUNT, JOINT_NAMES
from mvalign.messages import AlignmentResult


@dataclass
class ResultTable:
    video_frame: np.ndarray    # (N,) int64, ascending
    mocap_time_s: np.ndarray   # (N,) the warp: mocap time shown at each video frame [s]
    projected_px: np.ndarray   # (N, 14, 2) projected mocap joints, offset applied [px]; NaN: none
    detected_px: np.ndarray    # (N, 14, 2) detected joints [px]; NaN where not detected
    residual_px: np.ndarray    # (N, 14) |projected - detected| [px]; NaN where not detected
    confidence: np.ndarray     # (N, 14) detection confidence, 0 where not detected
    flags: np.ndarray          # (N, 14) uint8: MEASURED 1, FILLED 2, SWAPPED 4, REJECTED 8
    source: str = ""

    def __len__(self) -> int:
        return len(self.video_frame)

    @classmethod
    def from_results(cls, results: Iterable[AlignmentResult], source: str = "") -> "ResultTable":
        """From AlignmentResult messages in any order; a frame seen twice keeps its last result."""
        by_frame = {r.video_frame_index: r for r in results}
        frames = np.array(sorted(by_frame), dtype=np.int64)
        rows = [by_frame[int(f)] for f in frames]
        n = len(rows)

        def stack(attr, shape, dtype=np.float64):
            return np.array([getattr(r, attr) for r in rows], dtype=dtype).reshape((n,) + shape)

        confidence = stack("confidence", (JOINT_COUNT,))
        detected = stack("detected_px", (JOINT_COUNT, 2))
        detected[confidence <= 0] = np.nan
        residual = stack("residual_px", (JOINT_COUNT,))
        residual[residual < 0] = np.nan
        return cls(frames, np.array([r.mocap_time_s for r in rows], dtype=np.float64),
                   stack("projected_px", (JOINT_COUNT, 2)), detected, residual, confidence,
                   stack("flags", (JOINT_COUNT,), np.uint8), source)

    def mean_residual_px(self) -> np.ndarray:
        """(N,) mean over the detected joints of each frame; NaN where none was."""
        with np.errstate(invalid="ignore"):
            counts = np.sum(~np.isnan(self.residual_px), axis=1)
            return np.where(counts > 0, np.nansum(self.residual_px, axis=1) / np.maximum(counts, 1), np.nan)

    def per_joint(self) -> list:
        """Paper Table 1 layout against the detections: per joint mean, sd, median [px], % located."""
        out = []
        for j, name in enumerate(list(JOINT_NAMES) + ["all"]):
            r = self.residual_px[:, j] if j < JOINT_COUNT else self.residual_px.reshape(-1)
            located = r[~np.isnan(r)]
            total = len(r)
            out.append({"joint": name, "mean_px": float(np.mean(located)) if located.size else float("nan"),
                        "sd_px": float(np.std(located)) if located.size else float("nan"),
                        "median_px": float(np.median(located)) if located.size else float("nan"),
                        "located_pct": 100.0 * located.size / total if total else 0.0})
        return out

    def at(self, video_frame: int) -> Optional[int]:
        """Row of a video frame, or None."""
        i = int(np.searchsorted(self.video_frame, video_frame))
        return i if i < len(self) and self.video_frame[i] == video_frame else None


def write_alignment(table: ResultTable, folder, video_rate_hz: float = 30.0) -> list:
    """The table in `mvalign align`'s layout: alignment.csv (warp and projected joints) and
    detected.csv (the detections), so that `mvalign eval` and `mvalign overlay` take live results."""
    folder = pathlib.Path(folder)
    folder.mkdir(parents=True, exist_ok=True)

    def num(v):
        return "" if not np.isfinite(v) else f"{v:.2f}"

    header = ["video_frame", "mocap_time_s"] + [f"{j}_{a}" for j in JOINT_NAMES for a in "xy"]
    lines = [",".join(header)]
    for i in range(len(table)):
        lines.append(",".join([str(int(table.video_frame[i])), f"{table.mocap_time_s[i]:.6f}"] +
                              [num(v) for v in table.projected_px[i].reshape(-1)]))
    (folder / "alignment.csv").write_text("\n".join(lines) + "\n")
    det = [f"# rate_hz: {video_rate_hz:g}", ",".join(["frame"] + [f"{j}_{a}" for j in JOINT_NAMES for a in "xyc"])]
    for i in range(len(table)):
        cells = [str(int(table.video_frame[i]))]
        for j in range(JOINT_COUNT):
            x, y = table.detected_px[i, j]
            ok = np.isfinite(x) and np.isfinite(y)
            cells += [f"{x:.2f}", f"{y:.2f}", f"{table.confidence[i, j]:.3f}"] if ok else ["", "", "0"]
        det.append(",".join(cells))
    (folder / "detected.csv").write_text("\n".join(det) + "\n")
    return [folder / "alignment.csv", folder / "detected.csv"]


def read_alignment(folder) -> ResultTable:
    """The output folder of `mvalign align`: alignment.csv (warp, projections), alignment.json
    (residuals, flags, confidences) and detected.csv (the cleaned detections)."""
    folder = pathlib.Path(folder)
    csv_path = folder / "alignment.csv"
    if not csv_path.exists():
        raise FileNotFoundError(f"{folder}: no alignment.csv (not an `mvalign align` output folder)")
    table = _read_csv(csv_path)
    n = len(table)
    if table.shape[1] < 2 + 2 * JOINT_COUNT:
        raise ValueError(f"{csv_path}: {table.shape[1]} columns, expected {2 + 2 * JOINT_COUNT}")
    frames = table[:, 0].astype(np.int64)
    projected = table[:, 2:2 + 2 * JOINT_COUNT].reshape(n, JOINT_COUNT, 2)
    residual = np.full((n, JOINT_COUNT), np.nan)
    confidence = np.zeros((n, JOINT_COUNT))
    flags = np.zeros((n, JOINT_COUNT), np.uint8)
    json_path = folder / "alignment.json"
    if json_path.exists():
        record = json.loads(json_path.read_text())
        row_of = {int(f): i for i, f in enumerate(frames)}
        for fr in record.get("frames", []):
            i = row_of.get(int(fr.get("video_frame", -1)))
            if i is None:
                continue
            res = np.array(fr.get("residual_px", [np.nan] * JOINT_COUNT), dtype=float)
            residual[i] = np.where(res < 0, np.nan, res)
            confidence[i] = fr.get("confidence", confidence[i])
            flags[i] = fr.get("flags", flags[i])
    detected = np.full((n, JOINT_COUNT, 2), np.nan)
    det_path = folder / "detected.csv"
    if det_path.exists():
        det = _read_csv(det_path)
        if det.size:
            row_of = {int(f): i for i, f in enumerate(frames)}
            xyc = det[:, 1:1 + 3 * JOINT_COUNT].reshape(len(det), JOINT_COUNT, 3)
            for k, f in enumerate(det[:, 0].astype(np.int64)):
                i = row_of.get(int(f))
                if i is not None:
                    ok = xyc[k, :, 2] > 0
                    detected[i, ok] = xyc[k, ok, :2]
    return ResultTable(frames, table[:, 1].astype(float), projected, detected, residual, confidence, flags, str(folder))


def _read_csv(path: pathlib.Path) -> np.ndarray:
    with open(path, newline="") as f:
        rows = [r for r in csv.reader(line for line in f if not line.startswith("#"))]
    if not rows:
        raise ValueError(f"{path}: empty")
    body = rows[1:]  # the header names the columns
    try:
        return np.array([[float(v) if v != "" else np.nan for v in r] for r in body], dtype=float).reshape(len(body), -1)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def open_results(path) -> ResultTable:
    """Results from a recording (.mcap) or an `mvalign align` output folder."""
    path = pathlib.Path(path)
    if path.is_dir():
        return read_alignment(path)
    from mvalign.recording import Recording
    return Recording(path).results()
