"""Two outputs are the same up to the last bits of their numbers: every non-number character
equal, every number within 1e-12 relative (the platforms' libm differ by an ulp in exp and
log). Usage: python3 same_numbers.py A B"""
import re
import sys

NUM = re.compile(r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def split(text):
    return NUM.split(text), [float(x) for x in NUM.findall(text)]


a, b = (open(p, encoding="utf-8").read() for p in sys.argv[1:3])
(ta, na), (tb, nb) = split(a), split(b)
if ta != tb or len(na) != len(nb):
    sys.exit(f"{sys.argv[1]} and {sys.argv[2]} differ in their text")
worst = max((abs(x - y) / max(abs(x), abs(y), 1e-300) for x, y in zip(na, nb)), default=0.0)
if worst > 1e-12:
    sys.exit(f"{sys.argv[1]} and {sys.argv[2]} differ by {worst:.3g} relative")
print(f"same numbers ({len(na)}, largest relative difference {worst:.1g})")
