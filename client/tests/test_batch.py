"""mvalign-client batch: a corpus of sessions aligned as tasks on Dask distributed, on a local
cluster, with a worker killed part way, and against a scheduler and workers started as separate
processes; failures reported as rows, reruns skip what is done. (The speedup over a plain loop
is a benchmark: tests/bench/batch_bench.py.)"""

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

pytest.importorskip("distributed")
pq = pytest.importorskip("pyarrow.parquet")

from mvalign.batch import find_sessions, run_batch  # noqa: E402
from sim_tools import free_port, program  # noqa: E402

SESSIONS = 6


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    """Six short simulated sessions (12 s; seeds 1-6, every other one intra-subject) and one whose
    mocap file is cut off."""
    root = tmp_path_factory.mktemp("corpus")
    sim = program("mvalign-sim", "sim/mvalign-sim")
    for i in range(SESSIONS):
        pairing = "intra" if i % 2 else "simultaneous"
        subprocess.run([sim, "synth", "--out", str(root / f"s{i + 1:02d}"), "--duration", "12", "--seed", str(i + 1), "--pairing", pairing,
                        "--no-openpose", "--no-recording"], check=True, timeout=120, stdout=subprocess.DEVNULL)
    broken = root / "s99-broken"
    broken.mkdir()
    for name in ("keypoints.csv", "camera.yml", "truth.csv"):
        (broken / name).write_bytes((root / "s01" / name).read_bytes())
    (broken / "mocap.c3d").write_bytes((root / "s01" / "mocap.c3d").read_bytes()[:3000])
    return root


def mvalign_bin():
    return program("mvalign", "daemon/app/mvalign")


def batch_cli(*args, timeout=600):
    env = {**os.environ, "MVALIGN_BIN": mvalign_bin()}
    return subprocess.run([sys.executable, "-m", "mvalign.cli", "batch", *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env)


def summary(out):
    with open(out / "summary.csv") as f:
        rows = list(csv.DictReader(f))
    assert pq.read_table(out / "summary.parquet").num_rows == len(rows)
    return {r["session"]: r for r in rows}


def check_done_once(out, names):
    """Every session has its folder with its row, and nothing of the work is left behind."""
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(names)
    for n in names:
        assert (out / n / "row.json").exists() and (out / n / "alignment.json").exists() or n.endswith("broken")


def test_a_folder_of_sessions_on_a_local_cluster_and_a_rerun(corpus, tmp_path):
    out = tmp_path / "out"
    first = batch_cli(corpus, "--out", out, "--workers", "2")
    assert first.returncode == 1, first.stderr  # one session fails: said, not lost
    assert f"{SESSIONS + 1} sessions: " in first.stdout and "1 failed" in first.stdout
    assert "s99-broken: mvalign align exit 1" in first.stderr and "mocap.c3d" in first.stderr
    assert f"{SESSIONS + 1}/{SESSIONS + 1} sessions" in first.stderr  # the progress bar's last line
    rows = summary(out)
    assert len(rows) == SESSIONS + 1 and rows["s99-broken"]["status"] == "failed"
    for i in range(SESSIONS):
        r = rows[f"s{i + 1:02d}"]
        assert r["status"] == "aligned", r
        e = json.loads((out / r["session"] / "eval.json").read_text())  # the row holds the session's own figures
        assert float(r["spatial_mean_px"]) == pytest.approx(e["spatial_px"]["mean"]) and float(r["spatial_mean_px"]) < 40, r
        assert float(r["temporal_median_ms"]) == pytest.approx(e["temporal_ms"]["median_abs"]), r
        assert float(r["seconds"]) > 0 and r["camera_qw"] and r["warp_offset_s"] and r["worker"]
    check_done_once(out, rows)
    # A rerun skips what is done and tries the failure again.
    again = batch_cli(corpus, "--out", out, "--workers", "1", "--quiet")
    assert again.returncode == 1
    assert summary(out)["s01"]["seconds"] == rows["s01"]["seconds"], "a done session is not run again"
    assert summary(out)["s99-broken"]["status"] == "failed"


def test_a_worker_killed_mid_run_still_does_every_session_once(corpus, tmp_path):
    from dask.distributed import Client, LocalCluster

    sessions = [s for s in find_sessions(corpus) if not s.name.endswith("broken")]
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40)
    client = Client(cluster)
    killed = []

    def kill_one(row, done):
        if done == 2 and not killed:
            pids = client.run(os.getpid)
            victim = sorted(pids.values())[0]
            os.kill(victim, signal.SIGKILL)  # the nanny starts a new worker; its task runs elsewhere
            killed.append(victim)

    try:
        rows = run_batch(sessions, tmp_path / "out", mvalign_bin(), client=client, progress=False, on_row=kill_one)
        alive = client.run(os.getpid)
    finally:
        client.close()
        cluster.close()
    assert killed and killed[0] not in alive.values()
    assert [r["session"] for r in rows] == [s.name for s in sessions]
    assert all(r["status"] == "aligned" for r in rows), rows
    check_done_once(tmp_path / "out", [s.name for s in sessions])


def test_against_a_scheduler_and_workers_started_apart(corpus, tmp_path, request):
    dask = os.path.join(os.path.dirname(sys.executable), "dask")
    port = free_port()
    address = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for i in range(2):
        procs.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard", "--name", f"w{i}"],
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    request.addfinalizer(lambda: [p.kill() for p in procs])
    from dask.distributed import Client
    with Client(address, timeout=30) as c:
        c.wait_for_workers(2, timeout=60)
    manifest = tmp_path / "manifest.csv"
    with open(manifest, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["name", "mocap", "keypoints", "camera", "truth", "args"])
        for i in range(3):
            d = corpus / f"s{i + 1:02d}"
            w.writerow([f"take{i}", d / "mocap.c3d", d / "keypoints.csv", d / "camera.yml", d / "truth.csv", "--pairing auto"])
    done = batch_cli(manifest, "--out", tmp_path / "out", "--scheduler", address, "--quiet")
    assert done.returncode == 0, done.stderr
    rows = summary(tmp_path / "out")
    assert sorted(rows) == ["take0", "take1", "take2"]
    assert len({r["worker"] for r in rows.values()}) >= 1 and all(r["status"] == "aligned" for r in rows.values())
    unreachable = batch_cli(manifest, "--out", tmp_path / "out2", "--scheduler", f"tcp://127.0.0.1:{free_port()}", "--connect-timeout", "2")
    assert unreachable.returncode == 1 and "scheduler tcp://127.0.0.1:" in unreachable.stderr


def test_manifests_and_folders_that_are_not_sessions_are_named(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("who,what\n1,2\n")
    out = batch_cli(bad, "--out", tmp_path / "o")
    assert out.returncode == 2 and "a manifest needs a header" in out.stderr
    half = tmp_path / "half.csv"
    half.write_text("name,mocap,keypoints\nx,m.c3d,\n")
    out = batch_cli(half, "--out", tmp_path / "o")
    assert out.returncode == 2 and "half.csv:2: session 'x' needs mocap and keypoints or video" in out.stderr
    (tmp_path / "empty").mkdir()
    out = batch_cli(tmp_path / "empty", "--out", tmp_path / "o")
    assert out.returncode == 2 and "no sessions" in out.stderr
    assert not (tmp_path / "o").exists(), "nothing written for a usage error"
