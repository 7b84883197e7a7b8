"""mvalign-client: status, watch, record, plot and dashboard, against a running mvalignd or a
finished session (a recording or an `mvalign align` output folder)."""

from __future__ import annotations

import argparse
import os
import pathlib
import shutil
import signal
import sys
import time
from typing import Optional

import zmq

from mvalign.live import ControlClient, CurveKeys, DaemonError, Endpoints, KeyFileError, Subscriber, write_key_file
from mvalign.messages import AlignmentResult, Status
from mvalign import topics


def _endpoints(a) -> Endpoints:
    e = Endpoints.on_host(a.host, a.port_base)
    for name in ("control", "results", "status", "preview"):
        if getattr(a, name, None):
            setattr(e, name, getattr(a, name))
    return e


def _curve(a) -> Optional[CurveKeys]:
    if not a.server_key:
        return None
    return CurveKeys.from_file(a.server_key, a.key_file) if a.key_file else CurveKeys(a.server_key)


def cmd_keygen(a) -> int:
    try:
        public = write_key_file(a.out)
    except OSError as e:
        print(f"mvalign-client keygen: {a.out}: {e.strerror}", file=sys.stderr)
        return 1
    print(f"public {public}")
    return 0


def _camera_text(s: Status) -> str:
    # The wire says -1 until there is a camera.
    if s.camera_rotation_sd_deg < 0 or s.camera_position_sd_m < 0:
        return "camera not estimated yet"
    return f"camera sd {s.camera_rotation_sd_deg:.2f} deg / {s.camera_position_sd_m * 100:.1f} cm"


def _residual_text(r: AlignmentResult) -> str:
    # -1 on the wire: no joint has both a detection and a projection (e.g. while acquiring).
    return f"mean residual {r.mean_residual_px:.1f} px" if r.mean_residual_px >= 0 else "no residual yet"


def _status_lines(s: Status) -> list:
    lines = [f"state {s.state}, up {s.uptime_s:.0f} s, lag {s.lag_frames} frames, sync confidence {s.sync_confidence:.2f}, "
             + _camera_text(s)]
    for st in s.streams:
        lines.append(f"  {st['name']:<10} {st['rate_hz']:7.1f} Hz  received {st['received']:>8}  dropped {st['dropped']:>5}  "
                     f"reordered {st['reordered']:>4}  duplicated {st['duplicated']:>4}  rejected {st['rejected']:>4}"
                     + ("  STALLED" if st["stalled"] else ""))
    for lat in s.latencies:
        lines.append(f"  latency {lat['name']:<18} p50 {lat['p50_ms']:8.2f} ms  p99 {lat['p99_ms']:8.2f} ms")
    lines.append(f"  recording: {s.recording_path if s.recording else 'off'}")
    if s.message:
        lines.append(f"  {s.message}")
    return lines


def cmd_status(a) -> int:
    e = _endpoints(a)
    try:
        with ControlClient(e.control, timeout_s=a.timeout, curve=_curve(a)) as c:
            reply = c.state()
    except DaemonError as err:
        print(f"mvalign-client: {err}", file=sys.stderr)
        return 2
    print(f"mvalignd {reply.state}: {reply.message}")
    with Subscriber(e.status, topics.STATUS, curve=_curve(a)) as sub:
        m = sub.receive(timeout_s=a.timeout)
    if m is None:
        print(f"(no Status on {e.status} within {a.timeout:g} s)")
        return 1
    print("\n".join(_status_lines(m.payload)))
    return 0


def cmd_watch(a) -> int:
    """A live text view, redrawn twice a second until Ctrl-C (or --duration)."""
    e = _endpoints(a)
    results = Subscriber(e.results, topics.RESULTS, curve=_curve(a))
    status = Subscriber(e.status, topics.STATUS, curve=_curve(a))
    poller = zmq.Poller()
    poller.register(results.socket, zmq.POLLIN)
    poller.register(status.socket, zmq.POLLIN)
    last_result: Optional[AlignmentResult] = None
    last_status: Optional[Status] = None
    status_at = None
    count, window = 0, []
    start = next_draw = time.monotonic()
    tty = sys.stdout.isatty()
    last_result_at = None
    try:
        while a.duration is None or time.monotonic() - start < a.duration:
            if a.until_idle and last_result_at and time.monotonic() - last_result_at > a.until_idle:
                break
            for sock, _ in poller.poll(100):
                sub = results if sock is results.socket else status
                m = sub.take(sock.recv_multipart())
                if m is None:
                    continue
                if isinstance(m.payload, AlignmentResult):
                    last_result, count = m.payload, count + 1
                    last_result_at = time.monotonic()
                    window.append(last_result_at)
                elif isinstance(m.payload, Status):
                    last_status, status_at = m.payload, time.monotonic()
            now = time.monotonic()
            if now < next_draw:
                continue
            next_draw = now + (0.5 if tty else 2.0)
            window = [t for t in window if now - t < 2.0]
            lines = [f"mvalign-client watch  {e.results}  ({time.strftime('%H:%M:%S')})"]
            # The daemon sends Status every status_period_s (1 s by default): give it 3 s to say something.
            if status_at is None and now - start <= 3:
                lines.append("waiting for mvalignd's first status ...")
            elif status_at is None or now - status_at > 3:
                silent = now - (start if status_at is None else status_at)
                lines.append(f"!! mvalignd is not responding (no status for {silent:.0f} s)")
            h = sum((x.gaps for x in results.health.values()), 0), sum((x.restarts for x in results.health.values()), 0)
            lines.append(f"results: {count} received, {len(window) / 2.0:.1f} /s, {h[0]} gaps, {h[1]} daemon restarts")
            if last_result:
                r = last_result
                mocap = f"mocap {r.mocap_time_s:.3f} s" if r.mocap_time_s == r.mocap_time_s else "no mocap time yet"  # NaN while acquiring
                lines.append(f"  frame {r.video_frame_index}  {mocap}  {r.state}  {_residual_text(r)}  "
                             f"offset ({r.offset_px[0]:.1f}, {r.offset_px[1]:.1f}) px")
            if last_status:
                lines += _status_lines(last_status)
            if tty:  # a screen redrawn in place; into a file or pipe, a few lines every 2 s
                print("\x1b[H\x1b[J" + "\n".join(lines), flush=True)
            else:
                print("\n".join(lines[1:4]), flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        results.close()
        status.close()
    return 0


def cmd_record(a) -> int:
    """Results and status (and preview frames with --with-preview) into an MCAP file, until Ctrl-C."""
    from mvalign.recording import RecordingWriter
    e = _endpoints(a)
    subs = [Subscriber(e.results, topics.RESULTS, curve=_curve(a)), Subscriber(e.status, topics.STATUS, curve=_curve(a))]
    if a.with_preview:
        subs.append(Subscriber(e.preview, topics.PREVIEW, curve=_curve(a)))
    poller = zmq.Poller()
    for s in subs:
        poller.register(s.socket, zmq.POLLIN)
    topic_of = {topics.PREVIEW: topics.VIDEO}
    start = time.monotonic()
    last_result_at = None
    with RecordingWriter(a.out, {"tool": "mvalign-client record", "daemon": e.results}) as w:
        try:
            while a.duration is None or time.monotonic() - start < a.duration:
                if a.until_idle and last_result_at and time.monotonic() - last_result_at > a.until_idle:
                    break
                for sock, _ in poller.poll(100):
                    sub = next(s for s in subs if s.socket is sock)
                    while True:
                        try:
                            parts = sock.recv_multipart(zmq.NOBLOCK)
                        except zmq.Again:
                            break
                        if sub.take(parts) is None:
                            continue
                        topic = parts[0].decode(errors="replace") if len(parts) == 2 else "/unknown"
                        w.write(topic_of.get(topic, topic), parts[-1])
                        if topic == topics.RESULTS:
                            last_result_at = time.monotonic()
        except KeyboardInterrupt:
            pass
        finally:
            for s in subs:
                s.close()
        print(f"recorded {w.count} messages to {a.out}")
    return 0


def _results_to_files(a, what: str, write):
    """(table, paths) of `write(table, a.out, a.fps)` on the results of a.source; None after an error."""
    from mvalign.results import open_results
    try:
        table = open_results(a.source)
        return table, write(table, a.out, a.fps)
    except (OSError, ValueError, RuntimeError) as err:
        print(f"mvalign-client {what}: {err}", file=sys.stderr)
        return None


def cmd_plot(a) -> int:
    from mvalign.plots import plot_all
    done = _results_to_files(a, "plot", plot_all)
    if done is None:
        return 2
    table, paths = done
    print(f"{len(table)} frames from {a.source}")
    print(f"{'joint':<12}{'mean ± sd [px]':>18}{'median':>9}{'located %':>11}")
    for r in table.per_joint():
        print(f"{r['joint']:<12}{r['mean_px']:>9.1f} ± {r['sd_px']:<6.1f}{r['median_px']:>9.1f}{r['located_pct']:>11.1f}")
    for p in paths:
        print(f"wrote {p}")
    return 0


def cmd_export(a) -> int:
    from mvalign.results import write_alignment
    done = _results_to_files(a, "export", write_alignment)
    if done is None:
        return 2
    table, paths = done
    print(f"{len(table)} frames from {a.source}: wrote " + ", ".join(str(p) for p in paths))
    return 0


def cmd_dashboard(a) -> int:
    from mvalign.dashboard.server import live_dashboard, recording_dashboard
    try:
        d = recording_dashboard(a.recording, a.http_port) if a.recording else live_dashboard(_endpoints(a), a.http_port, _curve(a))
    except (OSError, ValueError) as err:
        print(f"mvalign-client dashboard: {err}", file=sys.stderr)
        return 2
    d.start()
    print(f"dashboard on {d.url} ({'recording ' + str(a.recording) if a.recording else 'live'}); Ctrl-C stops it", flush=True)
    d.serve_until_interrupted()
    return 0


def _parsed_option(parse, text, command: str):
    """parse(text) where the option was given (else None); a ValueError is the command's usage
    error: said, and exit 2."""
    if not text:
        return None
    try:
        return parse(text)
    except ValueError as e:
        print(f"mvalign-client {command}: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def _host_port(text: str, default_port: int) -> tuple:
    """'HOST[:PORT]' -> (host, port)."""
    host, _, port = text.partition(":")
    if not host or (port and not (port.isdigit() and 0 < int(port) < 65536)):
        raise ValueError(f"--host {text}: not HOST[:PORT] (a port is 1-65535)")
    return host, int(port) if port else default_port


def cmd_bridge(a) -> int:
    """A studio's mocap stream to MocapFrames for mvalignd (one more of its inputs.endpoints)."""
    import json
    import signal
    from mvalign.bridge.run import BridgeOptions, parse_joint_map, run_bridge
    joints = _parsed_option(parse_joint_map, a.joints, "bridge")
    if a.kind == "lsl":
        if not a.stream:
            print("mvalign-client bridge lsl: give --stream NAME (the LSL stream's name)", file=sys.stderr)
            return 2
        from mvalign.bridge.lsl import LslSource
        source = LslSource(a.stream)
    elif a.kind == "qtm":
        if not a.host:
            print("mvalign-client bridge qtm: give --host HOST[:PORT] (QTM's RT server, port 22223 by default)", file=sys.stderr)
            return 2
        from mvalign.bridge.qtm import QtmSource
        source = QtmSource(*_parsed_option(lambda t: _host_port(t, 22223), a.host, "bridge qtm"))
    elif a.kind == "natnet":
        if not a.host:
            print("mvalign-client bridge natnet: give --host HOST[:PORT] (Motive's NatNet command port, 1510 by default)", file=sys.stderr)
            return 2
        from mvalign.bridge.natnet import NatNetSource
        source = NatNetSource(*_parsed_option(lambda t: _host_port(t, 1510), a.host, "bridge natnet"), bones=a.bones)
    else:  # argparse allows only the kinds above
        return 2
    stopping = []  # Ctrl-C or SIGTERM: stop, and say what was done
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda *_: stopping.append(1))
    o = BridgeOptions(a.publish, a.source or f"bridge-{a.kind}", joints, a.unit, a.rate, a.seconds or 0, a.frames or 0,
                      a.lost_exit or 0, not a.zero_is_a_position)
    summary = run_bridge(source, o, log=lambda m: print(m, file=sys.stderr), stop=lambda: bool(stopping))
    print(json.dumps(summary))
    return summary["exit_code"]


def cmd_detect(a) -> int:
    """A video file to DIR/keypoints.csv, or live: frames from mvalign-capture to KeypointFrames."""
    import json
    from mvalign.detect.detectors import DetectorError, make_detector
    from mvalign.detect.files import VideoError, detect_file
    from mvalign.detect.led import parse_led_region
    from mvalign.detect.live import run_live
    led_region = _parsed_option(parse_led_region, a.led_region, "detect")
    if (a.video is None) == (a.subscribe is None):
        print("mvalign-client detect: give a VIDEO file (with --out DIR) or --subscribe ENDPOINT (with --publish ENDPOINT)", file=sys.stderr)
        return 2
    if a.video is not None and a.out is None:
        print("mvalign-client detect: --out DIR is needed with a video file", file=sys.stderr)
        return 2
    try:
        detector = make_detector(a.detector, video=True, persons=a.persons)
        if a.video is not None:
            summary = detect_file(a.video, a.out, detector, progress=not a.quiet)
        else:
            summary = run_live(a.subscribe, a.publish, detector, keep_all=a.keep_all, source=a.source,
                               idle_exit_s=a.idle_exit, max_frames=a.frames or 0, log=lambda m: print(m, file=sys.stderr),
                               led_region=led_region)
    except (DetectorError, VideoError) as e:
        print(f"mvalign-client detect: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
    print(json.dumps(summary))
    return 0


def _mvalign_program(given: Optional[str]) -> Optional[str]:
    """The mvalign CLI for batch tasks: --mvalign, $MVALIGN_BIN, PATH, or this checkout's build."""
    for candidate in (given, os.environ.get("MVALIGN_BIN"), shutil.which("mvalign"),
                      str(pathlib.Path(__file__).resolve().parents[2] / "build" / "daemon" / "app" / "mvalign")):
        if candidate and pathlib.Path(candidate).is_file():
            return str(pathlib.Path(candidate).resolve())
    return None


def cmd_batch(a) -> int:
    try:
        import distributed  # noqa: F401  (the extra; mvalign.batch imports it when it runs)
        import pyarrow  # noqa: F401
        from mvalign.batch import BatchError, find_sessions, run_batch
    except ImportError as e:
        print(f"mvalign-client batch: {e.name} is missing: pip install './client[batch]'", file=sys.stderr)
        return 2
    program = _mvalign_program(a.mvalign)
    if program is None:
        print("mvalign-client batch: no mvalign program (give --mvalign PATH or set MVALIGN_BIN)", file=sys.stderr)
        return 2
    try:
        sessions = find_sessions(a.source)
    except BatchError as e:
        print(f"mvalign-client batch: {e}", file=sys.stderr)
        return 2
    client = None
    if a.scheduler:
        from dask.distributed import Client
        try:
            client = Client(a.scheduler, timeout=a.connect_timeout)
        except OSError as e:
            print(f"mvalign-client batch: scheduler {a.scheduler}: {e}", file=sys.stderr)
            return 1
    try:
        rows = run_batch(sessions, a.out, program, client=client, workers=a.workers, retries=a.retries, progress=not a.quiet)
    finally:
        if client is not None:
            client.close()
    counts = {k: sum(r["status"] == k for r in rows) for k in ("aligned", "not credible", "failed")}
    print(f"{len(rows)} sessions: {counts['aligned']} aligned, {counts['not credible']} not credible, {counts['failed']} failed; "
          f"summary {a.out / 'summary.csv'} and summary.parquet")
    for r in rows:
        if r["status"] == "failed":
            print(f"  {r['session']}: {r['reason']}", file=sys.stderr)
    return 1 if counts["failed"] else 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="mvalign-client", description=__doc__)
    daemon = argparse.ArgumentParser(add_help=False)
    daemon.add_argument("--host", default="127.0.0.1", help="the daemon's host")
    daemon.add_argument("--port-base", type=int, default=5700, help="control port; results, status, preview follow it")
    for name in ("control", "results", "status", "preview"):
        daemon.add_argument(f"--{name}", help=f"the daemon's {name} endpoint, e.g. tcp://host:port")
    daemon.add_argument("--server-key", help="the daemon's CURVE public key (Z85), if it has one")
    daemon.add_argument("--key-file", type=pathlib.Path, help="this client's CURVE key pair (mvalign-client keygen), "
                        "for a daemon with an allow-list (security.client_keys); default: a new pair each run")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("keygen", help="a new CURVE key pair into a file (mode 0600); prints its public key for the daemon's allow-list")
    p.add_argument("out", type=pathlib.Path)
    p.set_defaults(run=cmd_keygen)
    p = sub.add_parser("status", parents=[daemon], help="the daemon's state and its latest Status")
    p.add_argument("--timeout", type=float, default=3.0)
    p.set_defaults(run=cmd_status)
    p = sub.add_parser("watch", parents=[daemon], help="a live text view of results and health")
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--until-idle", type=float, metavar="S", help="stop once results have come and then none for S seconds")
    p.set_defaults(run=cmd_watch)
    p = sub.add_parser("record", parents=[daemon], help="record results and status to an MCAP file")
    p.add_argument("out", type=pathlib.Path)
    p.add_argument("--with-preview", action="store_true", help="also the preview video frames")
    p.add_argument("--duration", type=float, help="stop after this many seconds")
    p.add_argument("--until-idle", type=float, metavar="S", help="stop once results have come and then none for S seconds")
    p.set_defaults(run=cmd_record)
    p = sub.add_parser("plot", help="PNG plots of a recording or an `mvalign align` output folder")
    p.add_argument("source", type=pathlib.Path)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("plots"))
    p.add_argument("--fps", type=float, default=30.0, help="video frame rate, for the time axis")
    p.set_defaults(run=cmd_plot)
    p = sub.add_parser("export", help="a recording's results as alignment.csv + detected.csv (for mvalign eval / overlay)")
    p.add_argument("source", type=pathlib.Path)
    p.add_argument("--out", type=pathlib.Path, required=True)
    p.add_argument("--fps", type=float, default=30.0, help="video frame rate, written into detected.csv")
    p.set_defaults(run=cmd_export)
    p = sub.add_parser("dashboard", parents=[daemon], help="serve the live dashboard on localhost")
    p.add_argument("--recording", type=pathlib.Path, help="show a recording instead of a live daemon")
    p.add_argument("--http-port", type=int, default=8765)
    p.set_defaults(run=cmd_dashboard)
    p = sub.add_parser("bridge", help="a studio's mocap stream (LSL, Qualisys QTM, OptiTrack NatNet) to MocapFrames for mvalignd")
    p.add_argument("kind", choices=["lsl", "qtm", "natnet"],
                   help="the source: lsl (Lab Streaming Layer), qtm (Qualisys Track Manager's RT server), natnet (OptiTrack Motive, unicast)")
    p.add_argument("--stream", help="lsl: the stream's name")
    p.add_argument("--host", help="qtm: HOST[:PORT] of QTM's RT server (port 22223, little endian); "
                                  "natnet: HOST[:PORT] of Motive's command port (1510)")
    p.add_argument("--bones", choices=["auto", "local", "global"], default="auto",
                   help="natnet: Motive's skeleton coordinates (default: found from the first frame)")
    p.add_argument("--publish", default="tcp://127.0.0.1:5640", help="bound endpoint of the MocapFrames (mvalignd's inputs.endpoints)")
    p.add_argument("--joints", metavar="MAP", help="joint=point,... where the points' names are not joint names (r_shoulder=RSJC,...)")
    p.add_argument("--unit", choices=["m", "cm", "mm"], help="the positions' unit, where the stream does not say")
    p.add_argument("--rate", type=float, help="frames per second, where the stream's nominal rate is 0 (irregular)")
    p.add_argument("--source", help="the Envelope source name (default bridge-KIND)")
    p.add_argument("--seconds", type=float, help="stop after S seconds")
    p.add_argument("--frames", type=int, help="stop after this many frames")
    p.add_argument("--lost-exit", type=float, metavar="S", help="exit 1 when the stream has been gone S seconds (default: wait for it)")
    p.add_argument("--zero-is-a-position", action="store_true", help="a point at exactly 0,0,0 is a position, not a lost marker")
    p.set_defaults(run=cmd_bridge)

    p = sub.add_parser("detect", help="2D joints with MediaPipe Pose: a video file to keypoints.csv, or live frames to mvalignd")
    p.add_argument("video", nargs="?", type=pathlib.Path, help="a video file (then --out DIR)")
    p.add_argument("--out", type=pathlib.Path, help="folder for keypoints.csv (mvalign align --keypoints reads it)")
    p.add_argument("--subscribe", help="live: mvalign-capture's endpoint, e.g. tcp://127.0.0.1:5610")
    p.add_argument("--publish", default="tcp://127.0.0.1:5620", help="live: bound endpoint of the KeypointFrames (mvalignd's inputs.endpoints)")
    p.add_argument("--keep-all", action="store_true", help="live: detect every frame and never drop a result (a file played through the chain)")
    p.add_argument("--source", default="detect0", help="live: the Envelope source name")
    p.add_argument("--idle-exit", type=float, metavar="S", help="live: stop after S seconds without frames")
    p.add_argument("--frames", type=int, help="live: stop after this many frames")
    p.add_argument("--detector", default="mediapipe", help="the detector (mediapipe)")
    p.add_argument("--persons", type=int, default=1, help="live: up to this many people, each with an id kept while seen "
                   "(MediaPipe's Pose per person, on a crop around them); a file's CSV keeps the first")
    p.add_argument("--led-region", metavar="X,Y,W,H", help="live: the sync box's LED in the picture (full-size px); its brightness "
                   "goes with each frame, for mvalignd to read the box's frame code (sync.camera_offset=auto)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_detect)
    p = sub.add_parser("batch", help="align a corpus of sessions as tasks on Dask distributed (pip install './client[batch]')")
    p.add_argument("source", type=pathlib.Path, help="a folder of session folders (as mvalign-sim synth writes them) or a CSV manifest "
                   "(name, mocap, keypoints or video, camera, truth, args)")
    p.add_argument("--out", type=pathlib.Path, required=True, help="a folder per session, summary.csv and summary.parquet")
    p.add_argument("--scheduler", help="an existing Dask scheduler (tcp://host:8786); default: a local cluster")
    p.add_argument("--workers", type=int, help="local cluster: worker processes (default: one per core)")
    p.add_argument("--retries", type=int, default=2, help="times a task that raised is tried again")
    p.add_argument("--connect-timeout", type=float, default=10.0, help="seconds to reach --scheduler")
    p.add_argument("--mvalign", help="the mvalign program (default: $MVALIGN_BIN, PATH, this checkout's build)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=cmd_batch)
    a = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, _interrupt)  # SIGTERM stops watch, record, dashboard as Ctrl-C does
    try:
        return a.run(a)
    except KeyFileError as e:
        print(f"mvalign-client {a.command}: {e}", file=sys.stderr)
        return 2


def _interrupt(signum, frame):
    raise KeyboardInterrupt


if __name__ == "__main__":
    sys.exit(main())
