"""hybridgen/compiler/footprint.py: the deepest stack through a gcc call graph, and the sizes a
compiler gives the controller's structs (checked against the example's own sizeof in
tests/test_export.py)."""

import pytest

from hybridgen.compiler.footprint import deepest_path, parse_callgraph

# A call graph as gcc -fcallgraph-info=su writes it: step (32 B) -> decide (100 B) -> margin (10 B)
# -> hypot (compiled elsewhere); step -> check (200 B); decide -> inlined_away (a static function
# with no frame: inlined, counts 0).
CALLGRAPH = r'''graph: { title: "m.c"
node: { title: "m_step" label: "m_step\nm.c:1:5\n32 bytes (static)" }
node: { title: "m.c:decide" label: "decide\nm.c:9:13\n100 bytes (static)" }
node: { title: "m.c:margin" label: "margin\nm.c:20:15\n10 bytes (dynamic,bounded)" }
node: { title: "m.c:check" label: "check\nm.c:30:12\n200 bytes (static)" }
node: { title: "m.c:inlined_away" label: "inlined_away\nm.c:40:12" }
node: { title: "hypot" label: "hypot\n/usr/include/math.h:337:15" shape : ellipse }
edge: { sourcename: "m_step" targetname: "m.c:decide" label: "m.c:3:5" }
edge: { sourcename: "m_step" targetname: "m.c:check" label: "m.c:4:5" }
edge: { sourcename: "m.c:decide" targetname: "m.c:margin" label: "m.c:11:9" }
edge: { sourcename: "m.c:decide" targetname: "m.c:inlined_away" label: "m.c:13:9" }
edge: { sourcename: "m.c:margin" targetname: "hypot" label: "m.c:22:9" }
}
'''


def test_the_deepest_path_sums_frames_and_external_functions_count_zero():
    frames, calls = parse_callgraph([CALLGRAPH])
    assert frames["m.c:decide"] == ("decide", 100, "static") and frames["hypot"][1] is None
    # check (200) beats decide + margin (110): 32 + 200
    assert deepest_path(frames, calls, "m_step") == (232, [("m_step", 32), ("check", 200)], ["hypot"])
    # the path ends at the last frame that counts; what it calls from elsewhere is listed
    assert deepest_path(frames, calls, "m.c:decide") == (110, [("decide", 100), ("margin", 10)], ["hypot"])


def test_a_recursion_has_no_static_bound():
    frames, calls = parse_callgraph([CALLGRAPH + 'edge: { sourcename: "m.c:margin" targetname: "m.c:decide" }'])
    with pytest.raises(ValueError, match="recursion through decide"):
        deepest_path(frames, calls, "m_step")
