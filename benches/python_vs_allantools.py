"""gyrocal.allantools against allantools 2024.6 in the same interpreter, same data, same
calls: OADEV at N = 1e7 and MTOTDEV at N = 1e4 (octave τ, phase data), best of a few runs
each, alternating, with the ratio. The numbers are checked equal (1e-9) before timing.

    target/python/venv/bin/python benches/python_vs_allantools.py   # after scripts/python.sh
"""
import sys
import time

import numpy as np
import allantools
import gyrocal.allantools as g

GOALS = {"oadev": 10.0, "mtotdev": 100.0}
CASES = [("oadev", 10_000_000, 3), ("mtotdev", 10_000, 2), ("mdev", 1_000_000, 3),
         ("totdev", 1_000_000, 3), ("ohdev", 1_000_000, 3)]
if len(sys.argv) > 1:
    CASES = [c for c in CASES if c[0] in sys.argv[1:]]

rng = np.random.default_rng(1)
print(f"{'case':<18}{'allantools s':>14}{'gyrocal s':>12}{'ratio':>9}{'goal':>7}")
for stat, n, runs in CASES:
    x = np.cumsum(rng.standard_normal(n))
    fa, fg = getattr(allantools, stat), getattr(g, stat)
    ra, rg = fa(x, rate=1.0, taus="octave"), fg(x, rate=1.0, taus="octave")
    np.testing.assert_allclose(rg[1], ra[1], rtol=1e-9)
    ta, tg = [], []
    for _ in range(runs):
        t0 = time.perf_counter(); fa(x, rate=1.0, taus="octave"); ta.append(time.perf_counter() - t0)
        t0 = time.perf_counter(); fg(x, rate=1.0, taus="octave"); tg.append(time.perf_counter() - t0)
    a, b = min(ta), min(tg)
    goal = GOALS.get(stat)
    print(f"{stat + ' N=%.0e' % n:<18}{a:>14.3f}{b:>12.4f}{a / b:>8.0f}x"
          f"{(' %gx' % goal) if goal else '':>7}")
