"""``bench/mcu.py`` (``make bench-mcu``): its static stack bound, and a one-decision smoke run with its profile.

The smoke run skips, saying why, where the Arm cross toolchain or QEMU is missing (``make
mcu-tools`` installs them). Speed is never asserted.
"""

import shutil

import pytest

from bench.mcu import markdown, parse_callgraph, run, worst_stack

# A call graph as gcc -fcallgraph-info=su writes it: search (32 B) -> expand (100 B, calling itself)
# -> margin (10 B) -> hypot (compiled elsewhere); search -> check (200 B), which calls nothing.
CALLGRAPH = r'''graph: { title: "m.c"
node: { title: "m_search" label: "m_search\nm.c:1:5\n32 bytes (static)" }
node: { title: "m.c:expand" label: "expand\nm.c:9:13\n100 bytes (static)" }
node: { title: "m.c:margin" label: "margin\nm.c:20:15\n10 bytes (dynamic,bounded)" }
node: { title: "m.c:check" label: "check\nm.c:30:12\n200 bytes (static)" }
node: { title: "hypot" label: "hypot\n/usr/include/math.h:337:15" shape : ellipse }
edge: { sourcename: "m_search" targetname: "m.c:expand" label: "m.c:3:5" }
edge: { sourcename: "m_search" targetname: "m.c:check" label: "m.c:4:5" }
edge: { sourcename: "m.c:expand" targetname: "m.c:expand" label: "m.c:12:9" }
edge: { sourcename: "m.c:expand" targetname: "m.c:margin" label: "m.c:11:9" }
edge: { sourcename: "m.c:expand" targetname: "m.c:inlined_away" label: "m.c:13:9" }
edge: { sourcename: "m.c:margin" targetname: "hypot" label: "m.c:22:9" }
}
'''


def test_recursion_counts_its_frame_once_per_level_and_external_frames_count_zero():
    frames, calls = parse_callgraph([CALLGRAPH])
    assert frames["m.c:expand"] == ("expand", 100, "static") and frames["hypot"][1] is None
    # 3 levels of expand (300) and margin under the deepest beat check's 200: 32 + 300 + 10
    assert worst_stack(frames, calls, "m_search", 3) == (342, ["hypot"])
    assert worst_stack(frames, calls, "m_search", 1) == (232, ["hypot"])  # one level: check is deeper


def test_one_decision_on_the_cortex_m7_gives_the_report(tmp_path):
    missing = [tool for tool in ("arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed: `make mcu-tools` installs them with apt")
    results = run(tmp_path, decisions=1, cars=("tracked_car",), boards=("mps2-an500",), progress=lambda m: None)
    board = results["cars"]["tracked_car"]["boards"]["mps2-an500"]
    assert len(board["decisions"]) == 1 and board["agreement"]["same_modes"]
    assert board["instructions"]["worst"] > 10_000 and board["size"]["library"]["text"] > 1000
    stack = board["stack"]
    # no recursion: the search keeps its path in the workspace, so the static worst case is one figure
    assert stack["recursive_frame"] is None and stack["static"]["max_segments"] == stack["static"]["scenario"] > 0
    # measured within the static figure, but for libm's and libgcc's frames, which count 0 in it
    assert stack["decision"] <= stack["static"]["max_segments"] + 512
    assert 0 < stack["decision"] <= stack["high_water"] < stack["size"]
    prof = board["profile"]
    assert prof["samples"] > 10 and abs(sum(v for _, v in prof["groups"]) - 1.0) < 1e-9
    assert dict(prof["groups"])["model"] > 0.1  # the search's own C is where much of the time goes
    text = markdown(results)
    assert text.startswith("## On a microcontroller") and "Cortex-M7 (mps2-an500)" in text
