"""hybridgen as a user installs it: an sdist, a wheel built from it, a fresh venv outside the repository.

One module-scoped install (about a minute, most of it pip resolving the dependencies from its cache);
every command then runs from a working folder in /tmp that holds only copies of the example files,
so nothing can be read from the source tree by accident.
"""

import json
import os
import shutil
import subprocess
import sys
import tarfile
import venv
import zipfile
from pathlib import Path

import pytest

import hybridgen

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"


def _clean_env(**extra):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV") and not k.startswith("HYBRIDGEN")}
    return {**env, **extra}


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """A fresh venv with hybridgen installed from a wheel built from the sdist; gives (bin, dist, work)."""
    top = tmp_path_factory.mktemp("package")
    dist = top / "dist"
    # python -m build makes the sdist, then the wheel from the unpacked sdist: both are exercised.
    subprocess.run([sys.executable, "-m", "build", "--outdir", str(dist), str(ROOT)], check=True,
                   capture_output=True, env=_clean_env(), cwd=top)
    wheels = list(dist.glob("hybridgen-*.whl"))
    assert len(wheels) == 1, sorted(p.name for p in dist.iterdir())
    env_dir = top / "venv"
    venv.create(env_dir, with_pip=True)
    bin_dir = env_dir / "bin"
    # Python >= 3.12 venvs bring no setuptools, which cffi needs to compile: it must come as a
    # declared dependency, so take it away before installing the wheel.
    subprocess.run([bin_dir / "python", "-m", "pip", "uninstall", "-q", "-y", "setuptools"],
                   capture_output=True, env=_clean_env())
    subprocess.run([bin_dir / "python", "-m", "pip", "install", "-q", str(wheels[0])], check=True,
                   capture_output=True, env=_clean_env())
    work = top / "work"
    for sub, names in (("models", ["tracked_car.yaml", "wheeled_car.yaml"]),
                       ("scenarios", ["paper_tracked.yaml"]), ("mazes", ["paper.yaml"])):
        (work / sub).mkdir(parents=True)
        for name in names:
            shutil.copy(EXAMPLES / sub / name, work / sub / name)
    return bin_dir, dist, work


def _hybridgen(installed, *args):
    bin_dir, _, work = installed
    return subprocess.run([bin_dir / "hybridgen", *map(str, args)], capture_output=True, text=True, cwd=work,
                          env=_clean_env(HYBRIDGEN_CACHE=str(work / "cache")), timeout=600)


def test_the_wheel_and_the_sdist_carry_the_templates_and_the_license(installed):
    _, dist, _ = installed
    wheel = zipfile.ZipFile(next(dist.glob("*.whl"))).namelist()
    for path in sorted(p for p in (ROOT / "templates").rglob("*") if p.is_file()):  # export/ too
        assert f"hybridgen/templates/{path.relative_to(ROOT / 'templates').as_posix()}" in wheel
    assert "hybridgen/__main__.py" in wheel
    assert any(n.endswith("licenses/LICENSE") for n in wheel)
    with tarfile.open(next(dist.glob("*.tar.gz"))) as sdist:
        names = sdist.getnames()
    assert any(n.endswith("/templates/model.c.jinja") for n in names)
    assert any(n.endswith("/LICENSE") for n in names)


def test_installed_package_runs_outside_the_repository(installed):
    bin_dir, _, work = installed
    where = subprocess.run([bin_dir / "python", "-c", "import hybridgen; print(hybridgen.__file__)"],
                           capture_output=True, text=True, cwd=work, env=_clean_env(), check=True)
    assert str(ROOT) not in where.stdout and "site-packages" in where.stdout

    version = subprocess.run([bin_dir / "python", "-m", "hybridgen", "--version"], capture_output=True,
                             text=True, cwd=work, env=_clean_env())
    assert version.returncode == 0 and version.stdout.strip() == f"hybridgen {hybridgen.__version__}"

    compiled = _hybridgen(installed, "compile", "models/tracked_car.yaml")
    assert compiled.returncode == 0, compiled.stderr
    assert (work / "generated" / "tracked_car" / "tracked_car.c").is_file()

    checked = _hybridgen(installed, "check", "models/wheeled_car.yaml")
    assert checked.returncode in (0, 1), checked.stderr  # 1: properness findings, not a crash
    assert "steer_left_fwd" in checked.stdout and "Traceback" not in checked.stderr

    shown = _hybridgen(installed, "show", "models/tracked_car.yaml", "--mode", "forward_left")
    assert shown.returncode == 0, shown.stderr
    assert "flow_forward_left" in shown.stdout

    ran = _hybridgen(installed, "run", "scenarios/paper_tracked.yaml", "--out", "runs/paper", "--quiet")
    assert ran.returncode == 0, ran.stderr
    summary = json.loads((work / "runs" / "paper" / "summary.json").read_text())
    assert summary["reached"] and not summary["collision"]
    assert (work / "runs" / "paper" / "maze.png").is_file()

    # the export's fixed files and templates come from the wheel; its example builds and reaches the goal
    exported = _hybridgen(installed, "export", "models/tracked_car.yaml", "--out", "tracked_car_c")
    assert exported.returncode == 0, exported.stderr
    built = subprocess.run(["make", "-s", "run"], capture_output=True, text=True, cwd=work / "tracked_car_c",
                           timeout=600)
    assert built.returncode == 0, built.stdout[-2000:] + built.stderr[-2000:]
    assert built.stdout.splitlines()[-1].startswith("# end: reached")

