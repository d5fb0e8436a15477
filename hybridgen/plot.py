"""Figures of a run: the maze with the path and the car (Figures 2/3), controls and heading (Figure 4)."""

import csv
import json
import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

__all__ = ["plot_run", "read_trajectory"]


def read_trajectory(run_dir):
    """Give (header, times, modes, states array) from a run's trajectory.csv."""
    with open(Path(run_dir) / "trajectory.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    header = rows[0]
    body = rows[1:]
    t = np.array([float(r[0]) for r in body])
    modes = [r[1] for r in body]
    x = np.array([[float(v) for v in r[2:]] for r in body]).reshape(len(body), len(header) - 2)
    return header[2:], t, modes, x


def _forced_times(run_dir):
    path = Path(run_dir) / "decisions.csv"
    if not path.is_file():
        return []
    with open(path, newline="") as fh:
        return [float(r["time"]) for r in csv.DictReader(fh) if r.get("forced") == "1" and r["from_mode"] != r["to_mode"]]


def _walls_seen(run_dir):
    """The indices of the walls the car sensed (summary.json of an exploring run), else None."""
    path = Path(run_dir) / "summary.json"
    try:
        seen = json.loads(path.read_text()).get("walls_seen")
    except (OSError, ValueError):
        return None
    return set(seen) if isinstance(seen, list) else None


def plot_run(run_dir, model, maze=None, goal=None, out_dir=None):
    """Write maze.png (when the model has a body) and controls.png into ``out_dir`` (default: run_dir).

    In a run that sensed its walls, walls the car never saw are drawn dashed in grey.
    """
    out_dir = Path(out_dir or run_dir)
    names, t, modes, x = read_trajectory(run_dir)
    index = {n: i for i, n in enumerate(names)}
    written = []
    if model.body is not None and maze is not None:
        walls = np.asarray(maze.walls, dtype=float).reshape(-1, 4)
        span_x = np.ptp(walls[:, [0, 2]]) if len(walls) else 1.0
        span_y = np.ptp(walls[:, [1, 3]]) if len(walls) else 1.0
        square = span_x <= 1.4 * span_y  # a square maze gets its legend outside, on the right
        fig = Figure(figsize=(10, 8) if square else (9, 5))
        ax = fig.subplots()
        seen = _walls_seen(run_dir)
        unseen_label = "wall never seen"
        for k, (x1, y1, x2, y2) in enumerate(walls):
            if seen is None or k in seen:
                ax.plot([x1, x2], [y1, y2], color="black", lw=2.5, solid_capstyle="round")
            else:
                ax.plot([x1, x2], [y1, y2], color="0.7", lw=1.5, ls="--", label=unseen_label)
                unseen_label = None
        px, py, th = (index[n] for n in model.body.pose)
        ax.plot(x[:, px], x[:, py], color="tab:blue", lw=1.5, label="path (rear axle)")
        step = max(1, int(round(0.5 / max(np.median(np.diff(t)) if len(t) > 1 else 0.01, 1e-3))))
        for k in range(0, len(t), step):
            c, s = math.cos(x[k, th]), math.sin(x[k, th])
            poly = [(x[k, px] + c * cx - s * cy, x[k, py] + s * cx + c * cy) for cx, cy in model.body.corners]
            ax.add_patch(Polygon(poly, closed=True, fill=False, ec="tab:orange", lw=0.8, alpha=0.8))
        ax.plot(x[0, px], x[0, py], "o", color="tab:green", ms=8, label="start")
        if goal:
            gx, gy = goal.get(model.body.pose[0]), goal.get(model.body.pose[1])
            if gx is not None and gy is not None:
                ax.plot(gx, gy, "*", color="tab:red", ms=14, label="goal")
        ax.set_aspect("equal")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_title(f"{model.name}: path through the maze (car outline every 0.5 s)")
        ax.legend(loc="upper left", fontsize=8, **({"bbox_to_anchor": (1.01, 1)} if square else {}))
        fig.tight_layout()
        fig.savefig(out_dir / "maze.png", dpi=110)
        written.append(out_dir / "maze.png")

    fig = Figure(figsize=(9, 5))
    axes = fig.subplots(2, 1, sharex=True)
    mode_of = {m.name: m for m in model.modes}
    for sym in model.inputs:
        values = [float(mode_of[m].inputs[sym.name].subs(dict(zip(model.state_symbols, row))))
                  for m, row in zip(modes, x)]
        axes[0].step(t, values, where="post", label=f"{sym.name} (control)")
    if "u" in index and all(s.name != "u" for s in model.inputs):
        axes[0].plot(t, x[:, index["u"]], label="u (state)")
    axes[0].set_ylabel("control")
    axes[0].legend(fontsize=8, loc="upper right")
    shown = [model.body.pose[2]] if model.body is not None else names
    for n in shown:
        axes[1].plot(t, x[:, index[n]], label=n)
    forced = _forced_times(run_dir)
    for k, ft in enumerate(forced):
        for ax in axes:
            ax.axvline(ft, color="tab:red", ls=":", lw=1, label="forced transition" if k == 0 and ax is axes[1] else None)
    axes[1].set_ylabel("heading (rad)" if model.body is not None else "state")
    axes[1].set_xlabel("t (s)")
    axes[1].legend(fontsize=8, loc="upper right")
    fig.suptitle(f"{model.name}: control input and {'heading' if model.body else 'state'} against time")
    fig.tight_layout()
    fig.savefig(out_dir / "controls.png", dpi=110)
    written.append(out_dir / "controls.png")
    return written
