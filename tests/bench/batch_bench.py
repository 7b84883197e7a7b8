"""mvalign-client batch against a plain sequential loop over the same sessions, in one run:
N short simulated sessions (mvalign-sim synth, 12 s each), aligned and evaluated once one after
the other in this process (the peer: what a user would write without Dask), once on a local
Dask cluster of W worker processes. Prints both wall times and the speedup.

    .venv/bin/python tests/bench/batch_bench.py [--sessions 100] [--workers 2] [--duration 12]
"""

from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "client"))

from mvalign.batch import find_sessions, run_batch, run_sequential  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sessions", type=int, default=100)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--build", type=pathlib.Path, default=ROOT / "build")
    a = ap.parse_args()
    sim, mvalign = a.build / "sim" / "mvalign-sim", a.build / "daemon" / "app" / "mvalign"
    work = pathlib.Path(tempfile.mkdtemp(prefix="mvalign-batch-bench-"))
    try:
        corpus = work / "corpus"
        t0 = time.monotonic()
        for i in range(a.sessions):
            subprocess.run([str(sim), "synth", "--out", str(corpus / f"s{i:03d}"), "--duration", str(a.duration), "--seed", str(i + 1),
                            "--pairing", "intra" if i % 2 else "simultaneous", "--no-openpose", "--no-recording"],
                           check=True, stdout=subprocess.DEVNULL)
        print(f"{a.sessions} sessions of {a.duration:.0f} s made in {time.monotonic() - t0:.1f} s")
        sessions = find_sessions(corpus)
        t0 = time.monotonic()
        loop = run_sequential(sessions, work / "loop", str(mvalign))
        loop_s = time.monotonic() - t0
        t0 = time.monotonic()
        dask = run_batch(sessions, work / "dask", str(mvalign), workers=a.workers, progress=False)
        dask_s = time.monotonic() - t0
        failed = sum(r["status"] == "failed" for r in loop + dask)
        print(f"sequential loop: {loop_s:.1f} s ({loop_s / a.sessions:.2f} s a session)")
        print(f"mvalign-client batch, local cluster of {a.workers} workers: {dask_s:.1f} s "
              f"(cluster start included); speedup {loop_s / dask_s:.2f} x; failed {failed}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
