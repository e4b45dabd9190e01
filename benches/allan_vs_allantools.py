"""Benchmark: the whole `gyrocal allan` process against allantools' compute alone, same data,
same run. Not a test; prints a table of wall times and ratios.

Each side is timed at least MIN_RUNS times and on until BUDGET_S seconds have been spent on
it (at most MAX_RUNS), and the best run is reported (caches warm for both): on a shared VM a
10 ms process varies by 30 % between runs, and three runs did not find its floor. The
first gyrocal run after a large file was written can be slower: its buffers ask the kernel
for transparent huge pages, and with memory fragmented by the page cache the kernel may
compact memory first.

    cargo build --release && .venv/bin/python benches/allan_vs_allantools.py [--quick]
"""
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import allantools as at

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GYROCAL = os.path.join(ROOT, "target", "release", "gyrocal")
QUICK = "--quick" in sys.argv
MIN_RUNS, MAX_RUNS, BUDGET_S = 3, 30, 1.0

# (stat, taus, N, run allantools?, goal: a ratio to allantools or a most seconds)
CASES = [
    ("oadev", "octave", 10**7, True, "10x"),
    ("mdev", "octave", 10**6, True, "10x"),
    ("totdev", "octave", 10**6, True, "10x"),
    ("mtotdev", "octave", 10**3, True, "100x"),
    ("htotdev", "octave", 10**3, True, ""),
    ("ttotdev", "octave", 10**3, True, ""),
    ("theo1", "octave", 2 * 10**3, True, "100x"),
    ("oadev", "all", 10**5, True, "10x"),
    ("mtotdev", "octave", 10**4, False, "< 1 s"),
    ("theo1", "octave", 10**4, False, "< 1 s"),
    ("mtotdev", "octave", 10**5, False, ""),
    ("mtotdev", "octave", 10**6, False, "1.5 s"),
    ("htotdev", "octave", 10**6, False, "1.5 s"),
    ("ttotdev", "octave", 10**6, False, "1.5 s"),
    ("theo1", "octave", 10**5, False, ""),
    ("theo1", "octave", 10**6, False, "3 s"),
]
if QUICK:
    CASES = [c for c in CASES if c[2] <= 10**6]

def best(run):
    """Best wall time, in seconds, of MIN_RUNS..MAX_RUNS runs (on until BUDGET_S is spent)."""
    times = []
    while len(times) < MIN_RUNS or (sum(times) < BUDGET_S and len(times) < MAX_RUNS):
        t0 = time.perf_counter()
        run()
        times.append(time.perf_counter() - t0)
    return min(times)


rng = np.random.default_rng(1)
print(f"{'stat':8} {'taus':7} {'N':>9} {'gyrocal s':>10} {'allantools s':>13} {'ratio':>8} {'goal':>7}")
with tempfile.TemporaryDirectory() as d:
    for stat, taus, n, run_at, goal in CASES:
        y = rng.standard_normal(n)
        path = os.path.join(d, f"y{n}.npy")
        np.save(path, y)
        cmd = [GYROCAL, "allan", path, "--rate", "1", "--stat", stat, "--taus", taus,
               "--json", os.path.join(d, "o.json")]
        tg = best(lambda: subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL))
        if run_at:
            fn = getattr(at, stat)
            ta = best(lambda: fn(y, rate=1.0, data_type="freq", taus=taus))
            print(f"{stat:8} {taus:7} {n:>9} {tg:>10.3f} {ta:>13.3f} {ta / tg:>7.1f}x {goal:>7}")
        else:
            print(f"{stat:8} {taus:7} {n:>9} {tg:>10.3f} {'(skipped)':>13} {'':>8} {goal:>7}")
