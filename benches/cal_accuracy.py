#!/usr/bin/env python3
"""Accuracy of `gyrocal fit` on simulated campaigns, against an ideal least-squares fit.

Each seed simulates the lab procedure's campaign (`gyrocal simulate campaign --verify`:
static at -16/10/25/40 degC, 13.6 deg/s about each axis at 25 and 40 degC, the temperature
drifting within each session, and four verification sessions at other rates and
temperatures) and fits it with `gyrocal fit` (its default method). The peer is the ideal
least-squares fit of the same files: the forward model measured = (true + B(T)) / S(T) with
the true polynomial orders, every sample equally weighted, solved by Gauss-Newton. Beside
it, the same forward model with the true orders under gyrocal's error model (a random
offset per session beside white noise) by generalized least squares, once through the
sessions' means and once with every sample's own temperature added (the within-session
information).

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


def forward_gls_fit(sessions, axis, s_order, b_order, within):
    """The forward model m = (y + B(T)) / S(T) with the true orders under gyrocal's error
    model (per session: a random offset of variance tau^2 beside white noise of variance
    sigma_g^2), by Gauss-Newton generalized least squares. `within=False` uses each
    session through its mean (the between-session information alone, as `gyrocal fit`
    does); `within=True` adds the within-session information (every sample against its
    own temperature, the session's offset removed), the estimator issue 27 proposes.
    Returns (sensitivity, bias) in ascending powers of T, or None if it diverges."""
    t_all = np.concatenate([s["temp"] for s in sessions])
    tc, ts = t_all.mean(), 20.0
    ps, pb = s_order + 1, b_order + 1

    def design(s):
        u = (s["temp"] - tc) / ts
        return np.stack([u**k for k in range(ps)], 1), np.stack([u**k for k in range(pb)], 1)

    m = np.concatenate([s["rate"][axis] for s in sessions])
    y = np.concatenate([np.full(len(s["temp"]), s["true"][axis]) for s in sessions])
    us = np.concatenate([design(s)[0] for s in sessions])
    ub = np.concatenate([design(s)[1] for s in sessions])
    beta = np.linalg.lstsq(np.hstack([us * m[:, None], -ub]), y, rcond=None)[0]
    sig2, tau2 = np.ones(len(sessions)), 0.0
    for it in range(50):
        a = np.zeros((ps + pb, ps + pb))
        if not np.all(np.isfinite(sig2)) or not np.isfinite(tau2):
            return None
        b = np.zeros(ps + pb)
        stats = []
        for g, s in enumerate(sessions):
            us_, ub_ = design(s)
            sens, bias = us_ @ beta[:ps], ub_ @ beta[ps:]
            pred = (s["true"][axis] + bias) / sens
            jac = np.hstack([-(pred / sens)[:, None] * us_, ub_ / sens[:, None]])
            r = s["rate"][axis] - pred
            n = len(r)
            sj, sr = jac.sum(0), r.sum()
            if within:
                c = tau2 / (sig2[g] + n * tau2)
                a += (jac.T @ jac - c * np.outer(sj, sj)) / sig2[g]
                b += (jac.T @ r - c * sj * sr) / sig2[g]
            else:
                w = 1.0 / (n * (sig2[g] + n * tau2))
                a += w * np.outer(sj, sj)
                b += w * sj * sr
            stats.append((r.mean(), max(r.var(ddof=1), 1e-12), n))
        try:
            step = np.linalg.solve(a, b)
        except np.linalg.LinAlgError:
            return None
        beta = beta + step
        if not np.all(np.isfinite(beta)) or np.max(np.abs(beta)) > 1e6:
            return None
        sig2 = np.array([v for (_, v, _) in stats])
        if len(sessions) > ps + pb:
            tau2 = max(0.0, sum(mu**2 - v / n for (mu, v, n) in stats) / (len(sessions) - ps - pb))
        if it > 3 and np.max(np.abs(step)) < 1e-12:
            break

    def unscale(c):
        out = np.zeros(len(c))
        for k, ck in enumerate(c):
            pk = np.polynomial.polynomial.polypow([-tc / ts, 1.0 / ts], k)
            out[: len(pk)] += ck * pk
        return out
    return unscale(beta[:ps]), unscale(beta[ps:])


LAB_THERMAL = {
    "x": {"sensitivity": [1.05, -0.0009231], "bias_dps": [-0.1716, 0.01388]},
    "y": {"sensitivity": [1.099, -0.0029], "bias_dps": [-0.03862, 0.0005596]},
    "z": {"sensitivity": [1.093, 0.002056], "bias_dps": [0.2535, 0.003362]},
}


def write_campaign(d, seed, samples, rate_hz, swing_c, white_dps, walk_dps_per_sqrt_s,
                   static_samples=None, bias_quad=0.0):
    """A campaign shaped like the lab procedure's written by this script, not by gyrocal's
    simulator: static at -16/10/25/40 degC, 13.6 deg/s about each axis at 25 and 40 degC,
    the temperature swinging by +/-swing_c within each session (a linear sweep or a
    sine, at random), white noise and a random-walk bias per axis, the lab procedure's
    S(T) and B(T) as truth; four verification sessions at other rates and temperatures."""
    rng = np.random.default_rng(seed)
    thermal = {n: {"sensitivity": list(c["sensitivity"]),
                   "bias_dps": list(c["bias_dps"]) + ([bias_quad] if bias_quad else [])}
               for n, c in LAB_THERMAL.items()}
    plan = [(t, None, 0.0, False) for t in (-16.0, 10.0, 25.0, 40.0)]
    plan += [(t, a, 13.6, False) for t in (25.0, 40.0) for a in range(3)]
    plan += [(18.0, 0, 5.0, True), (32.0, 1, -30.0, True), (0.0, 2, 60.0, True),
             (33.0, None, 0.0, True)]
    toml = ["rate_unit = \"deg/s\""]
    sessions = []
    for k, (nominal, axis, rate, verify) in enumerate(plan):
        n_samples = static_samples if (axis is None and static_samples) else samples
        tt = np.arange(n_samples) / rate_hz
        nominal += rng.uniform(-0.5, 0.5)
        if verify:
            temp = np.full(n_samples, nominal)
        elif rng.uniform() < 0.5:
            temp = nominal + swing_c * np.linspace(-1, 1, n_samples) * rng.choice([-1, 1])
        else:
            temp = nominal + swing_c * np.sin(2 * np.pi * tt / tt[-1] + rng.uniform(0, 2 * np.pi))
        true = [0.0, 0.0, 0.0]
        if axis is not None:
            true[axis] = rate
        rates = []
        for n in "xyz":
            S = poly(thermal[n]["sensitivity"], temp)
            B = poly(thermal[n]["bias_dps"], temp)
            walk = np.cumsum(rng.standard_normal(n_samples)) * walk_dps_per_sqrt_s / np.sqrt(rate_hz)
            noise = white_dps * rng.standard_normal(n_samples) + walk
            rates.append((np.array(true[" xyz".index(n) - 1]) + B) / S + noise)
        name = f"s{k}.csv"
        with open(os.path.join(d, name), "w") as f:
            f.write("time_s,gx_dps,gy_dps,gz_dps,temp_c\n")
            for i in range(n_samples):
                f.write(f"{tt[i]:.4f},{rates[0][i]:.6f},{rates[1][i]:.6f},{rates[2][i]:.6f},"
                        f"{temp[i] + 0.05 * rng.standard_normal():.4f}\n")
        toml.append(f"[[session]]\nfile = \"{name}\"\ntrue_rate_dps = {true}\n"
                    + ("verify = true\n" if verify else ""))
        sessions.append({"file": name, "true_rate_dps": true, "spec": {"verify": verify}})
    open(os.path.join(d, "campaign.toml"), "w").write("\n".join(toml))
    json.dump({"sessions": sessions, "sensor": {"thermal": thermal}},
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
    ap.add_argument("--bias-quad", type=float, default=0.0,
                    help="script: a quadratic term of B(T), deg/s/degC^2 (0: the lab procedure's lines)")
    ap.add_argument("--static-samples", type=int, default=None,
                    help="script: samples per static session (default --samples)")
    ap.add_argument("--white-dps", type=float, default=0.012, help="script: white noise, deg/s")
    ap.add_argument("--walk", type=float, default=2e-4,
                    help="script: bias random walk, deg/s per sqrt(s)")
    a = ap.parse_args()
    names = ["gyrocal", "ideal", "forward GLS, session means", "forward GLS, every sample"]
    rows = {k: {"B": [], "S": [], "held": []} for k in names}
    for seed in range(a.first_seed, a.first_seed + a.seeds):
        with tempfile.TemporaryDirectory() as d:
            if a.generator == "gyrocal":
                subprocess.run([a.gyrocal, "simulate", "campaign", "--out", d, "--seed",
                                str(seed), "--verify"], check=True, capture_output=True)
            else:
                write_campaign(d, seed, a.samples, 10.0, a.swing_c, a.white_dps, a.walk,
                               a.static_samples, a.bias_quad)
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
                orders = (len(tr["sensitivity"]) - 1, len(tr["bias_dps"]) - 1)
                ests = [("gyrocal", (cal["axes"][name]["sensitivity"], cal["axes"][name]["bias_dps"])),
                        ("ideal", ideal_fit(fit_s, axis, *orders)),
                        (names[2], forward_gls_fit(fit_s, axis, *orders, within=False)),
                        (names[3], forward_gls_fit(fit_s, axis, *orders, within=True))]
                for est, fitted in ests:
                    if fitted is None:
                        rows[est]["diverged"] = rows[est].get("diverged", 0) + 1
                        continue
                    sc, bc = fitted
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
        note = f" (diverged on {r['diverged']} axes, left out)" if r.get("diverged") else ""
        print(f"| {est}{note} | {rms(r['B']):.5f} | {rms(r['S']):.5f} | {rms(r['held']):.5f} |")
    g, i = rows["gyrocal"], rows["ideal"]
    print(f"| ratio gyrocal/ideal | {rms(g['B']) / rms(i['B']):.2f} | {rms(g['S']) / rms(i['S']):.2f} "
          f"| {rms(g['held']) / rms(i['held']):.2f} |")


if __name__ == "__main__":
    main()
