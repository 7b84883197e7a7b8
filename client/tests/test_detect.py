"""The 2D detector sidecar: MediaPipe keypoints on the real Pose2Sim videos against the OpenPose
JSON given beside them, and on the simulator's rendered body against the truth; the file mode's
CSV read by the C++ side; the live mode through mvalign-capture; bad input named."""

import json
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

import mvalign
from mvalign.layouts import LAYOUTS, to_canonical
from sim_tools import ROOT, free_port, program

POSE2SIM = ROOT.parent / "shared" / "data" / "video" / "pose2sim_single"
CLIENT = [sys.executable, "-m", "mvalign.cli"]


def mediapipe_or_skip():
    try:
        from mvalign.detect.detectors import MediaPipePose
        return MediaPipePose
    except Exception:  # noqa: BLE001
        pytest.skip("MediaPipe not installed (pip install './client[detect]')")


def read_csv(path):
    rows = [l for l in open(path) if not l.startswith("#")]
    head = rows[0].strip().split(",")
    data = np.array([[float(x) if x else 0.0 for x in r.strip().split(",")] for r in rows[1:]])
    return head, data


def test_layouts_are_the_cpp_ones():
    cpp = (ROOT / "daemon" / "core" / "keypoint_layouts.cpp").read_text()
    for name, (count, sources) in LAYOUTS.items():
        m = re.search(r'\{"' + name + r'", "[^"]*", (\d+),\s*\{([^}]*)\}\}', cpp)
        assert m, name
        assert int(m.group(1)) == count
        cpp_sources = [tuple(int(x) for x in re.findall(r"\d+", s)) for s in re.findall(r"(?:one|mean)\([^)]*\)", m.group(2))]
        assert cpp_sources == list(sources), name


def test_to_canonical_means_and_missing_points():
    pts = np.zeros((33, 3), np.float32)
    pts[11] = (100, 50, 0.9)
    pts[12] = (200, 70, 0.8)
    k = to_canonical(pts, "mediapipe33")
    assert k[13].tolist() == pytest.approx([150, 60, 0.8])   # neck: between the shoulders
    assert k[12, 2] == 0                                     # head (the nose) not seen
    with pytest.raises(ValueError, match="33 points"):
        to_canonical(np.zeros((25, 3)), "mediapipe33")


def test_frames_of_every_format_become_bgr():
    pytest.importorskip("cv2")
    from mvalign.detect.frames import FrameError, to_bgr
    bgr = np.zeros((4, 6, 3), np.uint8)
    bgr[..., 2] = 200
    frame = mvalign.VideoFrame(0, None, 0, "host_monotonic", 6, 4, "bgr8", 18, "cam0", bgr.tobytes())
    assert (to_bgr(frame) == bgr).all()
    rgb = mvalign.VideoFrame(0, None, 0, "host_monotonic", 6, 4, "rgb8", 0, "cam0", bgr[..., ::-1].tobytes())
    assert (to_bgr(rgb) == bgr).all()
    gray = mvalign.VideoFrame(0, None, 0, "host_monotonic", 6, 4, "gray8", 8, "cam0", bytes(range(32)))  # rows padded to 8
    assert to_bgr(gray).shape == (4, 6, 3) and to_bgr(gray)[1, 0, 0] == 8
    short = mvalign.VideoFrame(7, None, 0, "host_monotonic", 6, 4, "bgr8", 0, "cam9", bytes(10))
    with pytest.raises(FrameError, match="frame 7 of cam9"):
        to_bgr(short)


@pytest.fixture(scope="module")
def pose2sim_detections(tmp_path_factory):
    mediapipe_or_skip()
    if not POSE2SIM.exists():
        pytest.skip(f"real data not found: {POSE2SIM}")
    out = {}
    for cam in ("cam01", "cam02", "cam03", "cam04"):
        d = tmp_path_factory.mktemp(cam)
        r = subprocess.run([*CLIENT, "detect", str(POSE2SIM / "videos" / f"{cam}.mp4"), "--out", str(d), "--quiet"],
                           capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr[-2000:]
        out[cam] = (json.loads(r.stdout.strip().splitlines()[-1]), d / "keypoints.csv")
    return out


def test_the_led_region_level_in_full_size_and_preview_pixels():
    from mvalign.detect.led import LedRegion, led_level, parse_led_region
    from mvalign.detect.live import keypoint_frame
    image = np.full((1080, 1920, 3), 30, np.uint8)
    image[100:120, 1800:1820] = 200                      # the LED, lit
    region = parse_led_region("1800,100,20,20")
    assert region == LedRegion(1800, 100, 20, 20)
    assert led_level(image, region, (1920, 1080)) == 200
    assert led_level(image, parse_led_region("1790,90,40,40"), (0, 0)) == pytest.approx(30 + 170 / 4)
    preview = image[::2, ::2]                            # a half-size preview of the same frame
    assert led_level(preview, region, (1920, 1080)) == 200
    assert led_level(image, parse_led_region("2000,100,20,20"), (1920, 1080)) == -1, "outside the picture"
    for bad in ("1,2,3", "a,b,c,d", "1,2,0,4", "-1,2,3,4"):
        with pytest.raises(ValueError, match="--led-region"):
            parse_led_region(bad)
    frame = mvalign.VideoFrame(7, 1_000, 2_000, "host_monotonic", 1920, 1080, "bgr8", 5760, "cam0", b"")
    k = keypoint_frame(frame, [], "mediapipe", 200.0)
    assert k.led_level == 200.0 and k.video_frame_index == 7 and k.capture_t_ns == 1_000


def test_pose2sim_mediapipe_against_openpose(pose2sim_detections):
    """Median distance per joint between MediaPipe and OpenPose BODY_25B on the same frames (the
    two detectors define hips and the head differently, so a few px apart is their agreement)."""
    for cam, (summary, csv) in pose2sim_detections.items():
        assert summary["frames"] == 100 and summary["detected"] >= 95, summary
        _, rows = read_csv(csv)
        mp = rows[:, 1:].reshape(-1, 14, 3)
        errs = [[] for _ in range(14)]
        for i in range(len(mp)):
            people = json.loads((POSE2SIM / "openpose_body25b" / cam / f"{cam}.{i:04d}.json").read_text())["people"]
            candidates = [to_canonical(np.array(p["pose_keypoints_2d"]).reshape(-1, 3), "body25b") for p in people]
            both = [(k[:, 2] > 0) & (mp[i, :, 2] > 0) for k in candidates]
            scored = [(np.median(np.linalg.norm(k[:, :2] - mp[i, :, :2], axis=1)[ok]), k, ok) for k, ok in zip(candidates, both) if ok.any()]
            if not scored:
                continue
            _, k, ok = min(scored, key=lambda s: s[0])   # the OpenPose person MediaPipe found
            for j in np.nonzero(ok)[0]:
                errs[j].append(np.linalg.norm(k[j, :2] - mp[i, j, :2]))
        median = np.median(np.concatenate([e for e in errs if e]))
        per_joint = {mvalign.JOINT_NAMES[j]: round(float(np.median(e)), 1) for j, e in enumerate(errs) if e}
        print(f"{cam}: median {median:.1f} px over all joints; {per_joint}")
        assert median < 25, f"{cam}: MediaPipe is {median:.1f} px from OpenPose (median)"
        assert all(v < 45 for v in per_joint.values()), per_joint


def test_csv_is_read_by_the_cpp_side(pose2sim_detections):
    cli = program("mvalign", "daemon/app/mvalign")
    _, csv = pose2sim_detections["cam04"]
    out = subprocess.run([cli, "inspect", str(csv)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert "60 Hz, 100 frames" in out.stdout


def test_rendered_body_is_detected(tmp_path):
    """The simulator's shaded capsule body: how often MediaPipe finds it, and how far from the
    true projections of the joints."""
    mediapipe_or_skip()
    sim = program("mvalign-sim", "sim/mvalign-sim")
    subprocess.run([sim, "synth", "--out", str(tmp_path), "--duration", "10", "--video", "--no-openpose", "--no-recording"],
                   check=True, timeout=300, stdout=subprocess.DEVNULL)
    r = subprocess.run([*CLIENT, "detect", str(tmp_path / "video.avi"), "--out", str(tmp_path / "det"), "--quiet"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    _, truth = read_csv(tmp_path / "truth.csv")
    true_px = {int(row[0]): row[2:].reshape(14, 2) for row in truth}
    assert summary["frames"] == len(true_px) and summary["detected"] >= 0.97 * len(true_px), summary
    _, rows = read_csv(tmp_path / "det" / "keypoints.csv")
    errs = []
    for row in rows:
        k = row[1:].reshape(14, 3)
        seen = k[:, 2] > 0.5
        errs.extend(np.linalg.norm(k[seen, :2] - true_px[int(row[0])][seen], axis=1))
    print(f"rendered body: {summary['detected']}/{summary['frames']} frames detected, median {np.median(errs):.1f} px from the truth")
    assert np.median(errs) < 30


def test_bad_video_is_named_and_nothing_written(tmp_path):
    mediapipe_or_skip()
    bad = tmp_path / "notes.mp4"
    bad.write_text("not a video\n")
    r = subprocess.run([*CLIENT, "detect", str(bad), "--out", str(tmp_path / "out"), "--quiet"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "notes.mp4" in r.stderr and "not a video" in r.stderr, r.stderr[-500:]
    assert not (tmp_path / "out" / "keypoints.csv").exists()
    r = subprocess.run([*CLIENT, "detect", str(tmp_path / "missing.mp4"), "--out", str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "no such file" in r.stderr


def test_live_through_capture(tmp_path):
    """filesrc -> mvalign-capture -> detect --subscribe -> KeypointFrames: every frame of the clip,
    in order, with the file's presentation times."""
    mediapipe_or_skip()
    if not POSE2SIM.exists():
        pytest.skip(f"real data not found: {POSE2SIM}")
    capture_ep, detect_ep = f"tcp://127.0.0.1:{free_port()}", f"tcp://127.0.0.1:{free_port()}"
    sub = mvalign.Subscriber(detect_ep)
    detect = subprocess.Popen([*CLIENT, "detect", "--subscribe", capture_ep, "--publish", detect_ep, "--keep-all"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    capture = subprocess.Popen([program("mvalign-capture", "daemon/app/mvalign-capture"), "--source",
                                f"gst:filesrc location={POSE2SIM / 'videos' / 'cam04.mp4'} ! decodebin", "--publish", capture_ep,
                                "--camera-id", "cam04", "--set", "capture.wait_subscriber_s=60"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    frames = []
    try:
        while len(frames) < 100:
            m = sub.receive(60)
            assert m is not None, "no keypoints within 60 s"
            if isinstance(m.payload, mvalign.KeypointFrame):
                frames.append(m.payload)
        assert detect.wait(timeout=60) == 0
        assert capture.wait(timeout=60) == 0
    finally:
        for p in (detect, capture):
            if p.poll() is None:
                p.kill()
        sub.close()
    assert [f.video_frame_index for f in frames] == list(range(100))
    assert all(f.camera_id == "cam04" and f.clock == "media_time" and f.detector.startswith("mediapipe") for f in frames)
    t = np.array([f.capture_t_ns for f in frames]) * 1e-9
    assert np.allclose(np.diff(t), 1 / 60, atol=1e-4)
    assert sum(len(f.person_ids) for f in frames) >= 95
    assert frames[0].image_size[1] == 1920


class BlobPose:
    """A one-person model for the tracking logic: the largest white blob of the image given is its
    person, 33 landmarks on the blob's box (corners, edge midpoints, centre). Every one made is
    listed in `made`, to see which were closed."""
    made = []

    def __init__(self, video):
        self.video, self.closed = video, False
        BlobPose.made.append(self)

    def close(self):
        self.closed = True

    def __call__(self, rgb):
        import cv2
        n, _, stats, _ = cv2.connectedComponentsWithStats((rgb[:, :, 0] == 255).astype(np.uint8))
        if n < 2:
            return None
        x, y, w, h, _ = stats[1 + np.argmax(stats[1:, cv2.CC_STAT_AREA])]
        xs, ys = [x, x + w / 2, x + w], [y, y + h / 2, y + h]
        corners = [(u, v) for u in xs for v in ys]
        pts = [(u / rgb.shape[1], v / rgb.shape[0], 1.0) for u, v in (corners * 4)[:33]]
        return np.array(pts, np.float32)


def blobs(people, size=(1280, 720)):
    """An image with a white 80 x 240 px 'person' at each x, y [px] of `people`."""
    image = np.full((size[1], size[0], 3), 40, np.uint8)
    for x, y in people:
        image[int(y):int(y) + 240, int(x):int(x) + 80] = 255
    return image


def test_multi_person_tracks_keep_their_ids_as_people_move_leave_and_come():
    from mvalign.detect.multi_person import MultiPersonPose
    BlobPose.made = []
    d = MultiPersonPose(BlobPose, max_persons=3, discover_every=5)
    centre_x = lambda persons: [float(np.mean(p[p[:, 2] > 0, 0])) for p in persons]
    seen = []
    for f in range(60):
        people = [(100 + 4 * f, 200)]                  # walks right
        if f < 40:
            people.append((900 - 3 * f, 300))          # walks left, gone from frame 40 on
        if f >= 45:
            people.append((500, 100))                  # comes in at frame 45
        persons = d.detect(blobs(people))
        seen.append(dict(zip(d.person_ids, centre_x(persons))))
    near = lambda x: pytest.approx(x, abs=10)  # the joints' mean lies within the 80 px wide blob
    assert list(seen[0]) == [0, 1] and seen[0][0] == near(140) and seen[0][1] == near(940)
    for f in range(40):
        assert seen[f][0] == near(140 + 4 * f) and seen[f][1] == near(940 - 3 * f), f"frame {f}: {seen[f]}"
    assert all(set(s) == {0} for s in seen[40:45]), "the one who left is gone; the other keeps id 0"
    assert set(seen[50]) == {0, 2} and seen[50][2] == near(540), "a newcomer is found at the next look and gets a new id"
    finder, *tracking = BlobPose.made
    assert not finder.video and [m.video for m in tracking] == [True] * 3, "one finder, a tracking model per person found"
    assert [m.closed for m in tracking] == [False, True, False], "the leaver's model closed when its track ended"
    d.close()
    assert all(m.closed for m in BlobPose.made)
    with pytest.raises(ValueError):
        MultiPersonPose(BlobPose, max_persons=0)


def test_multi_person_finds_two_real_people_side_by_side():
    """Pose2Sim's cameras 4 and 1 side by side (two people in one 2176 x 1920 picture): both found in
    every frame, each keeping its id, their joints where MediaPipe puts them on each camera alone."""
    mediapipe_or_skip()
    if not POSE2SIM.exists():
        pytest.skip(f"real data not found: {POSE2SIM}")
    import cv2
    from mvalign.detect.detectors import make_detector
    left, right = (cv2.VideoCapture(str(POSE2SIM / "videos" / f"{c}.mp4")) for c in ("cam04", "cam01"))
    multi, alone = make_detector(persons=3), (make_detector(), make_detector())
    frames, found, ids_by_side, px = 0, [], {0: set(), 1: set()}, {0: [], 1: []}
    while frames < 60:
        ok_l, l = left.read()
        ok_r, r = right.read()
        if not (ok_l and ok_r):
            break
        frames += 1
        persons = multi.detect(np.hstack([l, r]))
        found.append(len(persons))
        singles = [d.detect(img) for d, img in zip(alone, (l, r))]
        for p, pid in zip(persons, multi.person_ids):
            side = int(np.median(p[p[:, 2] > 0, 0]) >= l.shape[1])
            ids_by_side[side].add(pid)
            if singles[side]:
                ref = singles[side][0].copy()
                ref[:, 0] += side * l.shape[1]
                both = (p[:, 2] > 0) & (ref[:, 2] > 0)
                px[side].append(float(np.median(np.linalg.norm(p[both, :2] - ref[both, :2], axis=1))))
    multi.close()
    medians = [float(np.median(px[s])) for s in (0, 1)]
    print(f"two people side by side: {sum(n == 2 for n in found)}/{frames} frames with both, ids {ids_by_side}, "
          f"a median {medians[0]:.1f} / {medians[1]:.1f} px from MediaPipe on each camera alone")
    assert frames == 60 and all(n == 2 for n in found)
    assert ids_by_side == {0: {0}, 1: {1}} or ids_by_side == {0: {1}, 1: {0}}, ids_by_side
    assert max(medians) < 10
