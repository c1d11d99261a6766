"""The Python module's cost against the engine's own time, and a sweep's speed-up on 2 threads.

    python bench/python.py          # with `geardyn` installed (pip install ./python)

1. `geardyn.run(paper case)`, 60 calls: the median wall time of the Python call (case resolution,
   the engine, the arrays handed to NumPy, `summary.json` parsed into a dict, the Result) against
   the median time spent inside the engine in the same calls (`Result.engine_seconds`).
2. `geardyn.sweep` of 16 speeds of the paper case (`simulation.duration` 0.1 s each, independent
   points) on 1 and on 2 threads: the speed-up shows the GIL released while the points run.
"""

import os
import statistics
import sys
import time

import geardyn

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def run_overhead(case, calls=60):
    walls, engines = [], []
    for _ in range(5):
        geardyn.run(case)
    for _ in range(calls):
        t = time.perf_counter()
        r = geardyn.run(case)
        walls.append(time.perf_counter() - t)
        engines.append(r.engine_seconds)
    wall, engine = statistics.median(walls), statistics.median(engines)
    return wall, engine


def sweep_speedup(case, repeats=3):
    speeds = [1500.0 + 250.0 * i for i in range(16)]
    best = {}
    for threads in (1, 2):
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            geardyn.sweep(case, "load.input_speed_rpm", speeds, threads=threads,
                          **{"simulation.duration": 0.1})
            times.append(time.perf_counter() - t)
        best[threads] = min(times)
    return best[1], best[2]


def main():
    case = geardyn.load_case(os.path.join(ROOT, "cases", "paper.toml"))
    wall, engine = run_overhead(case)
    print(f"geardyn.run(paper case): median {wall * 1e3:.2f} ms per call, of which "
          f"{engine * 1e3:.2f} ms in the engine: ratio {wall / engine:.3f} "
          f"(overhead {(wall - engine) * 1e3:.2f} ms)")
    one, two = sweep_speedup(case)
    print(f"geardyn.sweep(16 speeds): {one:.3f} s on 1 thread, {two:.3f} s on 2: "
          f"speed-up {one / two:.2f}× (os.cpu_count() = {os.cpu_count()})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
