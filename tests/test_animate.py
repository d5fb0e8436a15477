"""``hybridgen animate``: a GIF of a saved run, made from the run folder alone, from anywhere."""

import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from hybridgen.cli import main

from conftest import ROOT

SCENARIOS = ROOT / "examples" / "scenarios"
# tab: colours as matplotlib draws them (the car's orange at alpha 0.6 on white)
PURPLE, ORANGE = (148, 103, 189), (255, 178, 110)


def _hybridgen(*args, cwd):
    return subprocess.run([sys.executable, "-m", "hybridgen.cli", *map(str, args)], capture_output=True,
                          text=True, cwd=cwd, timeout=300)


def _frames(gif):
    """The frames of a GIF as RGB arrays, cropped to the map (the legend sits on the right)."""
    im = Image.open(gif)
    out = []
    for k in range(im.n_frames):
        im.seek(k)
        rgb = np.asarray(im.convert("RGB")).astype(int)
        out.append(rgb[:, : int(0.7 * rgb.shape[1])])
    return out, im.info["duration"]


def _near(frame, colour, tol=30):
    return np.all(np.abs(frame - np.array(colour)) <= tol, axis=-1)


@pytest.fixture
def exploring_run(example_run):
    return example_run("explore_u_trap_tracked")


def test_animate_a_copied_run_from_another_folder(exploring_run, tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(exploring_run, copy)
    (tmp_path / "cwd").mkdir()
    out = _hybridgen("animate", copy, cwd=tmp_path / "cwd")
    assert out.returncode == 0, out.stderr
    gif = copy / "run.gif"
    assert str(gif) in out.stdout and "at 10 per second" in out.stdout
    assert sorted(p.name for p in copy.iterdir() if p.name.startswith(".")) == []  # no temporary file left
    assert 20_000 < gif.stat().st_size < 600_000
    frames, duration_ms = _frames(gif)
    simulated = float(open(copy / "trajectory.csv").read().splitlines()[-1].split(",")[0])
    assert duration_ms == 100  # 10 frames per second
    assert len(frames) == int(np.floor(simulated / 0.2 + 1e-9)) + 1 + (simulated % 0.2 > 1e-9)


def test_frames_show_walls_coming_into_view_the_car_moving_and_its_trace(exploring_run):
    """Walls turn black as the car sees them; the car (orange) drives right, to the goal; the chosen
    trace (purple) is drawn ahead of it."""
    assert main(["animate", str(exploring_run)]) == 0
    frames, _ = _frames(exploring_run / "run.gif")
    black = [int((f.max(axis=-1) < 60).sum()) for f in frames]
    assert black[-1] > 1.3 * black[0], "walls seen during the run are not drawn"
    assert all(b >= a - 50 for a, b in zip(black, black[1:])), "a wall seen went back to unseen"
    centre_x = [np.nonzero(_near(f, ORANGE))[1].mean() for f in frames]
    assert centre_x[-1] - centre_x[0] > 0.4 * frames[0].shape[1]
    traced = [int(_near(f, PURPLE).sum()) for f in frames]
    assert sum(t > 10 for t in traced) >= 0.8 * len(frames)


def test_a_run_without_a_body_is_refused_in_one_line(tmp_path, capsys, hybridgen_cache):
    out = tmp_path / "wheel"
    assert main(["run", str(SCENARIOS / "steering_wheel.yaml"), "--out", str(out), "--quiet"]) == 0
    capsys.readouterr()
    assert main(["animate", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(out) in err[0] and "no body" in err[0]
    assert not (out / "run.gif").exists() and not list(out.glob(".*"))


def test_a_bad_step_is_refused(exploring_run, capsys):
    assert main(["animate", str(exploring_run), "--step", "-1"]) == 2
    assert "--step" in capsys.readouterr().err
