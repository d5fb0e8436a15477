"""Figures of a run: drawn without touching the user's matplotlib backend."""

import os
import subprocess
import sys


def test_plotting_leaves_the_users_backend_alone(example_run, tmp_path):
    """Importing and drawing with plot, animate and sweep keeps MPLBACKEND's backend and never loads pyplot."""
    paper_run = example_run("paper_tracked")
    code = (
        "import os, sys, matplotlib\n"
        "import hybridgen.report.plot, hybridgen.report.animate, hybridgen.sweep\n"
        f"hybridgen.report.plot.plot_run({str(paper_run)!r}, out_dir={str(tmp_path)!r})\n"
        "print(matplotlib.get_backend(), os.environ['MPLBACKEND'], 'matplotlib.pyplot' in sys.modules)\n")
    env = dict(os.environ, MPLBACKEND="svg")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, cwd=tmp_path,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["svg", "svg", "False"]
    assert (tmp_path / "maze.png").stat().st_size > 10_000 and (tmp_path / "controls.png").stat().st_size > 10_000
