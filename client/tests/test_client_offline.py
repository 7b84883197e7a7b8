"""The client library without a daemon: the result table (from messages, from `mvalign align`
output), recordings written and read (also cut off), gap and restart detection, preview images,
plots and the plot command."""

import json
import pathlib
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest

import mvalign
import mvalign.encoders
from mvalign.images import browser_image, png, to_rgb
from mvalign.live import StreamHealth
from mvalign.plots import plot_all
from sim_tools import program

ROOT = pathlib.Path(__file__).resolve().parents[2]
GOLDEN = ROOT / "tests" / "data" / "golden"
J = mvalign.JOINT_COUNT


def golden(name):
    return (GOLDEN / f"{name}.mva").read_bytes()


def test_result_table_from_messages_matches_the_golden_result():
    r = mvalign.decode(golden("alignment_result")).payload
    t = mvalign.ResultTable.from_results([r])
    assert len(t) == 1 and t.video_frame[0] == r.video_frame_index
    assert t.projected_px.shape == (1, J, 2) and np.allclose(t.projected_px[0], r.projected_px)
    undetected = r.confidence <= 0
    assert np.all(np.isnan(t.detected_px[0][undetected])) and np.allclose(t.detected_px[0][~undetected], r.detected_px[~undetected])
    assert np.array_equal(np.isnan(t.residual_px[0]), r.residual_px < 0)


def test_result_table_orders_frames_and_keeps_the_last_of_a_repeat():
    r = mvalign.decode(golden("alignment_result")).payload
    a, b, c = (mvalign.AlignmentResult(**{**r.__dict__, "video_frame_index": i, "mocap_time_s": t}) for i, t in ((5, 1.0), (2, 0.5), (5, 1.5)))
    t = mvalign.ResultTable.from_results([a, b, c])
    assert list(t.video_frame) == [2, 5] and list(t.mocap_time_s) == [0.5, 1.5]
    assert t.at(5) == 1 and t.at(3) is None


def write_align_output(folder: pathlib.Path, n=20):
    """A small folder laid out as `mvalign align` writes it, with known values."""
    folder.mkdir()
    names = mvalign.JOINT_NAMES
    header = ["video_frame", "mocap_time_s"] + [f"{j}_{a}" for j in names for a in "xy"]
    rows = [[i, 0.1 * i] + [100 + i + j for j in range(2 * J)] for i in range(n)]
    (folder / "alignment.csv").write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    frames = [{"video_frame": i, "mocap_time_s": 0.1 * i, "residual_px": [float(j) if j else -1.0 for j in range(J)],
               "flags": [1] * J, "confidence": [0.0] + [0.9] * (J - 1)} for i in range(n)]
    (folder / "alignment.json").write_text(json.dumps({"format": "mvalign-alignment", "frames": frames}))
    det_header = ["frame"] + [f"{j}_{a}" for j in names for a in "xyc"]
    det = [[i] + sum(([50.0 + j, 60.0 + j, 0.0 if j == 0 else 0.9] for j in range(J)), []) for i in range(n)]
    (folder / "detected.csv").write_text("# rate_hz: 30\n" + ",".join(det_header) + "\n" + "\n".join(",".join(map(str, r)) for r in det) + "\n")


def test_read_alignment_output_folder(tmp_path):
    write_align_output(tmp_path / "out")
    t = mvalign.read_alignment(tmp_path / "out")
    assert len(t) == 20 and t.mocap_time_s[3] == pytest.approx(0.3)
    assert t.projected_px[2, 1, 0] == 102 + 2 and t.projected_px[2, 1, 1] == 102 + 3
    assert np.isnan(t.residual_px[0, 0]) and t.residual_px[0, 5] == 5
    assert np.isnan(t.detected_px[4, 0]).all() and list(t.detected_px[4, 3]) == [53.0, 63.0]
    rows = {r["joint"]: r for r in t.per_joint()}
    assert rows["r_elbow"]["mean_px"] == 1 and rows["r_shoulder"]["located_pct"] == 0
    assert rows["all"]["located_pct"] == pytest.approx(100 * 13 / 14)


def test_read_alignment_names_what_is_wrong(tmp_path):
    with pytest.raises(FileNotFoundError, match="alignment.csv"):
        mvalign.read_alignment(tmp_path)
    (tmp_path / "alignment.csv").write_text("video_frame,mocap_time_s\n0,1.0\n")
    with pytest.raises(ValueError, match="columns"):
        mvalign.read_alignment(tmp_path)


def test_recording_round_trip_and_a_cut_off_file(tmp_path):
    path = tmp_path / "r.mcap"
    r = mvalign.decode(golden("alignment_result")).payload
    with mvalign.RecordingWriter(path, {"test": "yes"}) as w:
        for i in range(50):
            from_golden = golden("alignment_result")
            w.write("/results", from_golden, log_time_ns=1000 + i)
        w.write("/status", golden("status"), log_time_ns=2000)
    rec = mvalign.Recording(path)
    records = list(rec.records())
    assert [x.topic for x in records].count("/results") == 50 and records[-1].topic == "/status"
    assert not rec.truncated and rec.undecodable == 0
    assert len(rec.results()) == 1 and rec.results().video_frame[0] == r.video_frame_index  # all 50 are the same frame
    assert len(rec.statuses()) == 1
    # mvalign's own reader takes what the client writes
    inspect = subprocess.run([program("mvalign", "daemon/app/mvalign"), "inspect", str(path)], capture_output=True, text=True, timeout=60)
    assert inspect.returncode == 0, inspect.stderr
    assert "/results" in inspect.stdout and "50" in inspect.stdout
    # A crash: the file ends mid-record. Everything before the cut is read.
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    rec = mvalign.Recording(cut)
    got = list(rec.records())
    assert 5 < len(got) < 50 and rec.truncated


def test_stream_health_counts_gaps_and_restarts():
    h = StreamHealth()
    assert [h.on(s) for s in (0, 1, 2, 5, 6)] == ["ok", "ok", "ok", "gap", "ok"]
    assert h.gaps == 1 and h.missed == 2
    assert h.on(4) == "old" and h.last_seq == 6
    assert h.on(0) == "restart" and h.restarts == 1
    assert h.on(1) == "ok" and h.received == 8


def test_preview_images():
    v = mvalign.decode(golden("video_frame")).payload
    w, h = 4, 3
    rgb = (np.arange(w * h * 3) % 251).astype(np.uint8).reshape(h, w, 3)
    for fmt, data, expect in (("rgb8", rgb.tobytes(), rgb), ("bgr8", rgb[:, :, ::-1].tobytes(), rgb),
                              ("gray8", rgb[:, :, 0].tobytes(), np.repeat(rgb[:, :, :1], 3, axis=2))):
        f = mvalign.VideoFrame(**{**v.__dict__, "width": w, "height": h, "pixel_format": fmt, "stride_bytes": 0, "data": data})
        assert np.array_equal(to_rgb(f), expect), fmt
        mime, body = browser_image(f)
        assert mime == "image/png" and body.startswith(b"\x89PNG")
    # The PNG decodes back to the pixels (IDAT is zlib of filter byte + row).
    body = png(rgb)
    idat_len = struct.unpack(">I", body[33:37])[0]
    raw = zlib.decompress(body[41:41 + idat_len])
    assert np.array_equal(np.frombuffer(raw, np.uint8).reshape(h, 1 + 3 * w)[:, 1:].reshape(h, w, 3), rgb)
    # Planar YUV shows its luma; Bayer each 2x2 cell as one colour pixel.
    i420 = mvalign.VideoFrame(**{**v.__dict__, "width": 4, "height": 2, "pixel_format": "i420", "stride_bytes": 0, "data": bytes(range(12))})
    assert to_rgb(i420)[1, 2].tolist() == [6, 6, 6]
    mosaic = np.zeros((2, 4), np.uint8)
    mosaic[0, 0::2], mosaic[1, 1::2] = 200, 90   # RGGB: red top left, blue bottom right
    rggb = mvalign.VideoFrame(**{**v.__dict__, "width": 4, "height": 2, "pixel_format": "bayer_rggb8", "stride_bytes": 0, "data": mosaic.tobytes()})
    assert to_rgb(rggb).shape == (1, 2, 3) and to_rgb(rggb)[0, 0].tolist() == [200, 0, 90]
    jpeg = mvalign.VideoFrame(**{**v.__dict__, "pixel_format": "jpeg", "data": b"\xff\xd8jpeg"})
    assert browser_image(jpeg) == ("image/jpeg", b"\xff\xd8jpeg")
    assert browser_image(mvalign.VideoFrame(**{**v.__dict__, "pixel_format": "h264"})) is None


def test_plots_and_the_plot_command(tmp_path):
    write_align_output(tmp_path / "out")
    paths = plot_all(mvalign.read_alignment(tmp_path / "out"), tmp_path / "plots")
    assert [p.name for p in paths] == ["warp.png", "error_over_time.png", "per_joint.png"]
    assert all(p.read_bytes().startswith(b"\x89PNG") and p.stat().st_size > 5000 for p in paths)
    cli = [sys.executable, "-m", "mvalign.cli"]
    done = subprocess.run(cli + ["plot", str(tmp_path / "out"), "--out", str(tmp_path / "p2")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "r_elbow" in done.stdout and (tmp_path / "p2" / "warp.png").exists()
    bad = subprocess.run(cli + ["plot", str(tmp_path / "missing"), "--out", str(tmp_path / "p3")], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "missing" in bad.stderr


def test_the_packaged_binary_schema_is_the_one_the_build_makes():
    built = pathlib.Path(program("mvalign", "daemon/app/mvalign")).parents[2] / "proto" / "gen" / "mvalign.bfbs"
    if not built.exists():
        pytest.skip(f"{built} not built")
    assert mvalign.recording.binary_schema() == built.read_bytes(), "run client/regenerate_proto.sh"


def test_the_dashboard_serves_a_recording(tmp_path):
    import urllib.request
    from mvalign.dashboard.server import recording_dashboard
    from sim_tools import free_port
    r = mvalign.decode(golden("alignment_result")).payload
    v = mvalign.decode(golden("video_frame")).payload
    path = tmp_path / "session.mcap"
    with mvalign.RecordingWriter(path) as w:
        w.write("/results", golden("alignment_result"))
        w.write("/status", golden("status"))
        w.write("/video", golden("video_frame"))
    d = recording_dashboard(path, port=free_port()).start()
    try:
        def get(url):
            with urllib.request.urlopen(d.url + url, timeout=10) as f:
                return f.headers.get("Content-Type"), f.read()
        kind, page = get("")
        assert kind.startswith("text/html") and b"<canvas id=\"video\"" in page
        summary = json.loads(get("api/summary")[1])
        assert summary["mode"] == "recording" and summary["frames"] == 1 and summary["first"] == r.video_frame_index
        assert summary["status"]["state"] and summary["daemon"] is None and len(summary["per_joint"]) == J
        frame = json.loads(get(f"api/frame?index={r.video_frame_index}")[1])
        assert frame["video_frame"] == r.video_frame_index and len(frame["projected"]) == 2 * J
        assert frame["image_frame"] == v.index
        assert get(f"api/image?index={v.index}") == browser_image(v)  # the golden frame is gray8: a PNG
        assert get("app.js")[0].startswith("text/javascript")
    finally:
        d.stop()


def test_enum_names_come_from_the_generated_schema_and_errors_share_a_root():
    from mvalign import messages
    from mvalign.proto.PixelFormat import PixelFormat
    from mvalign.proto.ResultState import ResultState
    assert messages.PIXEL_FORMATS[PixelFormat.BayerRggb8] == "bayer_rggb8" and messages.PIXEL_FORMATS[PixelFormat.H264] == "h264"
    assert messages.RESULT_STATES[ResultState.Committed] == "committed"
    request = mvalign.encoders.encode_control_request(1, 0, "test", 7, "recording_start")  # encoding by a generated name
    assert mvalign.decode(request).payload.command == "recording_start"
    for error in (mvalign.DecodeError, mvalign.DaemonError):
        assert issubclass(error, mvalign.MvalignError)
    with pytest.raises(mvalign.MvalignError):
        mvalign.decode(b"not an envelope")
    assert (pathlib.Path(mvalign.__file__).parent / "py.typed").exists()


def test_watch_says_what_is_not_there_yet_instead_of_sentinels():
    from types import SimpleNamespace
    from mvalign import cli
    status = SimpleNamespace(state="acquiring", uptime_s=2.0, lag_frames=60, sync_confidence=0.0, camera_rotation_sd_deg=-1.0,
                             camera_position_sd_m=-1.0, streams=[], latencies=[], recording=False, recording_path="", message="")
    text = "\n".join(cli._status_lines(status))
    assert "camera not estimated yet" in text and "-1.00" not in text and "-100" not in text
    status.camera_rotation_sd_deg, status.camera_position_sd_m = 0.25, 0.031
    assert "camera sd 0.25 deg / 3.1 cm" in "\n".join(cli._status_lines(status))
    assert cli._residual_text(SimpleNamespace(mean_residual_px=-1.0)) == "no residual yet"
    assert cli._residual_text(SimpleNamespace(mean_residual_px=4.25)) == "mean residual 4.2 px"
