"""The README's Python examples run as written (the plot example, on a recording made here)."""

import re
import subprocess
import sys

import mvalign
from sim_tools import ROOT


def python_blocks():
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_the_live_subscriber_example_is_plain_python():
    blocks = python_blocks()
    assert len(blocks) >= 2
    compile(blocks[0], "README live subscriber", "exec")
    assert len(blocks[0].strip().splitlines()) <= 10


def test_the_plot_example_runs(tmp_path):
    golden = (ROOT / "tests" / "data" / "golden" / "alignment_result.mva").read_bytes()
    recording = tmp_path / "results.mcap"
    with mvalign.RecordingWriter(recording) as w:
        w.write("/results", golden)
    code = python_blocks()[1].replace("build/sample-session/live/results.mcap", str(recording))
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "r_shoulder" in done.stdout and (tmp_path / "plots" / "warp.png").exists()
