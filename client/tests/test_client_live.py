"""The client against a real daemon over loopback: the control client, subscribers (gaps,
a daemon restart, asyncio), the mvalign-client commands, and the dashboard in a real headless
browser (Debian's chromium driven by selenium), which saves a screenshot as a test artifact."""

import asyncio
import os
import pathlib
import shutil
import signal
import subprocess
import sys
import threading
import time

import pytest
import zmq
from zmq.utils.monitor import recv_monitor_message

import mvalign
from daemon_tools import Daemon, replay, synth
from mvalign.aio import AsyncControlClient, AsyncSubscriber
from mvalign.dashboard.server import live_dashboard
from sim_tools import ROOT, free_port, program

ARTIFACTS = pathlib.Path(os.environ.get("MVALIGN_ARTIFACTS", ROOT / "build" / "test-artifacts"))


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """40 s of simultaneous session with its video frames (JPEG) in the recording."""
    return synth(tmp_path_factory.mktemp("client_session"), "--duration", "40", "--video-in-recording")


@pytest.fixture
def daemon(session, tmp_path, request):
    d = Daemon(tmp_path, session / "camera.yml")
    request.addfinalizer(d.__exit__)
    return d


def collect(sub, count, timeout_s=30.0, quiet_s=1.0, keep=lambda m: True):
    """Messages (those `keep` takes) until `count` of them (or `quiet_s` without one after that many,
    or the timeout)."""
    out = []
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        m = sub.receive(timeout_s=quiet_s if len(out) >= count else 0.2)
        if m is not None:
            if keep(m):
                out.append(m)
        elif len(out) >= count:
            break
    return out


def committed(m):
    """Results after the first alignment ("acquiring" ones come before it, once per frame)."""
    return m.payload.state == "committed"


def test_control_client_commands(daemon, tmp_path):
    with mvalign.ControlClient(daemon.endpoints.control) as c:
        assert c.state().state in ("acquiring", "idle")
        assert c.stop().ok and c.state().state == "idle"
        assert c.start().ok
        assert c.reset().message.startswith("reset")
        assert "closed" in c.recording_stop().message
        assert str(tmp_path / "again.mcap") in c.recording_start(tmp_path / "again.mcap").message
        with pytest.raises(mvalign.DaemonError, match="load_reference"):
            c.load_reference(tmp_path / "no-such-file.c3d")


def test_control_client_without_a_daemon_says_so_in_time():
    c = mvalign.ControlClient(f"tcp://127.0.0.1:{free_port()}", timeout_s=0.5)
    t0 = time.monotonic()
    with pytest.raises(mvalign.DaemonError, match="is mvalignd running"):
        c.state()
    assert time.monotonic() - t0 < 3
    c.close()


def test_subscribers_get_every_result_and_status(daemon, session):
    with mvalign.Subscriber(daemon.endpoints.results, "/results") as results, \
            mvalign.Subscriber(daemon.endpoints.status, "/status") as status:
        time.sleep(0.5)  # let the subscriptions reach the daemon
        report = replay(session / "session.mcap", daemon.input, "--speed", "20")
        got = collect(results, report["sent"]["/keypoints"], keep=committed)
        statuses = collect(status, 1)
    frames = sorted(m.payload.video_frame_index for m in got)
    assert frames == list(range(report["sent"]["/keypoints"])), "every video frame, once, in order"
    health = results.health["mvalignd"]
    assert health.gaps == 0 and health.restarts == 0 and health.received >= len(frames)
    assert statuses and isinstance(statuses[-1].payload, mvalign.Status)
    table = mvalign.ResultTable.from_results(m.payload for m in got)
    assert len(table) == len(frames) and table.per_joint()[-1]["located_pct"] > 90


def test_a_subscriber_follows_a_restarted_daemon(session, tmp_path, request):
    first = Daemon(tmp_path, session / "camera.yml")
    request.addfinalizer(first.__exit__)
    sub = mvalign.Subscriber(first.endpoints.results, "/results")
    request.addfinalizer(sub.close)
    time.sleep(0.5)
    sent = replay(session / "session.mcap", first.input, "--speed", "20")["sent"]["/keypoints"]
    before = collect(sub, sent, keep=committed)
    assert len(before) == sent
    # The subscriber reconnects by itself, backing off up to reconnect_ivl_max (2 s) while no daemon
    # is there: wait for its handshake with the new daemon rather than for a guessed time.
    monitor = sub.socket.get_monitor_socket(zmq.EVENT_HANDSHAKE_SUCCEEDED)
    request.addfinalizer(lambda: monitor.close(linger=0))
    first.stop()
    (tmp_path / "second").mkdir()
    second = Daemon(tmp_path / "second", session / "camera.yml", ports=first.ports)
    request.addfinalizer(second.__exit__)
    assert monitor.poll(30_000), "the subscriber reconnects to the restarted daemon"
    assert recv_monitor_message(monitor)["event"] == zmq.EVENT_HANDSHAKE_SUCCEEDED
    time.sleep(0.3)  # its subscription reaches the daemon's publisher
    # Read while the replay runs, as a dashboard does: a reconnected subscriber left unread through
    # the replay kept only the last few hundred of its 2200 results (libzmq 4.3.5), though a fresh
    # one keeps them all (rcvhwm 0), as above.
    after = []
    def read_until_quiet(first_wait_s=30.0, quiet_s=10.0):  # quiet: the daemon has committed all
        m = sub.receive(first_wait_s)
        while m is not None:
            if committed(m):
                after.append(m)
            m = sub.receive(quiet_s)
    reader = threading.Thread(target=read_until_quiet)
    reader.start()
    # Timed, the replayer drops what a busy daemon's queue cannot take: count what it sent.
    sent = replay(session / "session.mcap", second.input, "--speed", "20")["sent"]["/keypoints"]
    reader.join()
    assert len(after) == sent, f"results of the new daemon arrive on the same subscriber: {len(after)} of {sent}, {sub.health['mvalignd']}"
    assert sub.health["mvalignd"].restarts == 1


def test_asyncio_subscriber_and_control(daemon, session):
    async def run():
        control = AsyncControlClient(daemon.endpoints.control)
        state = await control.state()
        sub = AsyncSubscriber(daemon.endpoints.results, "/results", idle_timeout_s=20.0)
        await asyncio.sleep(0.5)
        loop = asyncio.get_running_loop()
        replaying = loop.run_in_executor(None, lambda: replay(session / "session.mcap", daemon.input, "--speed", "20"))
        frames = []
        async for m in sub:
            if committed(m):
                frames.append(m.payload.video_frame_index)
            if replaying.done() and len(frames) >= replaying.result()["sent"]["/keypoints"]:
                break
        report = await replaying
        sub.close()
        control.close()
        return state, frames, report
    state, frames, report = asyncio.run(run())
    assert state.ok
    assert sorted(frames) == list(range(report["sent"]["/keypoints"]))


def client(*args, timeout=60):
    return subprocess.run([sys.executable, "-m", "mvalign.cli", *args], capture_output=True, text=True, timeout=timeout)


def endpoint_args(d):
    e = d.endpoints
    return ["--control", e.control, "--results", e.results, "--status", e.status, "--preview", e.preview]


def test_the_client_commands(daemon, session, tmp_path):
    status = client("status", *endpoint_args(daemon))
    assert status.returncode == 0, status.stderr
    assert "mvalignd" in status.stdout and "keypoints" in status.stdout
    # until Ctrl-C, sent once the daemon has digested the whole replay (its end-of-input flush
    # runs the first alignment inline: seconds after the replay on a loaded machine)
    record = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "record", str(tmp_path / "client.mcap"),
                               *endpoint_args(daemon)], stdout=subprocess.PIPE, text=True)
    watch = subprocess.Popen([sys.executable, "-m", "mvalign.cli", "watch", "--duration", "5", *endpoint_args(daemon)],
                             stdout=subprocess.PIPE, text=True)
    time.sleep(1.0)
    report = replay(session / "session.mcap", daemon.input, "--speed", "20")
    watched, _ = watch.communicate(timeout=30)
    daemon.settle(timeout=120)
    record.send_signal(signal.SIGINT)
    recorded, _ = record.communicate(timeout=30)
    assert "results:" in watched and "frame" in watched
    assert "recorded" in recorded
    table = mvalign.Recording(tmp_path / "client.mcap").results()
    assert len(table) == report["sent"]["/keypoints"]
    plot = client("plot", str(tmp_path / "client.mcap"), "--out", str(tmp_path / "plots"), timeout=120)
    assert plot.returncode == 0, plot.stderr
    assert (tmp_path / "plots" / "error_over_time.png").exists()
    # Live results in the offline layout: mvalign eval and mvalign overlay take them.
    export = client("export", str(tmp_path / "client.mcap"), "--out", str(tmp_path / "live"))
    assert export.returncode == 0, export.stderr
    again = mvalign.read_alignment(tmp_path / "live")
    assert list(again.video_frame) == list(table.video_frame)
    assert abs(again.mocap_time_s - table.mocap_time_s).max() < 1e-6 and abs(again.projected_px - table.projected_px).max() < 0.006
    cli = program("mvalign", "daemon/app/mvalign")
    ev = subprocess.run([cli, "eval", "--truth", str(session / "truth.csv"), str(tmp_path / "live")], capture_output=True, text=True, timeout=120)
    assert ev.returncode == 0, ev.stderr
    assert "all joints" in ev.stdout and "Temporal error" in ev.stdout
    ov = subprocess.run([cli, "overlay", "--alignment", str(tmp_path / "live"), "--video", str(session / "video.avi"),
                         "--out", str(tmp_path / "overlay.mp4")], capture_output=True, text=True, timeout=300)
    assert ov.returncode == 0, ov.stderr
    assert f"{len(table)} aligned" in ov.stdout and (tmp_path / "overlay.mp4").stat().st_size > 10000
    gone = client("status", "--control", f"tcp://127.0.0.1:{free_port()}", "--timeout", "0.5")
    assert gone.returncode == 2 and "is mvalignd running" in gone.stderr


def chromium():
    browser, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not browser or not driver:
        pytest.skip("Debian's chromium and chromium-driver are not installed (.ci/debian-packages.txt lists them)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage", "--window-size=1600,1000"):
        options.add_argument(flag)
    return webdriver.Chrome(service=Service(executable_path=driver), options=options)


def test_dashboard_in_a_headless_browser(daemon, session, request):
    dash = live_dashboard(daemon.endpoints, port=free_port()).start()
    request.addfinalizer(dash.stop)
    browser = chromium()
    request.addfinalizer(browser.quit)
    browser.get(dash.url)

    def js(expr):
        return browser.execute_script(f"return {expr};")

    time.sleep(0.5)
    # At 2 x the first alignment (after 20 s of video, a few seconds of search) leaves seconds of
    # tracking to watch the warp grow, even on a loaded machine; at 4 x it arrived with the last frames.
    replaying = threading.Thread(target=replay, args=(session / "session.mcap", daemon.input, "--speed", "2"),
                                 kwargs={"topics": "/mocap,/keypoints,/video"})
    replaying.start()
    seen_frames, seen_images, warp_points = set(), set(), []
    deadline = time.monotonic() + 40
    def warp_reach():  # the plot is thinned to at most 1200 points, so its reach is what grows
        return {p for p in warp_points if p}

    while time.monotonic() < deadline and (len(seen_frames) < 5 or len(seen_images) < 2 or len(warp_reach()) < 3):
        label = js("document.getElementById('frame-label').textContent")
        if label.startswith("frame "):
            seen_frames.add(label)
        image = js("document.body.dataset.imageFrame")
        if image:
            seen_images.add(image)
        warp_points.append(js("document.getElementById('warp').dataset.lastX"))
        time.sleep(0.3)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    shot = ARTIFACTS / "dashboard.png"
    browser.save_screenshot(str(shot))
    replaying.join(timeout=60)
    assert len(seen_frames) >= 5, f"the frame on show moves on: {sorted(seen_frames)}"
    assert len(seen_images) >= 2, "preview images arrive and are drawn"
    assert len(warp_reach()) >= 3, f"the warp plot reaches further: {warp_points[-5:]}"
    health = js("document.getElementById('health').textContent")
    assert "keypoints" in health and "latency" in health
    assert shot.stat().st_size > 10000
    # The daemon goes away: the page says so.
    daemon.stop()
    deadline = time.monotonic() + 10
    banner = ""
    while time.monotonic() < deadline and "not responding" not in banner:
        time.sleep(0.5)
        banner = js("document.getElementById('banner').textContent")
    assert "mvalignd is not responding" in banner
    browser.save_screenshot(str(ARTIFACTS / "dashboard-daemon-gone.png"))


def test_curve_keys(session, tmp_path, request):
    keys = subprocess.run([program("mvalignd", "daemon/app/mvalignd"), "--curve-keypair"],
                          capture_output=True, text=True, timeout=30)
    assert keys.returncode == 0, keys.stderr
    public, secret = (line.split()[1] for line in keys.stdout.splitlines())
    d = Daemon(tmp_path, session / "camera.yml", f'security.curve_secret_key="{secret}"')
    request.addfinalizer(d.__exit__)
    curve = mvalign.CurveKeys(public)
    with mvalign.ControlClient(d.endpoints.control, curve=curve) as c:
        assert c.state().ok
    with mvalign.ControlClient(d.endpoints.control, timeout_s=1.0) as plain:
        with pytest.raises(mvalign.DaemonError):
            plain.state()  # without the daemon's key there is no session at all
    with mvalign.Subscriber(d.endpoints.results, "/results", curve=curve) as results, \
            mvalign.Subscriber(d.endpoints.results, "/results") as eavesdropper:
        time.sleep(0.5)
        sent = replay(session / "session.mcap", d.input, "--speed", "20")["sent"]["/keypoints"]
        assert len(collect(results, sent, keep=committed)) == sent
        assert eavesdropper.receive(timeout_s=0.5) is None
    bad = subprocess.run([program("mvalignd", "daemon/app/mvalignd"), "--check-config", "--set", 'security.curve_secret_key="short"',
                          "--set", f"camera.calibration={session / 'camera.yml'}"], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and "security.curve_secret_key" in bad.stderr


def test_curve_allow_lists_for_outputs_and_commands(session, tmp_path, request):
    """With CURVE on and allow-lists, a listed client subscribes and asks the state; only a key on
    the control list commands; an unlisted key gets nothing at all. The daemon counts and names
    both refusals in its Status. A key file others can read is refused by the daemon and the client."""
    mvalignd, client = program("mvalignd", "daemon/app/mvalignd"), [sys.executable, "-m", "mvalign.cli"]
    server_key = tmp_path / "server.key"
    made = subprocess.run([mvalignd, "--curve-keypair", str(server_key)], capture_output=True, text=True, timeout=30)
    assert made.returncode == 0, made.stderr
    server_public = made.stdout.split()[1]
    assert server_key.stat().st_mode & 0o777 == 0o600 and "secret-key" in server_key.read_text()
    keys = {}
    for name in ("viewer", "operator", "stranger"):
        out = subprocess.run([*client, "keygen", str(tmp_path / f"{name}.key")], capture_output=True, text=True, timeout=30)
        assert out.returncode == 0, out.stderr
        keys[name] = out.stdout.split()[1]
    d = Daemon(tmp_path, session / "camera.yml", f'security.curve_key_file="{server_key}"',
               f'security.client_keys=["{keys["viewer"]}"]', f'security.control_keys=["{keys["operator"]}"]')
    request.addfinalizer(d.__exit__)
    as_ = {n: mvalign.CurveKeys.from_file(server_public, tmp_path / f"{n}.key") for n in keys}
    with mvalign.ControlClient(d.endpoints.control, curve=as_["viewer"]) as viewer:
        assert viewer.state().ok
        refused = viewer.request("stop", check=False)
        assert not refused.ok and "security.control_keys" in refused.message
    with mvalign.ControlClient(d.endpoints.control, curve=as_["operator"]) as operator:
        assert operator.stop().ok and operator.start().ok
    with mvalign.ControlClient(d.endpoints.control, curve=as_["stranger"], timeout_s=1.0) as stranger:
        with pytest.raises(mvalign.DaemonError):
            stranger.state()
    with mvalign.Subscriber(d.endpoints.results, "/results", curve=as_["viewer"]) as results, \
            mvalign.Subscriber(d.endpoints.results, "/results", curve=as_["stranger"]) as eavesdropper, \
            mvalign.Subscriber(d.endpoints.status, "/status", curve=as_["operator"]) as status:
        time.sleep(0.5)
        sent = replay(session / "session.mcap", d.input, "--speed", "20")["sent"]["/keypoints"]
        assert len(collect(results, sent, keep=committed)) == sent
        assert eavesdropper.receive(timeout_s=0.5) is None
        message = collect(status, 2, timeout_s=4.0)[-1].payload.message
    assert "connections refused x" in message and keys["stranger"] in message, message
    assert "commands refused x1" in message and keys["viewer"] in message, message
    # Secret keys that others can read are refused, by name.
    server_key.chmod(0o644)
    bad = subprocess.run([mvalignd, "--check-config", "--set", f'security.curve_key_file="{server_key}"',
                          "--set", f"camera.calibration={session / 'camera.yml'}"], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and "mode 0644" in bad.stderr and str(server_key) in bad.stderr, bad.stderr
    (tmp_path / "viewer.key").chmod(0o640)
    bad = subprocess.run([*client, "status", "--server-key", server_public, "--key-file", str(tmp_path / "viewer.key"),
                          "--control", d.endpoints.control], capture_output=True, text=True, timeout=30)
    assert bad.returncode == 2 and "mode 0640" in bad.stderr, bad.stderr
