"""Smoke test of ``python bench/tight.py``: a tiny run writes the "Tight passages" section, with the
collision flag from the trajectory and the OMPL reference of every case. Speed is never asserted."""

import json

import pytest

from bench.tight import main


def test_a_tiny_tight_benchmark_writes_its_section(tmp_path):
    pytest.importorskip("ompl")
    assert main(["--families", "wall_end", "--seeds", "1", "--micromouse", "0", "--time-limit", "8",
                 "--budget", "0.3", "--gaps", "0.2", "--costs", "xy,heading_5ms", "--out", str(tmp_path)]) == 0
    text = (tmp_path / "tight.md").read_text()
    assert text.startswith("## Tight passages")
    assert ("| family | car | variant | runs | success | collisions | median time / reference | p99 (ms) | "
            "max (ms) |") in text
    res = json.loads((tmp_path / "tight.json").read_text())
    runs = {(r["case"], r["car"], r["cost"]) for r in res["runs"]}
    assert runs == {("wall_end_0", car, cost) for car in ("tracked_car", "wheeled_car")
                    for cost in ("xy", "heading_5ms")}
    # the goal is a lane (0.8-1 m) away, tolerance 0.3 m, a wall between: round its end is longer
    assert all(r["found"] and r["time_s"] > 0.5 for r in res["references"])
    assert "| variant | runs | reached | worst family and car |" in text  # the targets, per variant
    assert "| heading_5ms | 2 |" in text and "| xy | 2 |" in text
    gaps = res["gaps"]  # the machine's own scheduling gaps, counted before the runs
    assert gaps["seconds"] == 0.2 and gaps["over_0.5ms"] >= gaps["over_1ms"] >= gaps["over_2ms"] >= 0
    assert f"lost the CPU for more than 0.5 ms {gaps['over_0.5ms']} times" in text
    for r in res["runs"]:
        # only with the deadline does a cost-to-go update follow the command; each is timed
        assert (r["field_updates"] == 0) == (r["field_update_max_ms"] is None)
        assert r["cost"] == "heading_5ms" or r["field_updates"] == 0
        assert r["cusps"] >= 0 and (r["cusps"] > 0) <= (r["reverse_s"] > 0)  # no cusp without a reverse
        assert isinstance(r["collision"], bool) and r["clearance"] >= 0 and r["decisions"] >= 1


def test_an_unknown_family_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["--families", "spiral"])
    assert exc.value.code == 2 and "--families: unknown spiral" in capsys.readouterr().err
