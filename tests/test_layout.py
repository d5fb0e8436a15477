"""The code's shape: the pipeline's layers (import-linter), no import cycle, lint clean (ruff)."""

import shutil
import subprocess
import sys
from pathlib import Path

import grimp
import pytest

ROOT = Path(__file__).resolve().parent.parent
BIN = Path(sys.executable).parent


def _tool(name):
    path = BIN / name
    if not path.exists() and shutil.which(name) is None:
        pytest.fail(f"{name} is not installed: it is in the test extras (pip install -e '.[test]')")
    return str(path if path.exists() else shutil.which(name))


def test_each_stage_imports_only_the_stages_before_it():
    out = subprocess.run([_tool("lint-imports"), "--no-cache"], capture_output=True, text=True, cwd=ROOT)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert "0 broken" in out.stdout


def _cycle(graph):
    """Give one import cycle among the package's modules (a list of names), or None."""
    state, stack = {}, []

    def visit(module):
        state[module] = "open"
        stack.append(module)
        for target in sorted(graph.find_modules_directly_imported_by(module)):
            if target == "hybridgen":  # the package's __init__: the version and lazy public names
                continue
            if state.get(target) == "open":
                return stack[stack.index(target):] + [target]
            if target not in state and (found := visit(target)):
                return found
        stack.pop()
        state[module] = "done"
        return None

    for module in sorted(graph.modules):
        if module not in state and module != "hybridgen" and (found := visit(module)):
            return found
    return None


def test_no_module_imports_itself_back_through_others():
    graph = grimp.build_graph("hybridgen")
    assert _cycle(graph) is None, " -> ".join(_cycle(graph))


def test_the_cycle_finder_finds_a_cycle(tmp_path, monkeypatch):
    for name, body in (("a.py", "from pkg import b\n"), ("b.py", "from pkg import c\n"),
                       ("c.py", "from pkg import a\n")):
        (tmp_path / "pkg").mkdir(exist_ok=True)
        (tmp_path / "pkg" / name).write_text(body)
    (tmp_path / "pkg" / "__init__.py").write_text("")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert _cycle(grimp.build_graph("pkg")) == ["pkg.a", "pkg.b", "pkg.c", "pkg.a"]


def test_ruff_finds_nothing():
    out = subprocess.run([_tool("ruff"), "check", "hybridgen", "tests", "bench"], capture_output=True, text=True,
                         cwd=ROOT)
    assert out.returncode == 0, out.stdout[-4000:]
