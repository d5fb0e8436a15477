"""The emitted C in float (``hybridgen compile --real float``): it computes in float throughout,
and the supervisor decides with it as with double on the paper maze and the example mazes.

Float's tolerances (hybridgen/codegen/constants.py) bracket a violation to 2e-5 s; rounding in
float moves a time or a dwell by about 1e-7 s on these runs. The closed loops below run once in
each type from the same scenario: every decision must be the same switch at the same time with
the same dwell, within FLOAT_TOL; the float run must reach the goal with no collision (the
independent clearance check on the true walls), its smallest clearance within 1 mm of double's.
"""

import re

import pytest

from conftest import ROOT

FLOAT_TOL = 1e-4  # s: times and dwells of the same decision in float and in double
CLEARANCE_TOL = 1e-3  # m
KNOWN_MAZES = [f"{maze}_{car}" for maze in ("paper", "slalom", "stairs", "dead_end") for car in ("tracked", "wheeled")]
# the time-of-day quantities that stay double in a float build (api.h.jinja says why)
DOUBLE_ALLOWED = re.compile(r"\bdouble (now|deadline|stop_at|last_now|plan_start)\b|\bdouble \(\*clock\)|"
                            r"\btypedef double\b|\(double\)")


@pytest.fixture(scope="module")
def float_kernels(hybridgen_cache):
    """Float kernels sized for these scenarios' horizon (H = 1 s, t_min = 0.1 s: 11 segments), as
    an export sizes them."""
    from hybridgen.codegen.constants import max_segments_for
    from hybridgen.kernels.compiled import compile_model

    built = {}

    def get(path):
        if path not in built:
            built[path] = compile_model(path, real="float", max_segments=max_segments_for(1.0, 0.1))
        return built[path]

    return get


def _run(scenario, kernels):
    from hybridgen.simulate.run import run_scenario

    return run_scenario(scenario, kernels)


def _lockstep(ours, theirs):
    """The decisions the two runs share from the start: same switch, time and dwell within FLOAT_TOL."""
    same = 0
    for a, b in zip(ours, theirs):
        if ((a.from_mode, a.to_mode) != (b.from_mode, b.to_mode) or abs(a.time - b.time) > FLOAT_TOL
                or abs(a.dwell - b.dwell) > FLOAT_TOL):
            break
        same += 1
    return same


@pytest.mark.parametrize("name", KNOWN_MAZES)
def test_float_decides_as_double_on_the_known_mazes(name, kernels, float_kernels):
    from hybridgen.simulate.scenario import load_scenario

    scenario = load_scenario(ROOT / "examples" / "scenarios" / f"{name}.yaml")
    double = _run(scenario, kernels(scenario.model.name))
    single = _run(scenario, float_kernels(scenario.model.path))
    assert float_kernels(scenario.model.path).real.itemsize == 4
    same = _lockstep(single.decisions, double.decisions)
    report = (f"{name}: {same} of {len(double.decisions)} decisions agree; smallest clearance float "
              f"{single.min_clearance:.4f} m, double {double.min_clearance:.4f} m")
    print(report)
    assert same == len(double.decisions) == len(single.decisions), report
    assert single.reached and double.reached and not single.collision, report
    assert single.min_clearance >= 0 and abs(single.min_clearance - double.min_clearance) <= CLEARANCE_TOL, report


def test_float_explores_safely_where_its_decisions_part_from_double(kernels, float_kernels):
    """An exploring run: the field and the walls seen change with every rounding, so the two runs
    part after a few decisions (6 of 32 here); both must still reach the goal without a collision."""
    from hybridgen.simulate.scenario import load_scenario

    scenario = load_scenario(ROOT / "examples" / "scenarios" / "explore_u_trap_wheeled.yaml")
    double = _run(scenario, kernels(scenario.model.name))
    single = _run(scenario, float_kernels(scenario.model.path))
    same = _lockstep(single.decisions, double.decisions)
    print(f"explore_u_trap_wheeled: the first {same} of {len(double.decisions)} decisions agree; smallest "
          f"clearance float {single.min_clearance:.4f} m, double {double.min_clearance:.4f} m")
    assert same >= 1
    assert single.reached and not single.collision and single.min_clearance >= 0


@pytest.mark.parametrize("name", ["tracked_car", "wheeled_car", "steering_wheel", "two_tanks"])
def test_float_c_computes_in_float_and_is_deterministic(name, models):
    """Only time-of-day quantities stay double; every number has its f suffix; emitting again
    gives the same bytes. (The build compiles it with -Wdouble-promotion -Werror as well.)"""
    from hybridgen.codegen.emit import emit_model
    from hybridgen.solve.cascade import solve_model

    solution = solve_model(models(name))
    files = emit_model(solution, real="float").files
    assert files == emit_model(solution, real="float").files
    assert f"typedef float {name}_real;" in files[f"{name}.h"]
    for fname, text in files.items():
        code = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
        for line in code.splitlines():
            if "double" in line:
                assert DOUBLE_ALLOWED.search(line), f"{fname}: {line.strip()}"
    body = re.sub(r"/\*.*?\*/", "", files[f"{name}.c"], flags=re.S)
    assert not re.search(r"(?<![\w.])\d+\.\d*(?:e[-+]?\d+)?(?![\wf.)])", body.split("#include \"hg_runtime.c\"")[0]
                         .replace("HG_R(", "(")), "a number without its f suffix"


def test_kernels_sized_for_a_horizon_refuse_a_longer_one(float_kernels):
    from hybridgen.kernels.compiled import KernelError
    from hybridgen.supervisor import Supervisor

    k = float_kernels(ROOT / "examples" / "models" / "tracked_car.yaml")
    assert k.max_segments == 11
    with pytest.raises(KernelError, match=r"hold traces of 11 segments .*--horizon 2"):
        Supervisor(k, k.environment(), horizon=2.0, t_min=0.1, t_max=0.4)
    Supervisor(k, k.environment(), horizon=1.0, t_min=0.1, t_max=0.4)  # what they were built for
