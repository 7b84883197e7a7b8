"""PNG plots of a result table: the warp (paper Fig. 6), error over time (Fig. 4) and the
per-joint table (Table 1). Needs matplotlib (pip install 'mvalign[plot]')."""

from __future__ import annotations

import pathlib

import numpy as np

from mvalign.results import ResultTable


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise RuntimeError("plots need matplotlib: pip install 'mvalign[plot]'") from None
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_all(table: ResultTable, out_dir, video_rate_hz: float = 30.0) -> list:
    """Writes warp.png, error_over_time.png and per_joint.png into out_dir; returns their paths."""
    if len(table) == 0:
        raise ValueError(f"{table.source or 'results'}: no results to plot")
    plt = _pyplot()
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    video_s = table.video_frame / video_rate_hz
    paths = []

    fig, ax = plt.subplots(figsize=(7, 5))
    ax.plot(video_s, table.mocap_time_s, lw=1)
    ax.set_xlabel("video time [s]")
    ax.set_ylabel("mocap time [s]")
    ax.set_title("warp: the mocap time shown at each video frame")
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "warp.png", plt))

    fig, ax = plt.subplots(figsize=(9, 4))
    err = table.mean_residual_px()
    ax.plot(video_s, err, lw=0.6, color="0.6", label="per frame")
    k = max(1, int(video_rate_hz))
    if len(err) >= k:
        smooth = np.convolve(np.nan_to_num(err), np.ones(k) / k, mode="same")
        ax.plot(video_s, smooth, lw=1.5, label="1 s mean")
    ax.set_xlabel("video time [s]")
    ax.set_ylabel("mean |projected - detected| [px]")
    ax.set_title("error over time")
    ax.legend()
    ax.grid(alpha=0.3)
    paths.append(_save(fig, out / "error_over_time.png", plt))

    rows = table.per_joint()
    fig, ax = plt.subplots(figsize=(8, 5.5))
    ax.axis("off")
    cells = [[r["joint"], f"{r['mean_px']:.1f} ± {r['sd_px']:.1f}", f"{r['median_px']:.1f}", f"{r['located_pct']:.1f}"] for r in rows]
    t = ax.table(cellText=cells, colLabels=["joint", "mean ± sd [px]", "median [px]", "% located"], loc="center")
    t.scale(1, 1.3)
    ax.set_title(f"per joint, {len(table)} frames")
    paths.append(_save(fig, out / "per_joint.png", plt))
    return paths


def _save(fig, path: pathlib.Path, plt) -> pathlib.Path:
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
