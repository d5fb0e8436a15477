"""Builds are safe to run at once, to kill, and to change (issue 5, item 3).

Four processes compiling one model at once end with one correct build; a build killed during the
C compile leaves the cache usable; a changed template, flag or build variable gives a new module,
never a stale one; a C compiler error is one line naming the generated file and line.
"""

import json
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from hybridgen.cli import main
from hybridgen.codegen import emit
from hybridgen.compiler import build
from hybridgen.compiler.build import build_key, build_model
from hybridgen.errors import BuildError
from hybridgen.kernels.compiled import Kernels
from hybridgen.model.system import load_model

from conftest import ROOT, model_path

MODEL = model_path("steering_wheel")  # one state, three modes: the quickest example to build

# Compile one model in a fresh process and report where its module is and what its flow gives.
BUILD_SCRIPT = textwrap.dedent("""
    import json, sys
    import numpy as np
    from hybridgen.kernels.compiled import compile_model
    k = compile_model(sys.argv[1])
    print(json.dumps({"dir": str(k.build.directory), "cached": k.build.cached,
                      "phi": float(k.flow("TWR", np.array([0.1]), 2.0)[0])}))
""")


def _builder(cache, env=None, **kwargs):
    return subprocess.Popen([sys.executable, "-c", BUILD_SCRIPT, str(MODEL)], cwd=ROOT, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ, "HYBRIDGEN_CACHE": str(cache), **(env or {})}, **kwargs)


def _assert_correct(kernels):
    # TWR turns the wheel at +0.01 rad/s: phi(t) = phi0 + 0.01 t
    assert kernels.flow("TWR", np.array([0.1]), 2.0)[0] == pytest.approx(0.12, abs=1e-12)
    assert kernels.flow("STOP", np.array([0.3]), 5.0)[0] == pytest.approx(0.3, abs=1e-12)


def _wrapper(tmp_path, body):
    """A compiler script: runs ``body`` (sh) with the arguments in "$@", then the real cc."""
    cc = tmp_path / "cc-wrapper"
    cc.write_text("#!/bin/sh\n" + textwrap.dedent(body) + '\nexec cc "$@"\n')
    cc.chmod(0o755)
    return cc


@pytest.fixture
def fresh_cache(tmp_path, monkeypatch):
    cache = tmp_path / "cache"
    monkeypatch.setenv("HYBRIDGEN_CACHE", str(cache))
    return cache


# ---------------------------------------------------------------------------------------------
# concurrent and interrupted builds

def test_four_processes_build_one_module(tmp_path):
    cache = tmp_path / "cache"
    procs = [_builder(cache) for _ in range(4)]
    results = []
    for p in procs:
        out, err = p.communicate(timeout=300)
        assert p.returncode == 0, err
        results.append(json.loads(out.splitlines()[-1]))
    assert len({r["dir"] for r in results}) == 1
    assert sum(not r["cached"] for r in results) == 1  # one built it, three waited and loaded it
    assert all(r["phi"] == pytest.approx(0.12, abs=1e-12) for r in results)
    entries = sorted(p.name for p in cache.iterdir())
    built = [e for e in entries if not e.startswith(".")]
    assert len(built) == 1 and built[0].startswith("steering_wheel-")
    assert not [e for e in entries if e.startswith(".build-")]  # no temporary folder left


def test_a_build_killed_during_the_c_compile_leaves_the_cache_usable(tmp_path, fresh_cache, monkeypatch):
    marker = tmp_path / "compiling"
    # With HG_TEST_SLOW set, the cffi module's compile step (-c, not the -fsyntax-only check) stalls.
    cc = _wrapper(tmp_path, """
        if [ -n "$HG_TEST_SLOW" ]; then
          case " $* " in
            *" -fsyntax-only "*) ;;
            *" -c "*) touch "$HG_TEST_SLOW"; sleep 120 ;;
          esac
        fi
    """)
    proc = _builder(fresh_cache, {"CC": str(cc), "HG_TEST_SLOW": str(marker)}, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not marker.exists():
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the build never reached the C compile"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the builder and its compiler, mid-compile
        proc.communicate()
    assert proc.returncode == -signal.SIGKILL
    left = [p.name for p in fresh_cache.iterdir() if not p.name.startswith(".steering_wheel")]
    assert left and all(name.startswith(".build-steering_wheel-") for name in left), left

    monkeypatch.setenv("CC", str(cc))  # the same key as the killed build
    result = build_model(MODEL)
    assert not result.cached and result.directory.is_dir()
    _assert_correct(Kernels(load_model(MODEL), result.module, result))
    assert not [p for p in fresh_cache.iterdir() if p.name.startswith(".build-")]  # cleaned up


# ---------------------------------------------------------------------------------------------
# what the cache key covers

def test_the_key_covers_model_templates_sources_flags_and_build_variables(tmp_path, monkeypatch):
    base = build_key(MODEL)
    assert build_key(MODEL) == base

    copy = tmp_path / "steering_wheel.yaml"
    copy.write_text(MODEL.read_text() + "# a comment\n")
    assert build_key(copy) != base

    with monkeypatch.context() as m:
        m.setattr(build, "MODULE_FLAGS", build.MODULE_FLAGS + ["-ffast-math"])
        assert build_key(MODEL) != base
    with monkeypatch.context() as m:
        m.setattr(build, "STRICT_FLAGS", build.STRICT_FLAGS + ["-Wshadow"])
        assert build_key(MODEL) != base
    for var in ("CFLAGS", "CPPFLAGS", "LDFLAGS", "CC"):
        with monkeypatch.context() as m:
            m.setenv(var, "-O0" if var != "CC" else "gcc")
            assert build_key(MODEL) != base, var

    templates = tmp_path / "templates"
    shutil.copytree(build.TEMPLATE_DIR, templates)
    with monkeypatch.context() as m:
        m.setattr(build, "TEMPLATE_DIR", templates)
        assert build_key(MODEL) == base
        with open(templates / "model.c.jinja", "a") as fh:
            fh.write("/* changed */\n")
        assert build_key(MODEL) != base

    package = tmp_path / "hybridgen"
    shutil.copytree(build._PACKAGE_DIR, package, ignore=shutil.ignore_patterns("__pycache__"))
    with monkeypatch.context() as m:
        m.setattr(build, "_PACKAGE_DIR", package)
        assert build_key(MODEL) == base
        with open(package / "report" / "plot.py", "a") as fh:  # does not shape the C
            fh.write("# changed\n")
        assert build_key(MODEL) == base
        with open(package / "solve" / "cascade.py", "a") as fh:
            fh.write("# changed\n")
        assert build_key(MODEL) != base


def test_a_changed_template_or_flag_is_never_served_a_stale_module(tmp_path, monkeypatch):
    first = build_model(MODEL)  # the session cache: usually built already by other tests
    again = build_model(MODEL)
    assert again.cached and again.directory == first.directory

    with monkeypatch.context() as m:
        m.setattr(build, "MODULE_FLAGS", build.MODULE_FLAGS + ["-DHG_TEST_FLAG=1"])
        flagged = build_model(MODEL)
    assert not flagged.cached and flagged.directory != first.directory
    _assert_correct(Kernels(load_model(MODEL), flagged.module, flagged))

    templates = tmp_path / "templates"
    shutil.copytree(build.TEMPLATE_DIR, templates)
    with open(templates / "model.c.jinja", "a") as fh:
        fh.write("/* hybridgen test: a changed template */\n")
    with monkeypatch.context() as m:
        m.setattr(build, "TEMPLATE_DIR", templates)
        m.setattr(emit, "TEMPLATE_DIR", templates)
        changed = build_model(MODEL)
    assert not changed.cached and changed.directory not in (first.directory, flagged.directory)
    assert "a changed template" in (changed.directory / "src" / "steering_wheel.c").read_text()
    assert "a changed template" not in (first.directory / "src" / "steering_wheel.c").read_text()
    _assert_correct(Kernels(load_model(MODEL), changed.module, changed))

    assert build_model(MODEL).directory == first.directory  # and the original is still served


# ---------------------------------------------------------------------------------------------
# compiler errors

def _assert_one_line_naming(exc, line, says):
    text = str(exc)
    assert "\n" not in text and "Traceback" not in text, text
    assert f"steering_wheel.c:{line}: " in text and says in text, text
    assert os.path.isfile(exc.file), f"the error names {exc.file}, which does not exist"
    assert exc.line == line


def test_a_broken_template_names_the_generated_file_and_line(tmp_path, fresh_cache, monkeypatch):
    templates = tmp_path / "templates"
    shutil.copytree(build.TEMPLATE_DIR, templates)
    with open(templates / "model.c.jinja", "a") as fh:
        fh.write("static int hg_broken(void) { return undeclared_name; }\n")
    monkeypatch.setattr(build, "TEMPLATE_DIR", templates)
    monkeypatch.setattr(emit, "TEMPLATE_DIR", templates)
    with pytest.raises(BuildError) as info:
        build_model(MODEL)
    source = open(info.value.file).read().splitlines()
    line = next(i for i, text in enumerate(source, 1) if "undeclared_name" in text)
    _assert_one_line_naming(info.value, line, "undeclared_name")


def test_a_compiler_error_is_one_line_on_the_command_line(tmp_path, fresh_cache, monkeypatch, capfd):
    cc = _wrapper(tmp_path, """
        for a in "$@"; do case "$a" in *.c) src="$a" ;; esac; done
        case " $* " in *" -fsyntax-only "*)
          echo "$src: In function 'flow_TWR':" >&2
          echo "$src:41:5: error: injected failure" >&2
          echo "cc1: all warnings being treated as errors" >&2
          exit 1 ;;
        esac
    """)
    monkeypatch.setenv("CC", str(cc))
    with pytest.raises(BuildError) as info:
        build_model(MODEL)
    _assert_one_line_naming(info.value, 41, "C compiler: error: injected failure")
    capfd.readouterr()

    out = tmp_path / "generated"
    assert main(["compile", str(MODEL), "--out", str(out)]) == 2
    err = capfd.readouterr().err.splitlines()
    assert err[-1].startswith("hybridgen: error: ")
    assert "steering_wheel.c:41: C compiler: error: injected" in err[-1]
    assert all(line.startswith("  ") for line in err[:-1])  # the rest is progress, no traceback
    assert not out.exists()


def test_an_error_in_the_cffi_compile_is_one_line_too(tmp_path, fresh_cache, monkeypatch, capfd):
    # The strict check passes; the module's own compile (distutils, through cffi) fails.
    cc = _wrapper(tmp_path, """
        for a in "$@"; do case "$a" in *steering_wheel.c) src="$a" ;; esac; done
        case " $* " in *" -fsyntax-only "*) ;; *" -c "*)
          if [ -n "$src" ]; then echo "$src:7:1: error: injected module failure" >&2; exit 1; fi ;;
        esac
    """)
    monkeypatch.setenv("CC", str(cc))
    with pytest.raises(BuildError) as info:
        build_model(MODEL)
    _assert_one_line_naming(info.value, 7, "injected module failure")
    assert "injected" not in capfd.readouterr().err  # the compiler's output went into the message only
