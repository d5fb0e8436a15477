"""``hybridgen export`` (issue 11): the model's C as a folder that builds and runs without Python.

The exported folder is written outside the repository (pytest's tmp_path) and built there with
plain ``make`` and with ``cmake`` on the host; the host example's decisions on the paper maze must
be the Python supervisor's (``run_scenario`` with the compiled kernels). Cross-compiled with
``-Werror`` for the Cortex-M4F (mps2-an386) and the Cortex-M7 (mps2-an500) and run under
qemu-system-arm with semihosting, its decisions must be the host's, printed digit for digit.

The cross and QEMU tests skip, saying why, only where the tools are missing (``make mcu-tools``,
which ``make test`` runs, installs them with apt); so do the CMake tests without cmake.
"""

import math
import re
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT, model_path

SCENARIOS = ROOT / "examples" / "scenarios"
MCU_PACKAGES = "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm"
QEMU = ["qemu-system-arm", "-nographic", "-semihosting-config", "enable=on,target=native", "-icount", "shift=0"]
BOARDS = ("mps2-an386", "mps2-an500")
DWELL_TOL = 1e-12  # s
FLOAT_TOL = 1e-4  # s: a float build's times and dwells against double's (tests/test_float.py)
TIMEOUT_S = 300


def _hybridgen(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "hybridgen.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=TIMEOUT_S)


def _run(cmd, cwd):
    return subprocess.run([str(c) for c in cmd], capture_output=True, text=True, cwd=cwd, timeout=TIMEOUT_S)


def _built(cmd, cwd):
    out = _run(cmd, cwd)
    assert out.returncode == 0, f"{' '.join(map(str, cmd))} failed:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out


def _decisions(text):
    """The example's decision lines as (t, from, to, dwell, cost, instructions, stack) tuples."""
    rows = []
    for line in text.splitlines():
        if not line or line.startswith("#") or line.startswith("t,"):
            continue
        t, src, dst, dwell, cost, instructions, stack = line.split(",")
        rows.append((float(t), src, None if dst == "-" else dst, float(dwell), float(cost),
                     None if instructions == "-" else int(instructions), None if stack == "-" else int(stack)))
    return rows


def _columns(text, n=5):
    """The decision lines' first n columns as printed (time, modes, dwell, cost to 17 digits)."""
    return [",".join(line.split(",")[:n]) for line in text.splitlines() if line and not line.startswith("#")]


def _cross_tools():
    """Skip unless the Arm cross compiler, newlib's semihosting library and QEMU are installed."""
    missing = [tool for tool in ("arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(tool) is None]
    if "arm-none-eabi-gcc" not in missing:
        specs = _run(["arm-none-eabi-gcc", "-print-file-name=rdimon.specs"], ROOT).stdout.strip()
        if specs == "rdimon.specs":
            missing.append("newlib for arm-none-eabi")
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed: `make mcu-tools` installs {MCU_PACKAGES} with apt")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A factory ``exported(car, real)``: the export folder of examples/models/<car>.yaml in the real
    type ``real`` (default double), written once."""
    done = {}

    def get(car, real="double"):
        if (car, real) not in done:
            out = tmp_path_factory.mktemp("export") / f"{car}_{real}_c"
            result = _hybridgen("export", model_path(car), "--out", out, "--real", real)
            assert result.returncode == 0, result.stderr
            done[car, real] = out
        return done[car, real]

    return get


@pytest.fixture(scope="module")
def host_run(exported):
    """A factory ``host_run(car)``: the host example's stdout, built with plain make."""
    done = {}

    def get(car):
        if car not in done:
            folder = exported(car)
            _built(["make"], folder)
            out = _run(["make", "--no-print-directory", "-s", "run"], folder)
            assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
            done[car] = out.stdout
        return done[car]

    return get


def _same_decisions(ours, theirs, what):
    """Assert two decision lists agree: same modes, times and dwells within DWELL_TOL, costs close."""
    assert len(ours) == len(theirs), f"{what}: {len(ours)} decisions, expected {len(theirs)}"
    for k, (a, b) in enumerate(zip(ours, theirs)):
        assert (a[1], a[2]) == (b[1], b[2]), f"{what}: decision {k} at t = {b[0]}: {a[1:3]} != {b[1:3]}"
        assert abs(a[0] - b[0]) <= 1e-9 and abs(a[3] - b[3]) <= DWELL_TOL, f"{what}: decision {k}: {a} vs {b}"
        assert (math.isnan(a[4]) and math.isnan(b[4])) or math.isclose(a[4], b[4], rel_tol=1e-9, abs_tol=1e-12), \
            f"{what}: decision {k}: cost {a[4]} vs {b[4]}"


def test_export_writes_the_emitted_c_unchanged_and_the_build_files(exported, tmp_path):
    folder = exported("tracked_car")
    # the export sizes its traces for the paper maze (H = 1 s): compile's --horizon does the same
    generated = _hybridgen("compile", model_path("tracked_car"), "--out", tmp_path, "--horizon", "1")
    assert generated.returncode == 0, generated.stderr
    for emitted in sorted((tmp_path / "tracked_car").iterdir()):
        assert (folder / "src" / emitted.name).read_text() == emitted.read_text(), emitted.name
    for rel in ("Makefile", "CMakeLists.txt", "README.md", "cmake/arm-none-eabi.cmake", "board/mps2.c",
                "board/mps2.ld", "board/host.c", "example/main.c", "example/scenario.c"):
        assert (folder / rel).is_file(), rel
    assert "paper_tracked" in (folder / "example" / "scenario.c").read_text()


def test_host_example_decides_as_the_python_supervisor(host_run, kernels):
    from hybridgen.simulate.run import run_scenario
    from hybridgen.simulate.scenario import load_scenario

    for car, scenario in (("tracked_car", "paper_tracked.yaml"), ("wheeled_car", "paper_wheeled.yaml")):
        record = run_scenario(load_scenario(SCENARIOS / scenario), kernels(car))
        python = [(d.time, d.from_mode, d.to_mode, d.dwell, d.cost) for d in record.decisions]
        c = _decisions(host_run(car))
        assert record.reached and host_run(car).splitlines()[-1].startswith("# end: reached")
        _same_decisions([row[:5] for row in c], python, f"{car} host vs Python")


def _memory(folder, car, macro):
    """The figures src/<car>_memory.h states for a target: {"workspace", "controller", "command",
    "stack": bytes, "path": [(function, frame)]}."""
    text = (folder / "src" / f"{car}_memory.h").read_text()
    figures = {k.lower(): int(v) for k, v in re.findall(
        rf"#define {car.upper()}_(WORKSPACE|CONTROLLER|COMMAND|STACK)_BYTES_{macro} (\d+)", text)}
    target = {"HOST": "host", "CORTEX_M7": "Cortex-M7"}[macro]
    block = text[text.index(f" * {target}"):]
    along = block[block.index("B along") + len("B along"):block.index("not counted")]
    figures["path"] = [(f, int(n)) for f, n in re.findall(r"(\w[\w.]*) (\d+)", along)]
    return figures


def _frames(su_text):
    """Each function's frame from a gcc .su file (function name -> bytes)."""
    frames = {}
    for line in su_text.splitlines():
        where, size, _kind = line.split("\t")
        frames[where.rsplit(":", 1)[-1]] = int(size)
    return frames


def _program_memory(stdout):
    found = re.search(r"# memory: workspace (\d+) B, controller (\d+) B, command (\d+) B", stdout)
    return dict(zip(("workspace", "controller", "command"), map(int, found.groups())))


def test_the_memory_header_states_what_the_program_and_stack_usage_measure(exported, host_run):
    """src/<car>_memory.h: its sizes are the sizeof the example prints at run time, and its stack is
    the sum of the -fstack-usage frames (of a fresh `make stack` build) along the path it names,
    which starts at the controller step and stays under the issue's 4 KB."""
    folder = exported("tracked_car")
    stated = _memory(folder, "tracked_car", "HOST")
    assert {k: stated[k] for k in ("workspace", "controller", "command")} == _program_memory(host_run("tracked_car"))
    _built(["make", "-s", "stack"], folder)
    frames = _frames((folder / "build" / "host" / "tracked_car.su").read_text())
    path = stated["path"]
    assert path[0][0] == "tracked_car_controller_step" and len(path) >= 4
    assert all(frames[f] == n for f, n in path), [(f, n, frames.get(f)) for f, n in path]
    assert stated["stack"] == sum(n for _, n in path) < 4096


def test_a_maze_of_many_walls_goes_with_the_wall_grid_the_kernels_build(tmp_path, kernels):
    """From GRID_MIN_WALLS walls on, the kernels' Environment buckets the walls in a grid; the
    exported tables carry the same grid, and the host still decides as Python."""
    import yaml

    from hybridgen.kernels.compiled import GRID_MIN_WALLS
    from hybridgen.simulate.run import run_scenario
    from hybridgen.simulate.scenario import load_scenario

    maze = yaml.safe_load((ROOT / "examples" / "mazes" / "paper.yaml").read_text())
    thirds = [[x1 + (x2 - x1) * k / 3, y1 + (y2 - y1) * k / 3, x1 + (x2 - x1) * (k + 1) / 3,
               y1 + (y2 - y1) * (k + 1) / 3] for x1, y1, x2, y2 in maze["walls"] for k in range(3)]
    assert len(thirds) >= GRID_MIN_WALLS
    (tmp_path / "thirds.yaml").write_text(yaml.safe_dump({"bounds": maze["bounds"], "walls": thirds}))
    scenario = yaml.safe_load((SCENARIOS / "paper_tracked.yaml").read_text())
    scenario.update(model=str(model_path("tracked_car")), maze="thirds.yaml")
    (tmp_path / "thirds_tracked.yaml").write_text(yaml.safe_dump(scenario))
    out = tmp_path / "thirds_c"
    result = _hybridgen("export", model_path("tracked_car"), "--scenario", tmp_path / "thirds_tracked.yaml",
                        "--out", out)
    assert result.returncode == 0, result.stderr
    grid_line = next(line for line in (out / "example" / "scenario.c").read_text().splitlines()
                     if "/* grid_nx, grid_ny */" in line)
    assert int(grid_line.split(",")[0]) > 0, grid_line
    _built(["make"], out)
    c = _decisions(_run([out / "build" / "host" / "example"], out).stdout)
    record = run_scenario(load_scenario(tmp_path / "thirds_tracked.yaml"), kernels("tracked_car"))
    python = [(d.time, d.from_mode, d.to_mode, d.dwell, d.cost) for d in record.decisions]
    _same_decisions([row[:5] for row in c], python, "93 walls, host vs Python")


@pytest.mark.parametrize("gap, relaxed", [(0.03, True), (0.02, False)])
def test_a_boxed_in_car_plans_with_the_margin_it_has_or_stops_in_the_safe_mode(gap, relaxed, tmp_path, kernels):
    """The tracked car boxed in, `gap` m from every wall, inside its 0.05 m margin: with 0.03 m
    left (0.9 * 0.03 >= half the margin) the Controller plans with 0.027 m and stays stopped; with
    0.02 m every trace is blocked and the plant stops in the safe mode. The example does the same."""
    import yaml

    from hybridgen.simulate.run import run_scenario
    from hybridgen.simulate.scenario import load_scenario

    x0, x1, y0, y1 = 1.8 - gap, 2.5 + gap, 1.8 - gap, 2.2 + gap  # the body at (2, 2, 0) is 0.7 x 0.4
    walls = [[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]]
    (tmp_path / "box.yaml").write_text(yaml.safe_dump({"walls": walls}))
    (tmp_path / "boxed.yaml").write_text(yaml.safe_dump({
        "model": str(model_path("tracked_car")), "maze": "box.yaml", "safety": 0.05, "limits": {"time": 1.0},
        "start": {"x": 2.0, "y": 2.0, "theta": 0.0, "mode": "stop"}, "goal": {"x": 7.0, "y": 2.0}}))
    out = tmp_path / "boxed_c"
    result = _hybridgen("export", model_path("tracked_car"), "--scenario", tmp_path / "boxed.yaml", "--out", out)
    assert result.returncode == 0, result.stderr
    _built(["make"], out)
    run = _run([out / "build" / "host" / "example"], out)
    assert run.returncode == 1, run.stdout  # not reached: out of time, or blocked
    record = run_scenario(load_scenario(tmp_path / "boxed.yaml"), kernels("tracked_car"))
    assert (record.relaxed > 0) == relaxed and (record.blocked_stops > 0) != relaxed
    python = [(d.time, d.from_mode, d.to_mode, d.dwell, d.cost) for d in record.decisions]
    _same_decisions([row[:5] for row in _decisions(run.stdout)], python, f"boxed in, gap {gap} m")
    end = run.stdout.splitlines()[-1]
    assert end.startswith("# end: time limit" if relaxed else "# end: blocked") and f"relaxed {record.relaxed}," in end


def test_cmake_builds_the_same_example_on_the_host(exported, host_run):
    if shutil.which("cmake") is None:
        pytest.skip("cmake not installed: `make mcu-tools` installs it with apt")
    folder = exported("tracked_car")
    build = folder / "build" / "cmake-host"
    _built(["cmake", "-S", folder, "-B", build], folder)
    _built(["cmake", "--build", build], folder)
    assert (build / "libtracked_car.a").is_file()
    out = _run([build / "example"], folder)
    assert out.returncode == 0, out.stderr
    assert out.stdout == host_run("tracked_car")


@pytest.mark.parametrize("car", ["tracked_car", "wheeled_car"])
@pytest.mark.parametrize("board", BOARDS)
def test_the_board_decides_as_the_host_under_qemu(exported, host_run, car, board):
    _cross_tools()
    """The whole paper maze: the slowest, the wheeled car on the M4F (doubles in software, about
    2 * 10^8 instructions a decision), takes about 6 s in QEMU."""
    folder = exported(car)
    _built(["make", f"BOARD={board}"], folder)  # -Werror, the board's CPU flags
    out = _run(QEMU + ["-M", board, "-kernel", folder / "build" / board / "example.elf"], folder)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert out.stdout.splitlines()[-3].startswith("# end: reached")
    ours, host = _decisions(out.stdout), _decisions(host_run(car))
    _same_decisions([row[:5] for row in ours], [row[:5] for row in host], f"{car} on {board} vs host")
    # double precision everywhere: the same lines to the last of their 17 digits (newlib's libm
    # against glibc's has not moved a bit on the paper maze)
    assert _columns(out.stdout) == _columns(host_run(car))
    for row in ours:  # every decision measured: instructions, and a stack well inside the 128 KB
        assert row[5] > 10_000 and 0 < row[6] < 128 * 1024, row
    assert "# stack: decision" in out.stdout
    if board == "mps2-an500":  # the memory header's sizes are the board's own sizeof
        stated = _memory(folder, car, "CORTEX_M7")
        assert {k: stated[k] for k in ("workspace", "controller", "command")} == _program_memory(out.stdout)


@pytest.mark.parametrize("car", ["tracked_car", "wheeled_car"])
def test_float_on_the_m4f_decides_as_double_on_the_host(exported, host_run, car):
    """--real float on the Cortex-M4F's single-precision FPU: the same switches at every decision
    of the paper maze as the double build on the host, times and dwells within FLOAT_TOL."""
    _cross_tools()
    folder = exported(car, "float")
    assert f"typedef float {car}_real;" in (folder / "src" / f"{car}.h").read_text()
    _built(["make", "BOARD=mps2-an386"], folder)
    out = _run(QEMU + ["-M", "mps2-an386", "-kernel", folder / "build" / "mps2-an386" / "example.elf"], folder)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert out.stdout.splitlines()[-3].startswith("# end: reached")
    ours, host = _decisions(out.stdout), _decisions(host_run(car))
    assert len(ours) == len(host)
    for k, (a, b) in enumerate(zip(ours, host)):
        assert (a[1], a[2]) == (b[1], b[2]), f"decision {k} at t = {b[0]}: {a[1:3]} != {b[1:3]}"
        assert abs(a[0] - b[0]) <= FLOAT_TOL and abs(a[3] - b[3]) <= FLOAT_TOL, f"decision {k}: {a} vs {b}"
        assert math.isclose(a[4], b[4], rel_tol=FLOAT_TOL, abs_tol=FLOAT_TOL), f"decision {k}: {a} vs {b}"


def test_the_instruction_clock_counts_instructions_under_qemu(exported, tmp_path):
    """board_instructions over a loop of exactly 20,000,000 instructions reads 20,000,000 (to a tick)."""
    _cross_tools()
    board = exported("tracked_car") / "board"
    (tmp_path / "loop.c").write_text(
        '#include <stdio.h>\n#include "board.h"\n'
        "/* Print the instructions board_instructions counts over a 2-instruction loop run 10^7 times. */\n"
        "int main(void)\n{\n    uint64_t before, after;\n    unsigned n = 10000000u;\n    board_init();\n"
        "    before = board_instructions();\n"
        '    __asm__ volatile("1: subs %0, %0, #1\\n\\tbne 1b" : "+r"(n));\n'
        "    after = board_instructions();\n"
        '    printf("%llu\\n", (unsigned long long)(after - before));\n    return 0;\n}\n')
    for board_name, cpu in (("mps2-an386", ["-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16"]),
                            ("mps2-an500", ["-mcpu=cortex-m7", "-mfpu=fpv5-d16"])):
        elf = tmp_path / f"{board_name}.elf"
        _built(["arm-none-eabi-gcc", *cpu, "-mthumb", "-mfloat-abi=hard", "-O2", "-std=c99", "-Wall", "-Wextra",
                "-Wpedantic", "-Werror", f"-I{board}", "--specs=rdimon.specs", "-nostartfiles",
                f"-T{board / 'mps2.ld'}", tmp_path / "loop.c", board / "mps2.c", "-o", elf], tmp_path)
        out = _run(QEMU + ["-M", board_name, "-kernel", elf], tmp_path)
        assert out.returncode == 0, out.stderr
        assert abs(int(out.stdout.strip()) - 20_000_000) <= 80, (board_name, out.stdout)


def test_cmake_cross_builds_with_the_toolchain_file(exported):
    _cross_tools()
    if shutil.which("cmake") is None:
        pytest.skip("cmake not installed: `make mcu-tools` installs it with apt")
    folder = exported("tracked_car")
    build = folder / "build" / "cmake-an500"
    _built(["cmake", "-S", folder, "-B", build, f"-DCMAKE_TOOLCHAIN_FILE={folder / 'cmake' / 'arm-none-eabi.cmake'}",
            "-DHG_BOARD=mps2-an500", "-DHG_DECISIONS=2"], folder)
    _built(["cmake", "--build", build], folder)
    out = _run(QEMU + ["-M", "mps2-an500", "-kernel", build / "example.elf"], folder)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert len(_decisions(out.stdout)) == 2 and "mps2-an500" in out.stdout.splitlines()[0]


def test_export_again_replaces_the_folder_whole(exported, tmp_path):
    out = tmp_path / "again"
    assert _hybridgen("export", model_path("tracked_car"), "--out", out).returncode == 0
    (out / "build").mkdir()
    (out / "build" / "stale.o").write_text("")
    result = _hybridgen("export", model_path("tracked_car"), "--out", out)
    assert result.returncode == 0, result.stderr
    assert not (out / "build").exists() and (out / "example" / "main.c").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again"]  # no temporary folder left


@pytest.mark.parametrize("case", ["missing_model", "bad_model", "sensing", "other_model", "foreign_out"])
def test_bad_input_gives_one_line_exit_2_and_writes_nothing(case, tmp_path):
    out = tmp_path / "out"
    args = {"missing_model": [tmp_path / "nope.yaml"],
            "bad_model": [ROOT / "tests" / "bad_inputs" / "unknown_mode.yaml"],
            "sensing": [model_path("wheeled_car"), "--scenario", SCENARIOS / "explore_blind_alley_wheeled.yaml"],
            "other_model": [model_path("tracked_car"), "--scenario", SCENARIOS / "paper_wheeled.yaml"],
            "foreign_out": [model_path("tracked_car")]}[case]
    says = {"missing_model": "nope.yaml", "bad_model": "unknown_mode.yaml:5", "sensing": "sensing",
            "other_model": "wheeled_car.yaml", "foreign_out": "not a folder written by hybridgen export"}[case]
    if case == "foreign_out":
        out.mkdir()
        (out / "firmware.c").write_text("int x;\n")
    result = _hybridgen("export", *args, "--out", out)
    assert result.returncode == 2, result.stdout + result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and says in result.stderr, result.stderr
    expected = ["out"] if case == "foreign_out" else []
    assert sorted(p.name for p in tmp_path.iterdir()) == expected
    if case == "foreign_out":
        assert [p.name for p in out.iterdir()] == ["firmware.c"]
