"""A corpus of recordings aligned as tasks on Dask distributed (`mvalign-client batch`).

Each session (mocap + keypoints or a video, a camera, optional ground truth) is one task that
runs `mvalign align` (after `mvalign-client detect` for a video) and `mvalign eval` where there is
truth, in a scratch folder that is renamed into place when it is complete: a task that dies part
way leaves nothing behind but scratch, and a task run twice (its worker died after the work was
done) keeps the first result. Tasks run on a local cluster by default or on an existing
scheduler. A session that fails is a row with its reason, never lost; a rerun skips the sessions
that have a result and tries the failed ones again. One summary table (CSV and Parquet) holds a
row per session: the warp, the camera, the residuals, the errors, the time taken and the reason
of a failure."""

from __future__ import annotations

import csv
import json
import os
import pathlib
import shutil
import socket
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass, field
from typing import Callable, Iterable, Optional

from mvalign.errors import MvalignError

ROW_FILE = "row.json"          # in a session's output folder: its summary row, written last
SCRATCH = ".scratch"           # under the output folder: tasks at work (removed when a run ends)
MOCAP_NAMES = ("mocap.c3d", "mocap.trc", "mocap.bvh", "mocap.csv")
VIDEO_NAMES = ("video.mp4", "video.avi", "video.mkv", "video.mov")


class BatchError(MvalignError, ValueError):
    """A manifest or folder that does not describe sessions."""


@dataclass
class Session:
    name: str
    mocap: str
    keypoints: str = ""          # keypoints CSV or OpenPose folder; or
    video: str = ""              # a video, detected first (needs the [detect] extra on the workers)
    camera: str = ""
    truth: str = ""
    args: list = field(default_factory=list)  # more `mvalign align` arguments


def _first(folder: pathlib.Path, names) -> str:
    return next((str(folder / n) for n in names if (folder / n).exists()), "")


def session_in_folder(folder: pathlib.Path) -> Optional[Session]:
    """A folder as `mvalign-sim synth` writes it (mocap.c3d, keypoints.csv, camera.yml, truth.csv)."""
    mocap = _first(folder, MOCAP_NAMES)
    keypoints = _first(folder, ("keypoints.csv", "openpose"))
    video = "" if keypoints else _first(folder, VIDEO_NAMES)
    if not mocap or not (keypoints or video):
        return None
    return Session(folder.name, mocap, keypoints, video, _first(folder, ("camera.yml", "camera.toml")), _first(folder, ("truth.csv",)))


def read_manifest(path: pathlib.Path) -> list:
    """A CSV manifest: name, mocap, keypoints or video, camera, truth, args (space-separated), paths
    relative to the manifest's folder."""
    base = path.parent
    sessions = []
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        if not reader.fieldnames or "mocap" not in reader.fieldnames:
            raise BatchError(f"{path}: a manifest needs a header with at least name, mocap and keypoints or video")
        for n, row in enumerate(reader, 2):
            def at(key):
                v = (row.get(key) or "").strip()
                return str((base / v).resolve()) if v else ""
            name = (row.get("name") or "").strip() or pathlib.Path(row["mocap"]).stem
            if not row.get("mocap") or not (row.get("keypoints") or row.get("video")):
                raise BatchError(f"{path}:{n}: session {name!r} needs mocap and keypoints or video")
            sessions.append(Session(name, at("mocap"), at("keypoints"), at("video"), at("camera"), at("truth"),
                                    (row.get("args") or "").split()))
    return sessions


def find_sessions(source) -> list:
    """Sessions of a manifest (CSV) or of a folder of session folders (or one session folder)."""
    source = pathlib.Path(source)
    if source.is_file():
        sessions = read_manifest(source)
    elif source.is_dir():
        one = session_in_folder(source)
        sessions = [one] if one else [s for d in sorted(source.iterdir()) if d.is_dir() and (s := session_in_folder(d))]
    else:
        raise BatchError(f"{source}: no such manifest or folder")
    if not sessions:
        raise BatchError(f"{source}: no sessions (a folder of session folders with mocap.* and keypoints.csv or video.*, or a CSV manifest)")
    names = [s.name for s in sessions]
    if len(set(names)) != len(names):
        raise BatchError(f"{source}: session names repeat: {sorted(n for n in set(names) if names.count(n) > 1)}")
    return sessions


# ---- one task (runs on a worker) -------------------------------------------------------------

def _tail(text: str, lines: int = 3) -> str:
    return " / ".join(l.strip() for l in text.strip().splitlines()[-lines:])


def _row_from(session: Session, folder: pathlib.Path, code: int, seconds: float, reason: str) -> dict:
    row = {"session": session.name, "status": "failed" if reason else ("aligned" if code == 0 else "not credible"),
           "reason": reason, "seconds": round(seconds, 3), "worker": f"{socket.gethostname()}:{os.getpid()}"}
    a = json.loads((folder / "alignment.json").read_text()) if (folder / "alignment.json").exists() else {}
    g, cam, pairing = a.get("global_temporal", {}), a.get("camera", {}), a.get("pairing", {})
    pose = cam.get("cam_from_world", {})
    row.update({
        "frames": len(a.get("frames", [])), "credible": a.get("credibility", {}).get("credible"),
        "together": pairing.get("together"), "warp_offset_s": g.get("offset_s"), "warp_scale": g.get("scale"),
        "warp_drift_ppm": g.get("drift_ppm"), "warp_confidence": g.get("confidence"),
        "camera_qw": pose.get("qw"), "camera_qx": pose.get("qx"), "camera_qy": pose.get("qy"), "camera_qz": pose.get("qz"),
        "camera_tx_m": pose.get("tx_m"), "camera_ty_m": pose.get("ty_m"), "camera_tz_m": pose.get("tz_m"),
        "camera_rotation_sd_deg": cam.get("rotation_sd_deg"), "camera_position_sd_m": cam.get("position_sd_m"),
        "residual_mean_px": cam.get("mean_distance_px"), "inlier_fraction": cam.get("inlier_fraction"),
    })
    e = json.loads((folder / "eval.json").read_text()) if (folder / "eval.json").exists() else {}
    row.update({
        "spatial_mean_px": e.get("spatial_px", {}).get("mean"), "spatial_median_px": e.get("spatial_px", {}).get("median"),
        "detections_mean_px": e.get("detections_px", {}).get("mean"),
        "temporal_median_ms": e.get("temporal_ms", {}).get("median_abs"), "temporal_max_ms": e.get("temporal_ms", {}).get("max_abs"),
    })
    return row


def run_session(session: Session, out: str, mvalign_bin: str, timeout_s: float = 3600) -> dict:
    """Aligns one session into out/<name>/ (and evaluates it against its truth); returns its row.
    Already done (out/<name>/row.json): that row, untouched."""
    out_dir = pathlib.Path(out)
    final = out_dir / session.name
    if (earlier := _row_of(final)) is not None and earlier.get("status") != "failed":
        return earlier
    work = out_dir / SCRATCH / f"{session.name}-{uuid.uuid4().hex[:8]}"
    work.mkdir(parents=True)
    t0 = time.monotonic()
    code, reason = 0, ""
    try:
        keypoints = session.keypoints
        if session.video:
            det = subprocess.run([sys.executable, "-m", "mvalign.cli", "detect", session.video, "--out", str(work / "detect"), "--quiet"],
                                 capture_output=True, text=True, timeout=timeout_s)
            if det.returncode != 0:
                reason = f"detect: {_tail(det.stderr)}"
            keypoints = str(work / "detect" / "keypoints.csv")
        if not reason:
            cmd = [mvalign_bin, "align", "--mocap", session.mocap, "--keypoints", keypoints, "--out", str(work), *session.args]
            if session.camera:
                cmd += ["--camera", session.camera]
            run = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)
            (work / "align.log").write_text(run.stdout + run.stderr)
            code = run.returncode
            if code not in (0, 3):  # 3: aligned, not credible (a result, said in its row)
                reason = f"mvalign align exit {code}: {_tail(run.stderr)}"
        if not reason and session.truth:
            ev = subprocess.run([mvalign_bin, "eval", "--truth", session.truth, str(work)], capture_output=True, text=True, timeout=timeout_s)
            (work / "eval.txt").write_text(ev.stdout + ev.stderr)
            if ev.returncode != 0:
                reason = f"mvalign eval exit {ev.returncode}: {_tail(ev.stderr)}"
    except subprocess.TimeoutExpired as e:
        reason = f"timed out after {e.timeout:.0f} s"
    row = _row_from(session, work, code, time.monotonic() - t0, reason)
    (work / ROW_FILE).write_text(json.dumps(row, indent=1))
    # Into place in one rename: a twin that finished first keeps its folder, and this is dropped.
    if final.exists() and (_row_of(final) or {}).get("status", "failed") == "failed":
        shutil.rmtree(final, ignore_errors=True)  # a failed attempt (of an earlier run), tried again
    try:
        os.rename(work, final)
    except OSError:
        shutil.rmtree(work, ignore_errors=True)
        return _row_of(final) or row
    return row


def _row_of(folder: pathlib.Path) -> Optional[dict]:
    try:
        return json.loads((folder / ROW_FILE).read_text())
    except (OSError, ValueError):
        return None


# ---- the run ----------------------------------------------------------------------------------

def done_rows(sessions: Iterable[Session], out: pathlib.Path) -> dict:
    """Rows of sessions that have a result from an earlier run (failed ones are tried again)."""
    rows = {}
    for s in sessions:
        row = _row_of(out / s.name)
        if row is not None and row.get("status") != "failed":
            rows[s.name] = row
    return rows


def write_summary(rows: list, out: pathlib.Path) -> tuple:
    """out/summary.csv and out/summary.parquet, a row per session in the manifest's order."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    csv_path, parquet_path = out / "summary.csv", out / "summary.parquet"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        w.writerows(rows)
    import pyarrow as pa
    import pyarrow.parquet as pq
    pq.write_table(pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows]), parquet_path)
    return csv_path, parquet_path


class Progress:
    """A progress bar on a terminal (stderr), or a line per session elsewhere."""

    def __init__(self, total: int, stream=sys.stderr, enabled: bool = True):
        self.total, self.done, self.failed, self.stream, self.enabled = total, 0, 0, stream, enabled
        self.t0 = time.monotonic()

    def add(self, row: dict) -> None:
        self.done += 1
        self.failed += row.get("status") == "failed"
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / max(1, self.total))
        text = (f"[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} sessions, {self.failed} failed, "
                f"{time.monotonic() - self.t0:.0f} s: {row['session']} {row['status']}")
        if self.stream.isatty():
            print("\r" + text, end="" if self.done < self.total else "\n", file=self.stream, flush=True)
        else:
            print(text, file=self.stream, flush=True)


def run_batch(sessions: list, out, mvalign_bin: str, client=None, workers: Optional[int] = None, retries: int = 2,
              progress: bool = True, on_row: Optional[Callable[[dict, int], None]] = None) -> list:
    """Aligns every session not done yet on `client` (a dask.distributed Client), or on a local
    cluster of `workers` processes; writes the summary; returns the rows (manifest order)."""
    from dask.distributed import Client, LocalCluster, as_completed

    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = done_rows(sessions, out)
    todo = [s for s in sessions if s.name not in rows]
    own = None
    if client is None and todo:
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True,
                               dashboard_address=None, silence_logs=40)
        own = client = Client(cluster)
    bar = Progress(len(sessions), enabled=progress)
    for r in rows.values():
        bar.add({**r, "status": r["status"] + " (earlier run)"})
    try:
        # A task is retried when it raises; when its worker dies the scheduler runs it elsewhere.
        futures = [client.submit(run_session, s, str(out), mvalign_bin, key=f"mvalign-align-{s.name}-{uuid.uuid4().hex[:6]}",
                                 retries=retries, pure=False) for s in todo]
        by_key = {f.key: s for f, s in zip(futures, todo)}
        for f in as_completed(futures):
            s = by_key[f.key]
            try:
                row = f.result()
            except Exception as e:  # retries used up, or the scheduler gave up on it (KilledWorker)
                row = {"session": s.name, "status": "failed", "reason": f"{type(e).__name__}: {e}"}
            rows[s.name] = row
            bar.add(row)
            if on_row:
                on_row(row, len(rows))
    finally:
        if own is not None:
            cluster = own.cluster
            own.close()
            cluster.close()
        shutil.rmtree(out / SCRATCH, ignore_errors=True)
    ordered = [rows[s.name] for s in sessions]
    write_summary(ordered, out)
    return ordered


def run_sequential(sessions: list, out, mvalign_bin: str) -> list:
    """The same tasks one after the other in this process (the benchmark's baseline)."""
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows = [run_session(s, str(out), mvalign_bin) for s in sessions]
    shutil.rmtree(out / SCRATCH, ignore_errors=True)
    write_summary(rows, out)
    return rows

