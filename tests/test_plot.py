"""Figures of a run: drawn without touching the user's matplotlib backend."""

import os
import subprocess
import sys

import pytest

from hybridgen.cli import main

from conftest import ROOT

SCENARIOS = ROOT / "examples" / "scenarios"


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory, hybridgen_cache):
    """A run folder of the paper's tracked car (``hybridgen run``)."""
    out = tmp_path_factory.mktemp("paper_tracked") / "run"
    assert main(["run", str(SCENARIOS / "paper_tracked.yaml"), "--out", str(out), "--quiet"]) == 0
    return out


def test_plotting_leaves_the_users_backend_alone(paper_run, tmp_path):
    """Importing and drawing with plot, sweep and bench keeps MPLBACKEND's backend and never loads pyplot."""
    code = (
        "import os, sys, matplotlib\n"
        "import hybridgen.plot, hybridgen.sweep, hybridgen.bench\n"
        f"sc = hybridgen.load_scenario({str(SCENARIOS / 'paper_tracked.yaml')!r})\n"
        f"hybridgen.plot.plot_run({str(paper_run)!r}, sc.model, sc.maze, sc.goal, out_dir={str(tmp_path)!r})\n"
        "print(matplotlib.get_backend(), os.environ['MPLBACKEND'], 'matplotlib.pyplot' in sys.modules)\n")
    env = dict(os.environ, MPLBACKEND="svg")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "svg", "False"]
    assert (tmp_path / "maze.png").stat().st_size > 10_000 and (tmp_path / "controls.png").stat().st_size > 10_000
