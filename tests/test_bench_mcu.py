"""``bench/mcu.py`` (``make bench-mcu``): a one-decision smoke run with its profile and report.

The smoke run skips, saying why, where the Arm cross toolchain or QEMU is missing (``make
mcu-tools`` installs them). Speed is never asserted.
"""

import shutil

import pytest

from bench.mcu import markdown, run


def test_one_decision_on_the_cortex_m7_gives_the_report(tmp_path):
    missing = [tool for tool in ("arm-none-eabi-gcc", "qemu-system-arm") if shutil.which(tool) is None]
    if missing:
        pytest.skip(f"{', '.join(missing)} not installed: `make mcu-tools` installs them with apt")
    results = run(tmp_path, decisions=1, cars=("tracked_car",), boards=("mps2-an500",), reals=("double",),
                  progress=lambda m: None)
    board = results["cars"]["tracked_car"]["boards"]["mps2-an500"]
    assert len(board["decisions"]) == 1 and board["agreement"]["same_modes"]
    assert board["instructions"]["worst"] > 10_000 and board["size"]["library"]["text"] > 1000
    stack = board["stack"]
    # measured within the static figure, but for libm's and libgcc's frames, which count 0 in it
    assert 0 < stack["static"] and stack["decision"] <= stack["static"] + 512
    assert stack["memory"]["workspace"] > stack["memory"]["command"] > 0
    assert 0 < stack["decision"] <= stack["high_water"] < stack["size"]
    prof = board["profile"]
    assert prof["samples"] > 10 and abs(sum(v for _, v in prof["groups"]) - 1.0) < 1e-9
    assert dict(prof["groups"])["model"] > 0.1  # the search's own C is where much of the time goes
    text = markdown(results)
    assert text.startswith("## On a microcontroller") and "Cortex-M7 (mps2-an500)" in text
