"""``make bench-physics`` (``python bench/physics.py``): both PyBullet robots through the mazes (issue 13).

Runs ``examples/sweeps/physics.yaml`` (resumable: finished runs in ``--out``/results.csv are kept)
and writes ``bench/physics.md`` (the "Real robots in a physics engine" section of BENCHMARKS.md),
``bench/physics.json`` and ``docs/physics_sweep.png``. Per scenario and variant: reached (time to
goal) and the engine's contact points; for the plain variant the engine's smallest robot-wall
distance, the prediction error at the end of a dwell, the decision latency and the engine's step
time; per robot the issue's targets, the prediction error pooled over every dwell, and the
decision latency beside the model-plant runs of the same scenarios. Speed is reported, never
asserted. About 40 minutes on 2 cores.
"""

import argparse
import csv
import json
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from benchmarks import _LoadWatch, _machine, _machine_text, _revision  # noqa: E402

from hybridgen.sweep import load_sweep, run_sweep  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ROOT / "examples" / "sweeps" / "physics.yaml"
ROBOTS = ("racecar", "husky")
PLAIN, MODEL = "plain", "model"  # the variant with the plant files as written, and the model as its own plant


def _robot(scenario):
    return next(r for r in ROBOTS if f"_{r}" in scenario)


def _errors(run_dir):
    """The run's per-dwell prediction errors (n x 3: position m, heading rad, body corners m)."""
    path = Path(run_dir) / "predictions.csv"
    if not path.is_file():
        return np.zeros((0, 3))
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    return np.array([[float(r["position_error [m]"]), float(r["heading_error [rad]"]), float(r["body_error [m]"])]
                     for r in rows]).reshape(-1, 3)


def _cell(row):
    if row is None:
        return "-"
    reached = f"{float(row['time_to_goal']):.1f} s" if row["reached"] == "True" else "no"
    return f"{reached} / {int(float(row['contacts'] or 0))}"


def _stat(values, q):
    return float(np.percentile(values, q)) if len(values) else float("nan")


def report(rows, out, machine, minutes):
    """Give (markdown, json-able dict) of the sweep's ``rows``, run in ``minutes`` on ``machine``;
    the run folders are in ``out``/runs."""
    variants = list(dict.fromkeys(r["variant"] for r in rows))
    table = {}
    for r in rows:
        table.setdefault(r["scenario"], {})[r["variant"]] = r
    scenarios = sorted(table, key=lambda s: (ROBOTS.index(_robot(s)), s))
    head = ["scenario"] + [f"{v}" for v in variants] + [
        "engine clearance (m)", "prediction error (m)", "body corners p99 (m)", "latency (ms)", "engine step (ms)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    per_robot = {robot: {"runs": 0, "reached": 0, "contact_runs": 0, "errors": [], "latency": [], "model_latency": []}
                 for robot in ROBOTS}
    for s in scenarios:
        plain, robot = table[s].get(PLAIN), _robot(s)
        cells = [f"`{s}`"] + [_cell(table[s].get(v)) for v in variants]
        if plain is not None:
            errors = _errors(out / "runs" / plain["run_id"])
            agg = per_robot[robot]
            agg["runs"] += 1
            agg["reached"] += plain["reached"] == "True"
            agg["contact_runs"] += float(plain["contacts"] or 0) > 0
            agg["errors"].append(errors)
            agg["latency"].append(float(plain["latency_median_ms"]))
            if MODEL in table[s]:
                agg["model_latency"].append(float(table[s][MODEL]["latency_median_ms"]))
            cells += [f"{float(plain['engine_min_clearance']):.3f}",
                      f"{_stat(errors[:, 0], 50):.3f} / {_stat(errors[:, 0], 99):.3f}",
                      f"{_stat(errors[:, 2], 99):.3f}",
                      f"{float(plain['latency_median_ms']):.2f} / {float(plain['latency_p99_ms']):.1f}",
                      f"{float(plain['engine_step_median_ms']):.2f}"]
        lines.append("| " + " | ".join(cells) + " |")
    summary = {}
    target_lines = ["| robot | plain runs | reached | runs with a contact | prediction error, pose point (m) | "
                    "heading (rad) | body corners (m) | median latency, engine / model plant (ms) |",
                    "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for robot, agg in per_robot.items():
        if not agg["runs"]:
            continue
        e = np.vstack(agg["errors"]) if agg["errors"] else np.zeros((0, 3))
        summary[robot] = {"runs": agg["runs"], "reached": agg["reached"], "contact_runs": agg["contact_runs"],
                          "dwells": len(e), **{f"{name}_median": _stat(e[:, k], 50) for k, name in
                                                enumerate(("position_m", "heading_rad", "body_m"))},
                          **{f"{name}_p99": _stat(e[:, k], 99) for k, name in
                             enumerate(("position_m", "heading_rad", "body_m"))},
                          "latency_median_ms": float(np.median(agg["latency"])),
                          "model_latency_median_ms": (float(np.median(agg["model_latency"]))
                                                      if agg["model_latency"] else None)}
        m = summary[robot]
        model = f"{m['model_latency_median_ms']:.2f}" if m["model_latency_median_ms"] is not None else "-"
        target_lines.append(
            f"| {robot} | {m['runs']} | {m['reached']} ({m['reached'] / m['runs']:.0%}) | {m['contact_runs']} | "
            f"{m['position_m_median']:.3f} / {m['position_m_p99']:.3f} | "
            f"{m['heading_rad_median']:.3f} / {m['heading_rad_p99']:.3f} | "
            f"{m['body_m_median']:.3f} / {m['body_m_p99']:.3f} | {m['latency_median_ms']:.2f} / {model} |")
    md = "\n".join([
        "## Real robots in a physics engine",
        "",
        "`make bench-physics` (`python bench/physics.py`) runs `examples/sweeps/physics.yaml`: PyBullet's",
        "racecar and Husky through the paper maze, the example mazes and the four micromouse mazes, scaled",
        "by robot length over the paper car's 0.7 m (the racecar's micromouse mazes also by its turning",
        "radius, `*_wide`), each in the variants of the sweep file. A cell is reached (time to goal) /",
        "the engine's robot-wall contact points. The columns after the variants are the plain run's:",
        "the engine's smallest robot-wall distance, the pose point's prediction error at the end of a",
        "dwell (median / p99), the body corners' (p99), decision latency (median / p99) and the",
        "engine's step with its contact query, outside the decision.",
        "",
        f"Measured at {_revision() or 'an unknown revision'} in {minutes:.0f} minutes (2 workers) on",
        f"{_machine_text(machine, own_load=2)}",
        "",
        *lines,
        "",
        "![physics sweep](docs/physics_sweep.png)",
        "",
        "Per robot, plain runs (prediction errors pooled over every dwell: median / p99; latency: the",
        "median of the runs' medians, with the engine and with the model as its own plant):",
        "",
        *target_lines,
        "",
    ])
    return md, {"machine": machine, "revision": _revision(), "minutes": minutes, "robots": summary, "rows": rows}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--out", default=str(ROOT / "runs" / "physics"), help="the sweep's folder (default runs/physics)")
    p.add_argument("--workers", type=int, default=2, help="runs at once (default 2)")
    p.add_argument("--render", action="store_true", help="run nothing: write the report from --out/results.csv")
    args = p.parse_args(argv)
    out = Path(args.out)
    if args.render:  # the machine and the time as the last measurement recorded them
        data = json.loads((ROOT / "bench" / "physics.json").read_text())
        machine, minutes = data["machine"], data["minutes"]
        with open(out / "results.csv", newline="") as fh:
            rows = list(csv.DictReader(fh))
    else:
        machine, start = _machine(), time.perf_counter()
        with _LoadWatch() as load:
            rows = run_sweep(load_sweep(SWEEP), out, workers=args.workers).rows
        machine.update(load_average_end=list(os.getloadavg()), load_average_max=load.max)
        minutes = (time.perf_counter() - start) / 60
    md, data = report(rows, out, machine, minutes)
    (ROOT / "bench" / "physics.md").write_text(md)
    (ROOT / "bench" / "physics.json").write_text(json.dumps(data, indent=1) + "\n")
    shutil.copyfile(out / "summary.png", ROOT / "docs" / "physics_sweep.png")
    print(f"bench/physics.md, bench/physics.json and docs/physics_sweep.png written ({len(rows)} runs)")


if __name__ == "__main__":
    main()
