"""The time accuracy of `mvalign align` on the kinds of session of issue 16, scored against the
simulator's true warp: recorded together (the video starting before the mocap), another take of
the same performer, another style of the same routine (real Bandai mocap chained, one style as
the mocap, each other style as the video), a motion performed twice in the video.

    .venv/bin/python tests/eval/time_table.py [--build build] [--align-build B] [--data ../shared/data] [--out DIR]
                                              [--only WORD...] [--long] [--set KEY=VALUE ...]

Prints a markdown table: per session the temporal error over every frame (median, mean, max
[ms]), the share of frames within 0.5 s, the error at motion boundaries (the video frames where a
phase of the score starts: a Taiji form's phase, a Bandai clip), the pairing `auto` chose and the
spatial error of the aligned joints against the true ones (mean over every located joint [px]).
--long adds the 5-minute sessions of the README's spatial table; --set passes options to
`mvalign align` (to measure a change of an option on every session before making it the default).
--align-build: `mvalign align` of another build (an earlier checkout: the figures before a change)
on the same sessions.
"""

import argparse
import csv
import hashlib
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
        "a motion performed twice in the mocap, another take, Taiji, 90 s": ["--pairing", "intra", "--duration", "90", "--mistake", "repeat"],
        "a motion performed twice in the mocap, another performer, Taiji, 90 s": ["--pairing", "inter", "--duration", "90", "--mistake", "repeat"],
        "a motion left out of the mocap, another take, Taiji, 90 s": ["--pairing", "intra", "--duration", "90", "--mistake", "skip", "--seed", "3"],
    }
    for style in STYLES:
        s[f"another style, Bandai 'normal' mocap, '{style}' video"] = ["--pairing", "inter", "--mocap", bandai(data, "normal"),
                                                                         "--video-mocap", bandai(data, style)]
    return s


def long_sessions():
    """The 5-minute sessions of the README's spatial table."""
    s = {f"together, Taiji, 300 s, seed {n}": ["--pairing", "simultaneous", "--seed", str(n)] for n in (1, 2, 3)}
    s.update({f"another take, Taiji, 300 s, seed {n}": ["--pairing", "intra", "--seed", str(n)] for n in (1, 2, 3)})
    s["another performer, Taiji, 300 s, cloud hands repeated in the mocap"] = ["--pairing", "inter", "--mistake", "repeat"]
    return s


def read_rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def score(d, res):
    truth = {int(r["video_frame"]): float(r["mocap_time_s"]) for r in read_rows(d / "truth.csv")}
    ours = {int(r["video_frame"]): float(r["mocap_time_s"]) for r in read_rows(res / "alignment.csv")}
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
    spatial = spatial_error_px(d, res)
    report = json.loads((res / "alignment.json").read_text())
    pairing = ("together" if report["pairing"]["together"] else "apart") if "pairing" in report else "-"
    return {"median_ms": np.median(np.abs(err)) * 1e3, "mean_ms": err.mean() * 1e3, "max_ms": np.abs(err).max() * 1e3,
            "within_half_s": np.mean(np.abs(err) <= 0.5), "boundary_median_ms": np.median(boundary) * 1e3, "boundaries": len(at),
            "after_repeat_ms": after_repeat, "pairing": pairing, "spatial_px": spatial, "credible": report["credibility"]["credible"] if "credibility" in report else None}


def spatial_error_px(d, res):
    """Mean distance of the aligned joints from the true ones over every joint both locate [px]."""
    truth = {r["video_frame"]: r for r in read_rows(d / "truth.csv")}
    total, n = 0.0, 0
    for r in read_rows(res / "alignment.csv"):
        t = truth.get(r["video_frame"])
        if t is None:
            continue
        for key in r:
            if key.endswith("_x") and key in t and r[key] and t[key]:
                y = key[:-2] + "_y"
                dx, dy = float(r[key]) - float(t[key]), float(r[y]) - float(t[y])
                if np.isfinite(dx) and np.isfinite(dy):
                    total, n = total + np.hypot(dx, dy), n + 1
    return total / n if n else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default=str(ROOT / "build"))
    ap.add_argument("--align-build", default=None, help="align with the mvalign of this build (default: --build)")
    ap.add_argument("--data", default=str(ROOT.parent / "shared" / "data"))
    ap.add_argument("--out", default=None, help="keep the sessions here, and reuse those made before (default: a temporary folder)")
    ap.add_argument("--only", nargs="*", default=None, help="sessions whose name contains any of these words")
    ap.add_argument("--long", action="store_true", help="also the 5-minute sessions")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an option for mvalign align (repeatable)")
    a = ap.parse_args()
    build, data = pathlib.Path(a.build), pathlib.Path(a.data)
    out = pathlib.Path(a.out or tempfile.mkdtemp(prefix="mvalign-time-"))
    sim, cli = build / "sim" / "mvalign-sim", pathlib.Path(a.align_build or build) / "daemon" / "app" / "mvalign"
    print("| session | pairing chosen | temporal median / mean / max [ms] | frames within 0.5 s | motion boundaries: median [ms] (n) | spatial [px] | credible |")
    print("|---|---|---|---|---|---|---|")
    todo = sessions(data) | (long_sessions() if a.long else {})
    options = [x for kv in a.set for x in ("--set", kv)]
    for name, args in todo.items():
        if a.only and not any(w in name for w in a.only):
            continue
        # A session's folder is named by its arguments, its result by the options: reruns with
        # other options reuse the sessions.
        d = out / hashlib.sha1(" ".join(args).encode()).hexdigest()[:12]
        res = d / ("out-" + hashlib.sha1(" ".join(options).encode()).hexdigest()[:8] if options else "out")
        if "--mocap" in args and not (data / "mocap/bvh/bandai").is_dir():
            print(f"| {name} | skipped: no {data}/mocap/bvh/bandai | | | | | |")
            continue
        if not (d / "truth.csv").is_file():
            subprocess.run([str(sim), "synth", *args, "--no-openpose", "--no-recording", "--out", str(d)], check=True, stdout=subprocess.DEVNULL)
        r = subprocess.run([str(cli), "align", "--mocap", str(d / "mocap.c3d"), "--keypoints", str(d / "keypoints.csv"),
                            "--camera", str(d / "camera.yml"), "--out", str(res), *options], capture_output=True, text=True)
        if r.returncode not in (0, 3):
            print(f"| {name} | failed: {r.stderr.strip().splitlines()[-1]} | | | | | |")
            continue
        s = score(d, res)
        after = "" if s["after_repeat_ms"] is None else f"; at the boundary after the repeat {s['after_repeat_ms']:.0f}"
        print(f"| {name} | {s['pairing']} | {s['median_ms']:.1f} / {s['mean_ms']:.1f} / {s['max_ms']:.0f} | {100 * s['within_half_s']:.0f}% | "
              f"{s['boundary_median_ms']:.0f} ({s['boundaries']}){after} | {s['spatial_px']:.2f} | {'-' if s['credible'] is None else 'yes' if s['credible'] else '**no**'} |", flush=True)
    print(f"\nsessions in {out}")


if __name__ == "__main__":
    sys.exit(main())
