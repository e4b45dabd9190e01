#!/usr/bin/env python3
"""Accuracy of `gyrocal fit` on simulated campaigns, against an ideal least-squares fit.

Each seed simulates the lab procedure's campaign (`gyrocal simulate campaign --verify`:
static at -16/10/25/40 degC, 13.6 deg/s about each axis at 25 and 40 degC, the temperature
drifting within each session, and four verification sessions at other rates and
temperatures) and fits it with `gyrocal fit` (its default method). The peer is the ideal
least-squares fit of the same files: the forward model measured = (true + B(T)) / S(T) with
the true polynomial orders, every sample equally weighted, solved by Gauss-Newton.

Reported per estimator, as RMS over seeds and axes, deg/s or dimensionless:
  * B(T) error: the fitted B(T) against the truth, RMS over the campaign's range;
  * S(T) error: the same for S(T);
  * held-out error: the calibrated mean error of each verification session.

    python3 benches/cal_accuracy.py [--seeds 20] [--gyrocal target/release/gyrocal]
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np


def poly(c, t):
    return sum(ci * t**k for k, ci in enumerate(c))


def read_session(path):
    lines = [l for l in open(path) if not l.startswith("#")]
    head = lines[0].strip().split(",")
    data = np.array([[float(v) for v in l.split(",")] for l in lines[1:]])
    col = {n: data[:, k] for k, n in enumerate(head)}
    return np.stack([col["gx_dps"], col["gy_dps"], col["gz_dps"]]), col["temp_c"]


def ideal_fit(sessions, axis, s_order, b_order):
    """Gauss-Newton on m = (y + B(T)) / S(T), all samples, the true orders; returns
    (sensitivity, bias) in ascending powers of T."""
    m = np.concatenate([s["rate"][axis] for s in sessions])
    t = np.concatenate([s["temp"] for s in sessions])
    y = np.concatenate([np.full(len(s["temp"]), s["true"][axis]) for s in sessions])
    tc, ts = t.mean(), 20.0
    u = (t - tc) / ts
    U_s = np.stack([u**k for k in range(s_order + 1)], axis=1)
    U_b = np.stack([u**k for k in range(b_order + 1)], axis=1)
    # start: the inverse model y = S m - B by linear least squares
    X = np.hstack([U_s * m[:, None], -U_b])
    beta = np.linalg.lstsq(X, y, rcond=None)[0]
    ps = s_order + 1
    for _ in range(20):
        S = U_s @ beta[:ps]
        B = U_b @ beta[ps:]
        pred = (y + B) / S
        J = np.hstack([-(pred / S)[:, None] * U_s, U_b / S[:, None]])
        step = np.linalg.lstsq(J, m - pred, rcond=None)[0]
        beta = beta + step
        if np.max(np.abs(step)) < 1e-12:
            break
    # back to powers of T
    def unscale(c):
        out = np.zeros(len(c))
        for k, ck in enumerate(c):
            # ck * ((T - tc)/ts)^k expanded
            pk = np.polynomial.polynomial.polypow([-tc / ts, 1.0 / ts], k)
            out[: len(pk)] += ck * pk
        return out
    return unscale(beta[:ps]), unscale(beta[ps:])


LAB_THERMAL = {
    "x": {"sensitivity": [1.05, -0.0009231], "bias_dps": [-0.1716, 0.01388]},
    "y": {"sensitivity": [1.099, -0.0029], "bias_dps": [-0.03862, 0.0005596]},
    "z": {"sensitivity": [1.093, 0.002056], "bias_dps": [0.2535, 0.003362]},
}


def write_campaign(d, seed, samples, rate_hz, swing_c, white_dps, walk_dps_per_sqrt_s):
    """A campaign shaped like the lab procedure's written by this script, not by gyrocal's
    simulator: static at -16/10/25/40 degC, 13.6 deg/s about each axis at 25 and 40 degC,
    the temperature swinging by +/-swing_c within each session (a linear sweep or a
    sine, at random), white noise and a random-walk bias per axis, the lab procedure's
    S(T) and B(T) as truth; four verification sessions at other rates and temperatures."""
    rng = np.random.default_rng(seed)
    plan = [(t, None, 0.0, False) for t in (-16.0, 10.0, 25.0, 40.0)]
    plan += [(t, a, 13.6, False) for t in (25.0, 40.0) for a in range(3)]
    plan += [(18.0, 0, 5.0, True), (32.0, 1, -30.0, True), (0.0, 2, 60.0, True),
             (33.0, None, 0.0, True)]
    toml = ["rate_unit = \"deg/s\""]
    sessions = []
    tt = np.arange(samples) / rate_hz
    for k, (nominal, axis, rate, verify) in enumerate(plan):
        nominal += rng.uniform(-0.5, 0.5)
        if verify:
            temp = np.full(samples, nominal)
        elif rng.uniform() < 0.5:
            temp = nominal + swing_c * np.linspace(-1, 1, samples) * rng.choice([-1, 1])
        else:
            temp = nominal + swing_c * np.sin(2 * np.pi * tt / tt[-1] + rng.uniform(0, 2 * np.pi))
        true = [0.0, 0.0, 0.0]
        if axis is not None:
            true[axis] = rate
        rates = []
        for n in "xyz":
            S = poly(LAB_THERMAL[n]["sensitivity"], temp)
            B = poly(LAB_THERMAL[n]["bias_dps"], temp)
            walk = np.cumsum(rng.standard_normal(samples)) * walk_dps_per_sqrt_s / np.sqrt(rate_hz)
            noise = white_dps * rng.standard_normal(samples) + walk
            rates.append((np.array(true[" xyz".index(n) - 1]) + B) / S + noise)
        name = f"s{k}.csv"
        with open(os.path.join(d, name), "w") as f:
            f.write("time_s,gx_dps,gy_dps,gz_dps,temp_c\n")
            for i in range(samples):
                f.write(f"{tt[i]:.4f},{rates[0][i]:.6f},{rates[1][i]:.6f},{rates[2][i]:.6f},"
                        f"{temp[i] + 0.05 * rng.standard_normal():.4f}\n")
        toml.append(f"[[session]]\nfile = \"{name}\"\ntrue_rate_dps = {true}\n"
                    + ("verify = true\n" if verify else ""))
        sessions.append({"file": name, "true_rate_dps": true, "spec": {"verify": verify}})
    open(os.path.join(d, "campaign.toml"), "w").write("\n".join(toml))
    json.dump({"sessions": sessions, "sensor": {"thermal": LAB_THERMAL}},
              open(os.path.join(d, "truth.json"), "w"))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--gyrocal", default=os.environ.get("GYROCAL", "target/release/gyrocal"))
    ap.add_argument("--fit-args", default="", help="extra arguments for gyrocal fit")
    ap.add_argument("--generator", choices=["gyrocal", "script"], default="gyrocal",
                    help="gyrocal simulate campaign, or this script's own campaign")
    ap.add_argument("--swing-c", type=float, default=0.3,
                    help="script: temperature swing within a session, +/- degC")
    ap.add_argument("--samples", type=int, default=1200, help="script: samples per session")
    ap.add_argument("--white-dps", type=float, default=0.012, help="script: white noise, deg/s")
    ap.add_argument("--walk", type=float, default=2e-4,
                    help="script: bias random walk, deg/s per sqrt(s)")
    a = ap.parse_args()
    rows = {"gyrocal": {"B": [], "S": [], "held": []}, "ideal": {"B": [], "S": [], "held": []}}
    for seed in range(a.first_seed, a.first_seed + a.seeds):
        with tempfile.TemporaryDirectory() as d:
            if a.generator == "gyrocal":
                subprocess.run([a.gyrocal, "simulate", "campaign", "--out", d, "--seed",
                                str(seed), "--verify"], check=True, capture_output=True)
            else:
                write_campaign(d, seed, a.samples, 10.0, a.swing_c, a.white_dps, a.walk)
            subprocess.run([a.gyrocal, "fit", os.path.join(d, "campaign.toml"), "--out",
                            os.path.join(d, "cal.json")] + a.fit_args.split(),
                           check=True, capture_output=True)
            cal = json.load(open(os.path.join(d, "cal.json")))
            truth = json.load(open(os.path.join(d, "truth.json")))
            sessions = []
            for st in truth["sessions"]:
                rate, temp = read_session(os.path.join(d, st["file"]))
                sessions.append({"rate": rate, "temp": temp, "true": st["true_rate_dps"],
                                 "verify": st["spec"].get("verify", False)})
            fit_s = [s for s in sessions if not s["verify"]]
            lo = min(s["temp"].min() for s in fit_s)
            hi = max(s["temp"].max() for s in fit_s)
            grid = np.linspace(lo, hi, 57)
            for axis, name in enumerate("xyz"):
                tr = truth["sensor"]["thermal"][name]
                ideal = ideal_fit(fit_s, axis, len(tr["sensitivity"]) - 1, len(tr["bias_dps"]) - 1)
                ours = (cal["axes"][name]["sensitivity"], cal["axes"][name]["bias_dps"])
                for est, (sc, bc) in [("gyrocal", ours), ("ideal", ideal)]:
                    rows[est]["S"].append(np.sqrt(np.mean((poly(sc, grid) - poly(tr["sensitivity"], grid))**2)))
                    rows[est]["B"].append(np.sqrt(np.mean((poly(bc, grid) - poly(tr["bias_dps"], grid))**2)))
                    for s in sessions:
                        if s["verify"]:
                            t = np.clip(s["temp"], lo, hi)
                            cald = poly(sc, t) * s["rate"][axis] - poly(bc, t)
                            rows[est]["held"].append(np.mean(cald) - s["true"][axis])
        print(f"seed {seed} done", file=sys.stderr)
    rms = lambda v: float(np.sqrt(np.mean(np.square(v))))
    src = ("gyrocal simulate campaign --verify" if a.generator == "gyrocal" else
           f"this script's campaigns: +/-{a.swing_c} degC within sessions, {a.samples} samples, "
           f"white {a.white_dps} deg/s, walk {a.walk} deg/s/sqrt(s)")
    print(f"{a.seeds} simulated campaigns ({src}, seeds "
          f"{a.first_seed}..{a.first_seed + a.seeds - 1}), RMS over seeds and axes")
    print("| estimator | B(T) error deg/s | S(T) error | held-out mean error deg/s |")
    print("|---|---|---|---|")
    for est in rows:
        r = rows[est]
        print(f"| {est} | {rms(r['B']):.5f} | {rms(r['S']):.5f} | {rms(r['held']):.5f} |")
    g, i = rows["gyrocal"], rows["ideal"]
    print(f"| ratio gyrocal/ideal | {rms(g['B']) / rms(i['B']):.2f} | {rms(g['S']) / rms(i['S']):.2f} "
          f"| {rms(g['held']) / rms(i['held']):.2f} |")


if __name__ == "__main__":
    main()
