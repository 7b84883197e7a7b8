"""The time accuracy of `mvalign align` on the kinds of session of issue 16, scored against the
simulator's true warp: recorded together (the video starting before the mocap), another take of
the same performer, another style of the same routine (real Bandai mocap chained, one style as
the mocap, each other style as the video), a motion performed twice in the video.

    .venv/bin/python tests/eval/time_table.py [--build build] [--align-build B] [--data ../shared/data] [--out DIR] [--only WORD...]

Prints a markdown table: per session the temporal error over every frame (median, mean, max
[ms]), the share of frames within 0.5 s, the error at motion boundaries (the video frames where a
phase of the score starts: a Taiji form's phase, a Bandai clip) and the pairing `auto` chose.
--align-build: `mvalign align` of another build (an earlier checkout: the figures before a change)
on the same sessions.
"""

import argparse
import csv
import json
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
# In-place Bandai motions (styled in 11 manners) and the walks between them: a routine of about 40 s.
ROUTINE = ["bow", "walk", "guide", "walk-back", "bye", "walk-left", "byebye", "walk-right", "dash", "run"]
STYLES = ["active", "angry", "childish", "feminine", "happy", "masculinity", "not-confident", "proud", "sad", "tired"]


def bandai(data, style):
    return ",".join(str(data / "mocap/bvh/bandai" / f"dataset-1_{m}_{style}_001.bvh") for m in ROUTINE)


def sessions(data):
    """name -> mvalign-sim synth arguments."""
    s = {
        "together, Taiji, 61 s, 30 fps, video 1.7 s before the mocap": ["--pairing", "simultaneous", "--duration", "61", "--mocap-start", "1.7"],
        "together, Bandai 'normal' chain, video 1 s before the mocap": ["--pairing", "simultaneous", "--mocap", bandai(data, "normal"), "--mocap-start", "1"],
        "together, Taiji, 120 s, 25 fps, clock drift 300 ppm": ["--pairing", "simultaneous", "--duration", "120", "--fps", "25", "--drift-ppm", "300", "--seed", "2"],
        "another take, Taiji, 126 s, 25 fps": ["--pairing", "intra", "--duration", "126", "--fps", "25", "--seed", "2"],
        "another performer, Taiji, 90 s": ["--pairing", "inter", "--duration", "90"],
        "a motion performed twice in the video, Taiji, 90 s": ["--pairing", "intra", "--duration", "90", "--mistake", "repeat", "--mistake-by", "video"],
    }
    for style in STYLES:
        s[f"another style, Bandai 'normal' mocap, '{style}' video"] = ["--pairing", "inter", "--mocap", bandai(data, "normal"),
                                                                         "--video-mocap", bandai(data, style)]
    return s


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def score(d):
    truth = {int(r["video_frame"]): float(r["mocap_time_s"]) for r in read_rows(d / "truth.csv")}
    ours = {int(r["video_frame"]): float(r["mocap_time_s"]) for r in read_rows(d / "out" / "alignment.csv")}
    frames = sorted(set(truth) & set(ours))
    err = np.array([ours[v] - truth[v] for v in frames])
    video_time = {int(r["video_frame"]): float(r["video_time_s"]) for r in read_rows(d / "truth_frames.csv")}
    vt = np.array([video_time[v] for v in frames])
    phases = [p for p in read_rows(d / "phases.csv") if p["performer"] == "video"]
    starts = [float(p["start_s"]) for p in phases if int(p["key"]) >= 0]
    at = [int(np.argmin(np.abs(vt - t))) for t in starts if vt[0] < t < vt[-1]]
    boundary = np.abs(err[at]) if at else np.array([np.nan])
    # A motion the video performs twice (phases outside the score): the error at the boundary
    # that follows it, where the warp must be back.
    extra = [i for i, p in enumerate(phases) if int(p["key"]) < 0]
    after_repeat = None
    if extra and extra[-1] + 1 < len(phases):
        after_repeat = abs(err[int(np.argmin(np.abs(vt - float(phases[extra[-1] + 1]["start_s"]))))]) * 1e3
    report = json.loads((d / "out" / "alignment.json").read_text())
    pairing = ("together" if report["pairing"]["together"] else "apart") if "pairing" in report else "-"
    return {"median_ms": np.median(np.abs(err)) * 1e3, "mean_ms": err.mean() * 1e3, "max_ms": np.abs(err).max() * 1e3,
            "within_half_s": np.mean(np.abs(err) <= 0.5), "boundary_median_ms": np.median(boundary) * 1e3, "boundaries": len(at),
            "after_repeat_ms": after_repeat, "pairing": pairing, "credible": report["credibility"]["credible"] if "credibility" in report else None}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--align-build", default=None, help="align with the mvalign of this build (default: --build)")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--out", default=None, help="keep the sessions here (default: a temporary folder)")
    ap.add_argument("--only", nargs="*", default=None, help="sessions whose name contains any of these words")
    a = ap.parse_args()
    build, data = pathlib.Path(a.build), pathlib.Path(a.data)
    out = pathlib.Path(a.out or tempfile.mkdtemp(prefix="mvalign-time-"))
    sim, cli = build / "sim" / "mvalign-sim", pathlib.Path(a.align_build or build) / "daemon" / "app" / "mvalign"
    print("| session | pairing chosen | temporal median / mean / max [ms] | frames within 0.5 s | motion boundaries: median [ms] (n) | credible |")
    print("|---|---|---|---|---|---|")
    for k, (name, args) in enumerate(sessions(data).items()):
        if a.only and not any(w in name for w in a.only):
            continue
        d = out / f"s{k:02d}"
        if "--mocap" in args and not (data / "mocap/bvh/bandai").is_dir():
            print(f"| {name} | skipped: no {data}/mocap/bvh/bandai | | | | |")
            continue
        subprocess.run([str(sim), "synth", *args, "--no-openpose", "--no-recording", "--out", str(d)], check=True, stdout=subprocess.DEVNULL)
        r = subprocess.run([str(cli), "align", "--mocap", str(d / "mocap.c3d"), "--keypoints", str(d / "keypoints.csv"),
                            "--camera", str(d / "camera.yml"), "--out", str(d / "out")], capture_output=True, text=True)
        if r.returncode not in (0, 3):
            print(f"| {name} | failed: {r.stderr.strip().splitlines()[-1]} | | | | |")
            continue
        s = score(d)
        after = "" if s["after_repeat_ms"] is None else f"; at the boundary after the repeat {s['after_repeat_ms']:.0f}"
        print(f"| {name} | {s['pairing']} | {s['median_ms']:.1f} / {s['mean_ms']:.1f} / {s['max_ms']:.0f} | {100 * s['within_half_s']:.0f}% | "
              f"{s['boundary_median_ms']:.0f} ({s['boundaries']}){after} | {'-' if s['credible'] is None else 'yes' if s['credible'] else '**no**'} |", flush=True)
    print(f"\nsessions in {out}")


if __name__ == "__main__":
    sys.exit(main())
