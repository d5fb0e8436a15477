"""Property-based tests: mutated valid files and random expressions never escape as a crash.

Hypothesis mutates the example model, scenario and maze files (deletes keys, changes types,
replaces values with random strings, numbers and lists, inserts expression text built from
tokens, damages the YAML text itself) and the loaders must either accept the result or raise a
:class:`~hybridgen.errors.HybridgenError` whose message is one line; the expression parser on
random text raises nothing but :class:`~hybridgen.inputs.expr.ExprSyntaxError` (issue 5, item 2).
"""

import copy

import pytest
import sympy as sp
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hybridgen.errors import HybridgenError
from hybridgen.inputs.expr import ExprSyntaxError, parse_expr, parse_inequality
from hybridgen.model.system import load_model
from hybridgen.simulate.scenario import load_scenario
from hybridgen.world.maze import load_maze

from conftest import ROOT

EXAMPLES = ROOT / "examples"
MODELS = sorted((EXAMPLES / "models").glob("*.yaml"))
SCENARIOS = sorted((EXAMPLES / "scenarios").glob("*.yaml"))
MAZES = sorted((EXAMPLES / "mazes").glob("*.yaml"))
pytestmark = pytest.mark.filterwarnings("error")  # a warning on stderr would break the one-line rule
FUZZ = settings(max_examples=200, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])

TOKENS = ["x", "y", "theta", "u", "v", "phi", "h1", "goal_x", "pi", "t", "e", "z", "_", "__class__",
          "0", "1", "2", "0.5", "64", "65", "1e308", "1e-320", "9", "-1",
          "+", "-", "*", "/", "**", "%", "//", "@", "<", "<=", ">", ">=", "==", "and", "not", "if", "else",
          "(", ")", "[", "]", "{", "}", ",", ".", ":", "=", ":=", "'", '"', "f'", "lambda",
          "sin", "cos", "atan2", "sqrt", "log", "exp", "abs", "min", "max", "acos", "asin", "tanh",
          "eval", "__import__", "open", "os", "erf", " ", "\n", "\t", "#"]
expression_text = st.lists(st.sampled_from(TOKENS), max_size=30).map("".join)
weird_text = st.text(max_size=40) | expression_text
scalars = (st.none() | st.booleans() | st.integers(-10**30, 10**30) | st.floats(allow_nan=True)
           | weird_text)
values = st.recursive(scalars, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(weird_text, inner, max_size=4), max_leaves=8)


def _paths(data, prefix=()):
    """Every key path into a document (the document itself is ())."""
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _paths(v, prefix + (i,))


def _get(data, path):
    for k in path:
        data = data[k]
    return data


@st.composite
def mutated(draw, document):
    """``document`` with one to three random edits."""
    data = copy.deepcopy(document)
    for _ in range(draw(st.integers(1, 3))):
        paths = list(_paths(data))
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["delete", "replace", "expression", "wrap", "stringify", "add_key"]))
        if not path:
            if action == "replace":
                data = draw(values)
            continue
        parent, key = _get(data, path[:-1]), path[-1]
        if action == "delete":
            del parent[key]
        elif action == "replace":
            parent[key] = draw(values)
        elif action == "expression":
            parent[key] = draw(expression_text)
        elif action == "wrap":
            parent[key] = [parent[key]]
        elif action == "stringify":
            parent[key] = str(parent[key])
        elif isinstance(parent[key], dict):
            parent[key][draw(weird_text)] = draw(values)
    return data


def _dump(data):
    return yaml.safe_dump(data, allow_unicode=True, sort_keys=False)


@st.composite
def damaged_text(draw, text):
    """The YAML text with a few characters inserted, deleted or lines repeated."""
    for _ in range(draw(st.integers(1, 3))):
        at = draw(st.integers(0, len(text)))
        action = draw(st.sampled_from(["insert", "delete", "repeat_line"]))
        if action == "insert":
            piece = draw(st.text(max_size=6) | st.sampled_from(TOKENS + ["&a", "*a", "!!", "<<: "]))
            text = text[:at] + piece + text[at:]
        elif action == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 20)):]
        else:
            lines = text.splitlines(keepends=True) or [""]
            i = draw(st.integers(0, len(lines) - 1))
            text = "".join(lines[:i + 1] + lines[i:])
    return text


def _assert_clean(load, path):
    try:
        load(path)
    except HybridgenError as exc:
        assert "\n" not in str(exc), str(exc)
    # anything else propagates and fails the test


@pytest.fixture(scope="module")
def scratch(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


def _absolute_refs(path):
    """A scenario document whose model and maze paths are absolute (it is written elsewhere)."""
    data = yaml.safe_load(path.read_text())
    for key in ("model", "maze"):
        if isinstance(data.get(key), str):
            data[key] = str((path.parent / data[key]).resolve())
        elif isinstance(data.get(key), dict) and "file" in data[key]:  # {file: ..., cell_size: ...}
            data[key]["file"] = str((path.parent / data[key]["file"]).resolve())
    return data


MODEL_DOCS = {p.name: yaml.safe_load(p.read_text()) for p in MODELS}
SCENARIO_DOCS = {p.name: _absolute_refs(p) for p in SCENARIOS}
MAZE_DOCS = {p.name: yaml.safe_load(p.read_text()) for p in MAZES}


@FUZZ
@given(data=st.data())
def test_mutated_models_load_or_fail_cleanly(scratch, data):
    name = data.draw(st.sampled_from(sorted(MODEL_DOCS)))
    target = scratch / "model.yaml"
    target.write_text(_dump(data.draw(mutated(MODEL_DOCS[name]))))
    _assert_clean(load_model, target)


@FUZZ
@given(data=st.data())
def test_mutated_scenarios_and_mazes_load_or_fail_cleanly(scratch, data):
    if data.draw(st.booleans()):
        name = data.draw(st.sampled_from(sorted(SCENARIO_DOCS)))
        target = scratch / "scenario.yaml"
        target.write_text(_dump(data.draw(mutated(SCENARIO_DOCS[name]))))
        _assert_clean(load_scenario, target)
    else:
        name = data.draw(st.sampled_from(sorted(MAZE_DOCS)))
        target = scratch / "maze.yaml"
        target.write_text(_dump(data.draw(mutated(MAZE_DOCS[name]))))
        _assert_clean(load_maze, target)
        # and through a scenario that names the mutated maze
        scenario = dict(SCENARIO_DOCS["paper_tracked.yaml"], maze=str(target))
        (scratch / "maze_scenario.yaml").write_text(_dump(scenario))
        _assert_clean(load_scenario, scratch / "maze_scenario.yaml")


@FUZZ
@given(data=st.data())
def test_damaged_yaml_text_loads_or_fails_cleanly(scratch, data):
    source = data.draw(st.sampled_from(MODELS + MAZES))
    target = scratch / "damaged.yaml"
    target.write_text(data.draw(damaged_text(source.read_text())), encoding="utf-8", errors="surrogatepass")
    _assert_clean(load_model if source in MODELS else load_maze, target)


NAMES = {n: sp.Symbol(n, real=True) for n in ("x", "y", "theta", "u", "v", "phi", "h1", "goal_x")}


@settings(max_examples=500, deadline=None, database=None)
@given(text=expression_text | st.text(max_size=60))
def test_the_expression_parser_raises_only_its_own_error(text):
    for parse in (parse_expr, parse_inequality):
        try:
            result = parse(text, NAMES)
        except ExprSyntaxError:
            continue
        assert isinstance(result, sp.Basic)
        assert not result.has(sp.zoo, sp.oo, -sp.oo, sp.nan, sp.I)
