"""Runs lose nothing, and a noisy plant never hits a wall (checked independently of the kernels)."""

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from hybridgen.cli import main
from hybridgen.simulate.scenario import load_scenario
from hybridgen.sweep import load_sweep, run_sweep

from conftest import ROOT
from hg_reference import trajectory_clearance

DATA = ROOT / "tests" / "data"


def test_fifty_noisy_runs_per_car_and_maze_never_collide(tmp_path, hybridgen_cache):
    sweep = load_sweep(ROOT / "examples" / "sweeps" / "noisy.yaml")
    rows = run_sweep(sweep, tmp_path, workers=2, progress=False).rows
    assert len(rows) == len(sweep.runs) == 8 * 50
    by_scenario = {}
    for row in rows:
        folder = tmp_path / "runs" / row["run_id"]
        scenario = load_scenario(next(p for p in sweep.scenarios if Path(p).stem == row["scenario"]))
        clearance = trajectory_clearance(scenario.model, scenario.maze.walls, folder / "trajectory.csv")
        assert clearance > 0, f"{row['scenario']} {row['parameters']}: body touches a wall"
        assert row["collision"] == "False"
        by_scenario.setdefault(row["scenario"], []).append(row["reached"] == "True")
    # a regression guard on the success rate, which RELIABILITY.md reports in full
    for name, reached in by_scenario.items():
        assert np.mean(reached) >= 0.6, name


def test_resumed_sweep_does_not_redo_finished_runs(tmp_path, hybridgen_cache):
    text = (ROOT / "examples" / "sweeps" / "noisy.yaml").read_text()
    text = text.replace("{range: [0, 50]}", "{range: [0, 3]}").replace("save_runs: true", "save_runs: false")
    text = text.replace("../scenarios/", str(ROOT / "examples" / "scenarios") + "/")
    path = tmp_path / "small.yaml"
    path.write_text(text)
    sweep = load_sweep(path)
    out = tmp_path / "out"
    first = run_sweep(sweep, out, workers=1, progress=False).rows
    results = out / "results.csv"
    lines = results.read_text().splitlines()
    results.write_text("\n".join(lines[:10]) + "\n")  # as if killed after nine runs
    again = run_sweep(sweep, out, workers=1, progress=False).rows
    assert len(again) == len(first) == 24
    ids = [r["run_id"] for r in again]
    assert len(set(ids)) == len(ids)
    kept = {r["run_id"]: r["wall_s"] for r in first[:9]}
    assert all(r["wall_s"] == kept[r["run_id"]] for r in again if r["run_id"] in kept)


def test_a_results_file_of_other_columns_is_not_resumed(tmp_path, capsys):
    """Appending rows to a results.csv of another layout would shift every value under the wrong header."""
    text = (ROOT / "examples" / "sweeps" / "noisy.yaml").read_text().replace("{range: [0, 50]}", "{range: [0, 1]}")
    path = tmp_path / "one.yaml"
    path.write_text(text.replace("../scenarios/", str(ROOT / "examples" / "scenarios") + "/"))
    out = tmp_path / "out"
    out.mkdir()
    old = "run_id,scenario,variant,parameters,reached,time_to_goal\n"
    (out / "results.csv").write_text(old)
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "results.csv" in err[0] and "new --out folder" in err[0]
    assert (out / "results.csv").read_text() == old and not (out / "runs").exists()


def test_sweep_on_a_dask_local_cluster(tmp_path, hybridgen_cache):
    distributed = pytest.importorskip("dask.distributed")
    text = (ROOT / "examples" / "sweeps" / "noisy.yaml").read_text()
    text = text.replace("{range: [0, 50]}", "{range: [0, 2]}").replace("save_runs: true", "save_runs: false")
    text = text.replace("../scenarios/", str(ROOT / "examples" / "scenarios") + "/")
    path = tmp_path / "dask.yaml"
    path.write_text(text)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        rows = run_sweep(load_sweep(path), tmp_path / "out", scheduler=client, progress=False).rows
    assert len(rows) == 16 and all(r["collision"] == "False" for r in rows)
    assert (tmp_path / "out" / "summary.png").stat().st_size > 0


def _valid_record(folder):
    with open(folder / "trajectory.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert rows and all(len(r) == len(rows[0]) and None not in r.values() for r in rows)
    times = [float(r["t [s]"]) for r in rows]
    assert times == sorted(times)
    return json.loads((folder / "summary.json").read_text()), rows


def test_crashing_hook_still_leaves_a_valid_record(tmp_path, capsys, hybridgen_cache):
    out = tmp_path / "run"
    status = main(["run", str(DATA / "boxed_in.yaml"), "--out", str(out), "--quiet", "--hooks"])
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "hook raised RuntimeError" in err[0] and "boxed_in.yaml" in err[0]
    summary, rows = _valid_record(out)
    assert summary["interrupted"].startswith("HookError") and summary["blocked_stops"] == 1


def test_hook_needs_permission_to_run(tmp_path, capsys, hybridgen_cache):
    status = main(["run", str(DATA / "boxed_in.yaml"), "--out", str(tmp_path / "run"), "--quiet"])
    assert status == 2 and "--hooks" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_ctrl_c_leaves_a_valid_record(tmp_path, hybridgen_cache):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "hybridgen.cli", "run", str(DATA / "endless.yaml"),
                             "--out", str(out), "--quiet"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not (out / "decisions.csv").is_file() or len((out / "decisions.csv").read_text().splitlines()) < 20:
        assert time.monotonic() < deadline and proc.poll() is None, "the run did not get going"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    summary, rows = _valid_record(out)
    assert summary["interrupted"] == "KeyboardInterrupt" and summary["reached"] is False
    assert summary["decisions"] >= 19
    assert float(rows[-1]["t [s]"]) == pytest.approx(summary["simulated_time"])
