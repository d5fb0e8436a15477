"""``python bench/revisions.py REV [REV ...]``: the paper maze's decision latency at several revisions, side by side.

Each revision (a git commit, or ``.`` for the working tree) is checked out into a temporary git
worktree with its own kernel cache; a child process of this Python runs its ``run_scenario`` on
the two paper-maze scenarios and reports every decision's latency (ms, state in to command out).
Revisions take turns, round after round, so the machine's load falls on all of them alike. Writes a
markdown table (median and p99 per car and revision, and the ratio of medians to the first
revision) to ``--out``. Speed is reported, never asserted.
"""

import argparse
import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ("examples/scenarios/paper_tracked.yaml", "examples/scenarios/paper_wheeled.yaml")
# What the child runs inside a revision's tree: every decision's latency, per scenario, as JSON.
CHILD = """
import json, sys
from hybridgen.kernels.compiled import compile_model
from hybridgen.simulate.run import run_scenario
from hybridgen.simulate.scenario import load_scenario
out = {}
for path in sys.argv[2:]:
    sc = load_scenario(path)
    k = compile_model(sc.model.path)
    lat = []
    for _ in range(int(sys.argv[1])):
        lat += [d.latency_ms for d in run_scenario(sc, k).decisions]
    out[path] = lat
print(json.dumps(out))
"""


def _checkout(rev, work):
    """The tree of ``rev`` (``.``: this working tree) and whether it is a temporary worktree."""
    if rev == ".":
        return ROOT, False
    tree = work / rev
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(tree), rev], check=True)
    return tree, True


def _measure(tree, runs):
    env = dict(os.environ, PYTHONPATH=str(tree), HYBRIDGEN_CACHE=str(tree / ".cache" / "revisions"))
    out = subprocess.run([sys.executable, "-c", CHILD, str(runs), *SCENARIOS], cwd=tree, env=env,
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                epilog="example: python bench/revisions.py df05c63 HEAD . --rounds 5")
    p.add_argument("revs", nargs="+", help="git revisions; '.' is the working tree")
    p.add_argument("--rounds", type=int, default=5, help="rounds of turns (default 5)")
    p.add_argument("--runs", type=int, default=2, help="closed-loop runs per scenario in a turn (default 2)")
    p.add_argument("--out", default=str(ROOT / "bench" / "revisions.md"), help="markdown to write")
    p.add_argument("--note", default="", help="a paragraph under the table: what the revisions change")
    a = p.parse_args(argv)
    work = Path(tempfile.mkdtemp(prefix="hybridgen-revisions-"))
    trees = {}
    try:
        for rev in a.revs:
            trees[rev] = _checkout(rev, work)
        latency = {rev: {s: [] for s in SCENARIOS} for rev in a.revs}
        for _ in range(a.rounds):
            for rev in a.revs:
                for s, values in _measure(trees[rev][0], a.runs).items():
                    latency[rev][s] += values
                print(f"  {rev}: {', '.join(f'{np.median(v):.3f} ms' for v in latency[rev].values())}", flush=True)
    finally:
        for tree, temporary in trees.values():
            if temporary:
                subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], check=False)
        shutil.rmtree(work, ignore_errors=True)
    names = {rev: subprocess.run(["git", "-C", str(ROOT), "log", "-1", "--format=%h %s", rev], capture_output=True,
                                 text=True).stdout.strip() if rev != "." else "working tree" for rev in a.revs}
    lines = ["## Decision latency across revisions", "",
             f"`python bench/revisions.py {' '.join(a.revs)} --rounds {a.rounds} --runs {a.runs}` on "
             f"{platform.node()} ({os.cpu_count()} cores, load {os.getloadavg()[0]:.2f} at the end): the paper "
             "maze's decision latency (ms, state in to command out), each revision's runs taking turns.", "",
             "| revision | car | decisions | median | p99 | median / first revision's |", "|---|---|---|---|---|---|"]
    first = a.revs[0]
    for rev in a.revs:
        for s in SCENARIOS:
            v = np.array(latency[rev][s])
            ratio = np.median(v) / np.median(latency[first][s])
            lines.append(f"| {names[rev]} | {Path(s).stem} | {len(v)} | {np.median(v):.3f} | "
                         f"{np.percentile(v, 99):.3f} | {ratio:.2f} |")
    if a.note:
        lines += ["", a.note]
    Path(a.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
