"""GigE Vision through mvalign-capture, on Aravis' loopback fake camera: 60 s at 30 fps through
`aravis:` (GenICam directly) and through `gst:aravissrc`, every frame counted and in order; and a
camera that dies mid-stream, reported in Status, reopened when it returns, nothing recorded lost.

GigE Vision is UDP: on a loaded 2-core host a frame can be lost even over loopback (CI saw one in
1800). What must hold is the accounting: a lost frame is a gap in the camera's frame ids, counted
in the next frame's dropped_before and in the report's source_dropped, never silent."""

import numpy as np

import mvalign
from capture_tools import FAKE_CAMERA, Capture, FakeGigECamera, without_net_raw

SECONDS, RATE = 60, 30


MAX_LOST = 3  # frames of 1800 (0.17%) the loopback UDP link may lose under load


def frame_id_steps(ids):
    steps = np.diff(ids)
    steps[ids[1:] < ids[:-1]] = ids[1:][ids[1:] < ids[:-1]] + 65535 - ids[:-1][ids[1:] < ids[:-1]]  # block ids wrap from 65535 to 1
    return steps


def check_stream(frames, expected, device_clock, frame_ids=True):
    # A subscriber misses what was published before it joined (ZeroMQ's slow joiner): from its
    # first frame on, every one, once, in order.
    first = frames[0].index
    assert first < 30 and len(frames) == expected - first, f"{len(frames)} frames received from {first}, of {expected}"
    assert [f.index for f in frames] == list(range(first, expected)), "every frame, once, in order"
    ids = np.array([f.device_frame_id for f in frames])
    if frame_ids:
        steps = frame_id_steps(ids)
        lost = np.array([f.dropped_before for f in frames[1:]])
        assert (steps == 1 + lost).all(), f"every gap in the camera's frame ids is counted: {ids[1:][steps != 1 + lost][:5]}"
        assert lost.sum() <= MAX_LOST, f"{lost.sum()} frames lost"
    else:
        assert (ids == -1).all(), "no frame ids where the source gives none"
        assert all(f.dropped_before == 0 for f in frames)
    t = np.array([f.exposure_start_t_ns for f in frames], dtype=np.int64)
    assert (np.diff(t) > 0).all(), "exposure timestamps strictly increase"
    step_s = np.median(np.diff(t)) * 1e-9
    assert abs(step_s - 1 / RATE) < 0.002, f"median frame step {step_s * 1e3:.2f} ms at {RATE} fps"
    assert all(f.clock == device_clock for f in frames)
    running_total = np.cumsum([f.dropped_before for f in frames])
    assert (np.array([f.source_dropped for f in frames]) - running_total == frames[0].source_dropped - frames[0].dropped_before).all(), \
        "source_dropped is the running total of dropped_before"


def test_aravis_source_sixty_seconds(tmp_path):
    camera = FakeGigECamera()
    try:
        cap = Capture(f"aravis:{FAKE_CAMERA}", f"capture.aravis.frame_rate_hz={RATE}", 'capture.aravis.features=["Width=320", "Height=240"]',
                      f"capture.max_frames={SECONDS * RATE}", record=tmp_path / "capture.mcap")
        cap.collect(SECONDS + 20, until=lambda c: c.proc.poll() is not None)
        report, err = cap.finish()
    finally:
        camera.close()
    assert report["published"] == SECONDS * RATE and report["capture_dropped"] == 0 and report["source_dropped"] <= MAX_LOST, report
    # The features it was given, read back from the camera.
    assert "320x240" in report["source"] and "AcquisitionFrameRate=30" in report["source"], report["source"]
    check_stream(cap.frames, SECONDS * RATE, "device")
    assert all((f.width, f.height, f.pixel_format, f.data) == (320, 240, "gray8", 320 * 240) for f in cap.frames)
    assert cap.statuses and FAKE_CAMERA in cap.statuses[-1].message
    recorded = [r.message.payload for r in mvalign.Recording(tmp_path / "capture.mcap").records(("/video",))]
    assert [f.index for f in recorded] == list(range(SECONDS * RATE)), "the recording has every frame from the first"
    assert sum(f.dropped_before for f in recorded) == report["source_dropped"], "the report counts the frames the camera lost"


def test_gst_aravissrc_sixty_seconds():
    camera = FakeGigECamera()
    try:
        # aravissrc takes the size and rate from the caps after it (its `features` are overridden by them).
        cap = Capture(f"gst:aravissrc camera-name={FAKE_CAMERA} ! video/x-raw,width=256,height=192,framerate={RATE}/1",
                      f"capture.max_frames={SECONDS * RATE}", prefix=without_net_raw())
        cap.collect(SECONDS + 20, until=lambda c: c.proc.poll() is not None)
        report, err = cap.finish()
    finally:
        camera.close()
    assert report["published"] == SECONDS * RATE and report["capture_dropped"] == 0, report
    # aravissrc stamps its buffers on the pipeline clock (the host's monotonic one); it does not pass
    # the camera's block ids on (GstBuffer offsets unset), so frames carry none.
    check_stream(cap.frames, SECONDS * RATE, "host_monotonic", frame_ids=False)
    assert all((f.width, f.height) == (256, 192) for f in cap.frames)


def test_camera_killed_mid_stream_is_reported_and_reopened(tmp_path):
    camera = FakeGigECamera()
    recording = tmp_path / "capture.mcap"
    cap = None
    try:
        cap = Capture(f"aravis:{FAKE_CAMERA}", "capture.aravis.frame_rate_hz=20", 'capture.aravis.features=["Width=128", "Height=96"]',
                      "capture.lost_after_s=1", "capture.reopen_every_s=0.5", "capture.status_period_s=0.25", record=recording)
        assert cap.collect(20, until=lambda c: len(c.frames) >= 40), "frames before the loss"
        before = len(cap.frames)
        camera.kill()
        lost = cap.collect(20, until=lambda c: any("camera lost:" in s.message for s in c.statuses))
        assert lost, f"the loss is reported in Status: {[s.message for s in cap.statuses[-3:]]}"
        camera.start()
        assert cap.collect(30, until=lambda c: len(c.frames) >= before + 40), "frames again once the camera is back"
        report, err = cap.finish()
    finally:
        if cap and cap.proc.poll() is None:
            cap.kill()
        camera.close()
    assert report["losses"] >= 1 and report["reopens"] >= 1, report
    assert "lost" in err and "back" in err
    states = [s.state for s in cap.statuses]
    assert states[0] == "tracking" and "acquiring" in states and states[-1] == "stopped", states
    assert "camera lost 1 times, reopened 1" in cap.statuses[-1].message, cap.statuses[-1].message
    # Frame numbers run on across the loss: nothing published twice, nothing skipped.
    first = cap.frames[0].index
    assert [f.index for f in cap.frames] == list(range(first, first + len(cap.frames)))
    # The recording holds every frame published, before and after the loss.
    rec = mvalign.Recording(recording)
    recorded = [r.message.payload.index for r in rec.records(("/video",))]
    assert recorded == list(range(report["published"]))
