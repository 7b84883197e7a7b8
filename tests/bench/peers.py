"""Peers of the mvalign benchmarks, timed in the same run (tests/bench/peers.sh).

dtw:   dtaidistance.dtw_ndim.distance_fast on the same 2000 x 2000 x 24 problem shape
clean: filterpy KalmanFilter + rts_smoother, constant velocity, 9000 frames x 14 joints x 2 axes
ctw:   tslearn.metrics.ctw_path on 9000-frame sequences (one CCA + DTW pass: its loop stops there)
Prints one line per peer: name, seconds, derived figure.
"""
import sys
import time

import numpy as np


def bench_dtw(data_path=None):
    from dtaidistance import dtw_ndim
    rng = np.random.default_rng(1)
    x = rng.standard_normal((2000, 24))
    y = rng.standard_normal((2000, 24))
    if data_path:  # the same problem for mvalign_bench dtw-file
        with open(data_path, "wb") as f:
            np.array([2000, 2000, 24], dtype=np.int64).tofile(f)
            x.astype(np.float64).tofile(f)
            y.astype(np.float64).tofile(f)
    dtw_ndim.distance_fast(x, y)  # warm up
    t0 = time.perf_counter()
    runs = 0
    while time.perf_counter() - t0 < 2.0:
        d = dtw_ndim.distance_fast(x, y)
        runs += 1
    dt = (time.perf_counter() - t0) / runs
    print(f"dtw dtaidistance.dtw_ndim.distance_fast {dt:.4f} s per 2000x2000 -> {2000 * 2000 / dt:.3g} cells/s (distance {d:.4f}, squared {d * d:.1f})")


def bench_clean():
    from filterpy.kalman import KalmanFilter
    rng = np.random.default_rng(2)
    t = np.arange(9000) / 30.0
    t0 = time.perf_counter()
    for joint in range(14):
        for axis in range(2):
            z = 300 + 40 * np.sin(0.5 * t + joint + axis) + rng.normal(0, 4, t.size)
            kf = KalmanFilter(dim_x=2, dim_z=1)
            kf.F = np.array([[1.0, 1.0], [0.0, 1.0]])
            kf.H = np.array([[1.0, 0.0]])
            kf.R *= 25.0
            kf.Q = np.array([[0.5625, 1.125], [1.125, 2.25]])
            kf.x = np.array([[z[0]], [0.0]])
            mu, cov, _, _ = kf.batch_filter(z)
            kf.rts_smoother(mu, cov)
    print(f"clean filterpy batch_filter + rts_smoother {time.perf_counter() - t0:.3f} s for 9000 frames x 14 joints x 2 axes")


def bench_ctw():
    from tslearn.metrics import ctw_path
    import resource
    rng = np.random.default_rng(3)
    n = 9000
    base = np.cumsum(rng.standard_normal((n, 2)), axis=0)
    x = np.hstack([base, rng.standard_normal((n, 26))])
    y = np.hstack([base @ np.array([[0.5, 1.0], [-1.0, 0.3]]), rng.standard_normal((n, 26))])
    t0 = time.perf_counter()
    ctw_path(x, y, max_iter=1)
    dt = time.perf_counter() - t0
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"ctw tslearn.metrics.ctw_path {dt:.2f} s for one CCA + DTW pass at 9000 frames, peak RSS {peak:.0f} MB")


if __name__ == "__main__":
    what = sys.argv[1] if len(sys.argv) > 1 else "all"
    if what in ("dtw", "all"):
        bench_dtw(sys.argv[2] if len(sys.argv) > 2 else None)
    for name, fn in (("clean", bench_clean), ("ctw", bench_ctw)):
        if what in (name, "all"):
            fn()
