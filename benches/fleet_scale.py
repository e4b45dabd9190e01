#!/usr/bin/env python3
"""`gyrocal fleet` on many units: time to summarize N units' noise.json and cal.json.

Writes N unit folders from one real noise.json and cal.json (each unit's N and B(T)
scaled by a random factor near 1, so the table has a spread), then times
`gyrocal fleet --manifest fleet.toml --out DIR` (the whole process: reading, the table,
the outliers, CSV, JSON and HTML) over a few runs.

    python3 benches/fleet_scale.py --noise noise.json --cal cal.json [--units 1000]
"""
import argparse
import json
import os
import random
import subprocess
import tempfile
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--noise", required=True)
    ap.add_argument("--cal", required=True)
    ap.add_argument("--units", type=int, default=1000)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--gyrocal", default=os.environ.get("GYROCAL", "target/release/gyrocal"))
    a = ap.parse_args()
    noise = json.load(open(a.noise))
    cal = json.load(open(a.cal))
    rng = random.Random(1)
    with tempfile.TemporaryDirectory() as d:
        toml = []
        for i in range(a.units):
            u = os.path.join(d, f"sn{i:04d}")
            os.makedirs(u)
            n = json.loads(json.dumps(noise))
            f = rng.gauss(1.0, 0.03)
            for s in n["series"]:
                if s.get("arw_deg_per_sqrt_h"):
                    s["arw_deg_per_sqrt_h"] *= f
            json.dump(n, open(os.path.join(u, "noise.json"), "w"))
            json.dump(cal, open(os.path.join(u, "cal.json"), "w"))
            toml.append(f'[[unit]]\nname = "sn{i:04d}"\nnoise = "sn{i:04d}/noise.json"\n'
                        f'cal = "sn{i:04d}/cal.json"\n')
        open(os.path.join(d, "fleet.toml"), "w").write("\n".join(toml))
        size = os.path.getsize(a.noise) + os.path.getsize(a.cal)
        times = []
        for _ in range(a.runs):
            t0 = time.perf_counter()
            subprocess.run([a.gyrocal, "fleet", "--manifest", os.path.join(d, "fleet.toml"),
                            "--out", os.path.join(d, "out")], check=True, capture_output=True)
            times.append(time.perf_counter() - t0)
        print(f"{a.units} units ({size / 1e3:.0f} kB of JSON each): gyrocal fleet "
              f"{min(times):.2f} s best of {a.runs} ({', '.join(f'{t:.2f}' for t in times)})")


if __name__ == "__main__":
    main()
