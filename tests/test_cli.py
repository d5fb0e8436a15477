"""The command line: bad files give one line and exit status 2; --help teaches."""

import subprocess
import sys

import pytest

from conftest import ROOT


def _hybridgen(*args):
    return subprocess.run([sys.executable, "-m", "hybridgen.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=ROOT, timeout=60)


# Every file of tests/bad_inputs/ through every command: tests/test_bad_inputs.py.
def test_error_names_key_and_line():
    out = _hybridgen("check", ROOT / "tests" / "bad_inputs" / "unknown_mode.yaml")
    assert "unknown_mode.yaml:5: transitions[0].to:" in out.stderr


@pytest.mark.parametrize("command", ["compile", "check", "show", "run", "plot", "animate", "export"])
def test_every_command_has_help_with_an_example(command):
    out = _hybridgen(command, "--help")
    assert out.returncode == 0 and "example:" in out.stdout and "hybridgen " + command in out.stdout


def test_check_reports_forced_transitions_and_properness():
    out = _hybridgen("check", ROOT / "examples" / "models" / "wheeled_car.yaml")
    assert out.returncode == 0
    assert "forced -> hold_fwd" in out.stdout and "properness:" in out.stdout


def test_check_flags_a_model_that_is_not_proper(tmp_path):
    # Two forced invariants whose boundaries meet at phi = pi/4: a finding of the properness
    # analysis, reported with the rest of check's output and exit status 1. (Invariants that fail
    # at exactly the same states, such as phi <= pi/4 twice, are refused when the file is read:
    # tests/bad_inputs/not_proper.yaml, exit status 2 for every command.)
    text = (ROOT / "examples" / "models" / "steering_wheel.yaml").read_text().replace(
        '[{expr: "phi <= pi/4", forced: STOP}]',
        '[{expr: "phi <= pi/4", forced: STOP}, {expr: "phi**2 <= pi**2/16", forced: TWL}]')
    model = tmp_path / "improper.yaml"
    model.write_text(text)
    out = _hybridgen("check", model)
    assert out.returncode == 1 and "not proper" in out.stdout
    assert "modes (3):" in out.stdout and out.stderr == ""


def test_show_prints_the_solution_and_the_c(hybridgen_cache):
    out = _hybridgen("show", ROOT / "examples" / "models" / "wheeled_car.yaml", "--mode", "steer_left")
    assert out.returncode == 0
    assert "fresnelc" in out.stdout and "static void flow_steer_left_fwd" in out.stdout


def test_two_tanks_compile_says_it_falls_back_to_numeric(tmp_path, hybridgen_cache):
    out = _hybridgen("compile", ROOT / "examples" / "models" / "two_tanks.yaml", "--out", tmp_path)
    assert out.returncode == 0 and "numeric (RK4)" in out.stdout
    assert (tmp_path / "two_tanks" / "two_tanks.c").is_file()


def test_show_prints_only_the_chosen_modes_c(tmp_path, hybridgen_cache):
    """A mode whose name ends another's ('left', 'fast_left') shows its own functions only."""
    model = tmp_path / "names.yaml"
    model.write_text("name: names\nstates: {x: {}}\ninputs: {v: {}}\nplant: {x: v}\n"
                     "modes:\n  - {name: left, inputs: {v: 1}}\n  - {name: fast_left, inputs: {v: 2}}\n"
                     "cost: x**2\n")
    out = _hybridgen("show", model, "--mode", "left")
    assert out.returncode == 0, out.stderr
    assert "static void flow_left(" in out.stdout and "flow_fast_left" not in out.stdout
    assert "Mode 0: left (names.yaml, line 6)" in out.stdout


def test_the_c_cites_each_family_value_and_each_transition_line():
    text = (ROOT / "generated" / "wheeled_car" / "wheeled_car.c").read_text()
    assert "Mode 3: hold_fwd (wheeled_car.yaml, line 38: du = hold at line 44; v = fwd at line 48)" in text
    assert "/* steer_left_rev (line 54) */" in text and "/* hold_stop (line 55) */" in text


def test_a_guard_is_cited_as_written_with_its_line(tmp_path, hybridgen_cache):
    model = tmp_path / "guarded.yaml"
    model.write_text("name: guarded\nstates: {x: {}}\ninputs: {v: {}}\nplant: {x: v}\n"
                     "modes:\n  - {name: a, inputs: {v: 1}}\n  - {name: b, inputs: {v: -1}}\n"
                     "transitions:\n  - {from: a, to: b,\n     guard: \"x >=  2*(1 + 1/2)\"}\n"
                     "cost: x**2\n")
    out = _hybridgen("compile", model, "--out", tmp_path)
    assert out.returncode == 0, out.stderr
    text = (tmp_path / "guarded" / "guarded.c").read_text()
    assert "/* a -> b (line 9) */" in text and "/* guard (line 10): x >= 2*(1 + 1/2) */" in text


def test_a_clearance_is_never_printed_as_negative_zero():
    from hybridgen.cli import _metres

    assert _metres(0.05) == "0.0500" and _metres(0.0) == "0.0000" and _metres(-0.0) == "0.0000"
    assert _metres(-2e-5) == "-2.0e-05" and _metres(-0.01) == "-0.0100"


def test_run_prints_the_deadline_its_worst_decision_and_their_policy(tmp_path):
    scenario = tmp_path / "deadline.yaml"
    text = (ROOT / "examples" / "scenarios" / "paper_tracked.yaml").read_text()
    for old, new in (("../models/", f"{ROOT}/examples/models/"), ("../mazes/", f"{ROOT}/examples/mazes/"),
                     ("t_run: 0.0}", "t_run: 0.0, deadline: 0.005}")):
        text = text.replace(old, new)
    scenario.write_text(text)
    out = _hybridgen("run", scenario, "--out", tmp_path / "run", "--quiet")
    assert out.returncode == 0, out.stderr
    row = next(line for line in out.stdout.splitlines() if line.startswith("deadline / max latency (ms)"))
    assert row.split()[5] == "5" and ("decisions at SCHED_FIFO 10" in row or "decisions at normal (" in row)
