"""Benchmark: the whole `gyrocal allan` process against allantools' compute alone, same data,
same run. Not a test; prints a table of wall times and ratios.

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

# (stat, taus, N, run allantools?)
CASES = [
    ("oadev", "octave", 10**7, True),
    ("mdev", "octave", 10**6, True),
    ("totdev", "octave", 10**6, True),
    ("mtotdev", "octave", 10**3, True),
    ("theo1", "octave", 2 * 10**3, True),
    ("oadev", "all", 10**5, True),
    ("mtotdev", "octave", 10**4, False),
    ("theo1", "octave", 10**4, False),
]
if QUICK:
    CASES = [c for c in CASES if c[2] <= 10**6]

rng = np.random.default_rng(1)
print(f"{'stat':8} {'taus':7} {'N':>9} {'gyrocal s':>10} {'allantools s':>13} {'ratio':>8}")
with tempfile.TemporaryDirectory() as d:
    for stat, taus, n, run_at in CASES:
        y = rng.standard_normal(n)
        path = os.path.join(d, f"y{n}.npy")
        np.save(path, y)
        t0 = time.perf_counter()
        subprocess.run([GYROCAL, "allan", path, "--rate", "1", "--stat", stat, "--taus", taus,
                        "--json", os.path.join(d, "o.json")], check=True, stdout=subprocess.DEVNULL)
        tg = time.perf_counter() - t0
        if run_at:
            fn = getattr(at, stat)
            t0 = time.perf_counter()
            fn(y, rate=1.0, data_type="freq", taus=taus)
            ta = time.perf_counter() - t0
            print(f"{stat:8} {taus:7} {n:>9} {tg:>10.3f} {ta:>13.3f} {ta / tg:>7.1f}x")
        else:
            print(f"{stat:8} {taus:7} {n:>9} {tg:>10.3f} {'(skipped)':>13} {'':>8}")
