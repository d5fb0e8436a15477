"""Sections 1-3 of the benchmark (kernels, closed loop, scaling) for one checkout, as JSON.

Run an older checkout and this one at the same time, so both see the same load, and compare the
two files (ratios, not seconds: the machine is shared):

    git worktree add /tmp/bench_old 50ddf58
    PYTHONPATH=/tmp/bench_old python bench/side_by_side.py old /tmp/old.json &
    python bench/side_by_side.py new /tmp/new.json; wait

``old`` imports the benchmark from the package (``hybridgen.bench``, before it left the package);
``new`` from ``bench/benchmarks.py`` of this checkout.
"""

import json
import sys
import time
from pathlib import Path


def main(which, out):
    if which == "old":
        import hybridgen.bench as b
    else:
        sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
        import bench.benchmarks as b
    s = b.FULL
    started = time.perf_counter()
    cars = {name: b._Car(name) for name in b.SCENARIOS}
    results = {"kernels": {n: b._bench_kernels(c, s) for n, c in cars.items()},
               "margins": b._bench_margins(cars["tracked_car"], s), "closed_loop": {}}
    records = {}
    for n, c in cars.items():
        results["closed_loop"][n], records[n] = b._bench_closed_loop(c, s)
    results["scaling"] = {n: b._bench_scaling(c, records[n], s) for n, c in cars.items()}
    results["seconds"] = time.perf_counter() - started
    Path(out).write_text(json.dumps(results, indent=1, default=str))
    print(which, f"{results['seconds']:.0f} s")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
