"""Smoke test of ``python bench/physics.py``: a tiny sweep (the racecar's dead end, three variants)
writes the "Real robots in a physics engine" section. Speed is never asserted."""

import json

import pytest

from conftest import ROOT

pytest.importorskip("pybullet")

from bench.physics import main  # noqa: E402


def test_a_tiny_physics_sweep_writes_its_section(tmp_path, hybridgen_cache):
    sweep = tmp_path / "sweep.yaml"
    sweep.write_text(f"scenarios: [{ROOT / 'examples/scenarios/physics/dead_end_racecar.yaml'}]\n"
                     "save_runs: true\nvariants:\n  plain: {plant.track: true}\n"
                     "  feed_forward: {plant.track: false}\n  model: {plant: null}\n")
    md, figure = tmp_path / "physics.md", tmp_path / "sweep.png"
    assert main(["--sweep", str(sweep), "--out", str(tmp_path / "out"), "--workers", "1", "--md", str(md),
                 "--figure", str(figure)]) == 0
    text = md.read_text()
    assert text.startswith("## Real robots in a physics engine") and figure.stat().st_size > 0
    # the racecar's dead end is in both of its sets; every variant reaches the goal (2 s)
    for name in ("racecar, by length", "racecar, micromouse by turning radius"):
        assert f"| {name} | 1 | 1 (0) / 1 (0) / 1 |" in text
    assert "| `dead_end_racecar` | 2.1 s / 0 | 2.1 s / 0 | 2.0 s |" in text
    data = json.loads(md.with_suffix(".json").read_text())
    plain = data["sets"]["racecar, by length"]["plain"]
    assert plain["dwells"] >= 1 and plain["body_m_p99"] >= plain["position_m_median"] >= 0
    assert {r["variant"] for r in data["rows"]} == {"plain", "feed_forward", "model"}
    # rendering again from the sweep's folder gives the same section
    assert main(["--sweep", str(sweep), "--out", str(tmp_path / "out"), "--md", str(md), "--figure", str(figure),
                 "--render"]) == 0
    assert md.read_text() == text
