"""Monte Carlo accuracy benchmark of the noise terms: `gyrocal noise` (default estimator and
`--estimator gmwm`) against the PyPI package allan-variance (NNLS on the relative AVAR
error) and the classic slope read-offs, on the same simulated logs of known truth. Not a
test (the test suite has a small version: crates/gyrocal-noise/tests/coverage.rs).

    cargo build --release
    python3 -m venv target/bench-venv
    target/bench-venv/bin/pip install allan-variance pandas numpy
    target/bench-venv/bin/python benches/noise_accuracy.py [--logs 102] [--cases iim,adis]

Each simulated session has three independent axes: three logs. For every case, term and
method it prints the bias and the RMSE of the relative error (estimate/truth - 1, over
every log: where gyrocal reports a term not identifiable, its fitted coefficient from
`fitted_model` is the estimate; a term the other methods do not give counts as 0, an error
of -1), the information bound (the smallest relative standard error any unbiased estimator could
have on such a log: `gyrocal plan --duration-s` on the truth), the same RMSE over only the
logs where gyrocal's default estimator reports the
term (every method on those logs), the share of logs where the term is reported (gyrocal: identifiable; the slope
method: a slope within 1/4 of the term's), and for gyrocal the coverage of its stated 68 % and 95 % intervals
(`*_ci68`/`*_ci95` in noise JSON) over the logs where it reports the term. The truth of N
is the white level the log carries at long tau: the white noise, the quantizer's LSB^2/12
per sample, and the white tail 2 sigma^2 Tc of a Gauss-Markov term whose correlation time
lies below the white region. The truth of B is the flicker level (0.664 B floor).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
from multiprocessing import Pool

import numpy as np
import pandas as pd
from allan_variance import compute_avar, estimate_parameters

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GYROCAL = os.environ.get("GYROCAL", os.path.join(ROOT, "target", "release", "gyrocal"))

# the 6 h cases' sensor: 100 Hz through the IIM-42652 filters, N 0.2, B 2, K 6
K6H = dict(rate_hz=100.0, full_scale_dps=250.0,
           noise=dict(arw_deg_per_sqrt_h=0.2, bias_instability_deg_per_h=2.0,
                      rrw_deg_per_h_per_sqrt_h=6.0),
           signal_path=dict(aaf_bandwidth_hz=258.0, ui_filter_order=2, ui_filter_divisor=4.0))

# name: (description, sensor TOML, duration s, terms compared)
CASES = {
    "iim": (
        "IIM-42652 datasheet-like: 100 Hz, its low-noise filters (AAF 258 Hz, UI 2nd order "
        "at ODR/4), N 0.228, B 5, K 40, 4 h",
        dict(rate_hz=100.0, full_scale_dps=250.0,
             noise=dict(arw_deg_per_sqrt_h=0.228, bias_instability_deg_per_h=5.0,
                        rrw_deg_per_h_per_sqrt_h=40.0),
             signal_path=dict(aaf_bandwidth_hz=258.0, ui_filter_order=2, ui_filter_divisor=4.0)),
        4 * 3600.0, ["N", "B", "K"]),
    "adis": (
        "ADIS16405-like: 100 Hz, LSB 0.061 deg/s, Q 0.005 deg, N 2.7, B 25, K 30, 1e6 samples",
        dict(rate_hz=100.0, full_scale_dps=2000.0,
             noise=dict(quantization_deg=0.005, arw_deg_per_sqrt_h=2.7,
                        bias_instability_deg_per_h=25.0, rrw_deg_per_h_per_sqrt_h=30.0)),
        1e4, ["Q", "N", "B", "K"]),
    "phone": (
        "phone-like hump: 10 Hz, white 1.0 deg/sqrt(h), Gauss-Markov 0.0368 deg/s at 1.3 s "
        "(its tail the -1/2 region: N 3.70), B 15, 2 h",
        dict(rate_hz=10.0, full_scale_dps=250.0,
             noise=dict(arw_deg_per_sqrt_h=1.0, bias_instability_deg_per_h=15.0,
                        rrw_deg_per_h_per_sqrt_h=0.0),
             gauss_markov=[dict(sigma_dps=0.0368, tau_c_s=1.3, in_n=True)]),
        7200.0, ["N", "B"]),
    "nav": (
        "navigation-grade low noise: 20 Hz, LSB 4.8e-4 deg/s, N 0.01, B 0.02, 12 h",
        dict(rate_hz=20.0, full_scale_dps=15.625,
             noise=dict(arw_deg_per_sqrt_h=0.01, bias_instability_deg_per_h=0.02,
                        rrw_deg_per_h_per_sqrt_h=0.0)),
        12 * 3600.0, ["N", "B"]),
    "k6h": (
        "K in a 6 h log: 100 Hz, filters, N 0.2, B 2, K 6, Gauss-Markov 0.0005 deg/s at 10 s",
        dict(K6H, gauss_markov=[dict(sigma_dps=0.0005, tau_c_s=10.0)]),
        6 * 3600.0, ["N", "B", "K"]),
    "k6n": (
        "K in a 6 h log without the 10 s term: 100 Hz, filters, N 0.2, B 2, K 6",
        K6H, 6 * 3600.0, ["N", "B", "K"]),
}

KEYS = {"Q": "quantization_deg", "N": "arw_deg_per_sqrt_h", "B": "bias_instability_deg_per_h",
        "K": "rrw_deg_per_h_per_sqrt_h"}
UNITS = {"Q": "deg", "N": "deg/sqrt(h)", "B": "deg/h", "K": "deg/h/sqrt(h)"}
# a term gyrocal reports not identifiable: its fitted coefficient (noise JSON fitted_model)
FITTED = {"Q": "quantization_deg", "N": None, "B": "flicker_bias_instability_deg_per_h",
          "K": "rrw_deg_per_h_per_sqrt_h"}
# allan-variance's parameters (deg, deg/sqrt(s), deg/s, deg/s/sqrt(s)) to the reported units
PEER = {"Q": ("quantization", 1.0), "N": ("white", 60.0), "B": ("flicker", 3600.0),
        "K": ("walk", 216000.0)}


def truth(cfg, output_arw):
    """The true terms in reported units; `output_arw` the white level the simulator says
    its output carries (its filters' aliasing and LSB^2/12 included)."""
    n = cfg["noise"]
    white = (output_arw / 60.0) ** 2
    white += sum(2 * g["sigma_dps"] ** 2 * g["tau_c_s"] for g in cfg.get("gauss_markov", [])
                 if g.get("in_n"))
    return {"Q": n.get("quantization_deg", 0.0), "N": math.sqrt(white) * 60.0,
            "B": n.get("bias_instability_deg_per_h", 0.0),
            "K": n.get("rrw_deg_per_h_per_sqrt_h", 0.0)}


def information_bound(cfg, output_arw, duration_s):
    """The information bound on each term's relative standard error for a log of the case
    (`gyrocal plan --duration-s` on the truth as its prior: the Cramer-Rao bound of the
    log's spectrum, the white level the simulator's output carries, no filters)."""
    n = cfg["noise"]
    cmd = [GYROCAL, "plan", "--rate-hz", str(cfg["rate_hz"]), "--duration-s", str(duration_s),
           "--replicates", "0", "--json", "-", "--arw", str(output_arw),
           "--quantization", str(n.get("quantization_deg", 0.0)),
           "--bias-instability", str(n.get("bias_instability_deg_per_h", 0.0)),
           "--rrw", str(n.get("rrw_deg_per_h_per_sqrt_h", 0.0))]
    for g in cfg.get("gauss_markov", []):
        cmd += ["--gauss-markov", f"{g['sigma_dps']},{g['tau_c_s']}"]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return json.loads(out)["axes"][0]["at_duration"]["information_bound"]


def toml_of(cfg):
    out = [f"rate_hz = {cfg['rate_hz']}", f"full_scale_dps = {cfg['full_scale_dps']}",
           "temp_noise_c = 0.0"]
    gm = cfg.get("gauss_markov", [])
    if gm:
        out.append("gauss_markov = [" + ", ".join(
            f"{{ sigma_dps = {g['sigma_dps']}, tau_c_s = {g['tau_c_s']} }}" for g in gm) + "]")
    n = dict(quantization_deg=0.0, arw_deg_per_sqrt_h=0.0, bias_instability_deg_per_h=0.0,
             rrw_deg_per_h_per_sqrt_h=0.0, rate_ramp_deg_per_h2=0.0)
    n.update(cfg["noise"])
    out.append("[noise]")
    out += [f"{k} = {v}" for k, v in n.items()]
    if "signal_path" in cfg:
        out.append("[signal_path]")
        out += [f"{k} = {v}" for k, v in cfg["signal_path"].items()]
    return "\n".join(out) + "\n"


def slope_readoffs(tau, dev, duration_s):
    """The classic graphical method on the octave OADEV up to T/10: N = sigma sqrt(tau)
    where the slope is nearest -1/2, B = min sigma / 0.664, K = sigma sqrt(3/tau) where the
    slope is nearest +1/2 (within 1/4 of the slope, else not read)."""
    sel = tau <= duration_s / 10
    tau, dev = tau[sel], dev[sel]
    sl = np.log(dev[2:] / dev[:-2]) / np.log(tau[2:] / tau[:-2])
    out = {"Q": None}
    for key, target, f in (("N", -0.5, lambda t, d: d * math.sqrt(t) * 60.0),
                           ("K", 0.5, lambda t, d: d * math.sqrt(3.0 / t) * 216000.0)):
        i = int(np.argmin(np.abs(sl - target))) if len(sl) else None
        out[key] = f(tau[i + 1], dev[i + 1]) if i is not None and abs(sl[i] - target) <= 0.25 \
            else None
    out["B"] = float(dev.min()) / math.sqrt(2 * math.log(2) / math.pi) * 3600.0
    return out


def one_session(job):
    case, seed, workdir, estimators = job
    _, cfg, duration, _ = CASES[case]
    toml = os.path.join(workdir, f"{case}.toml")
    csv = os.path.join(workdir, f"{case}-{seed}.csv")
    tjs = os.path.join(workdir, f"{case}-{seed}-truth.json")
    subprocess.run([GYROCAL, "simulate", "session", "--config", toml, "--seed", str(seed),
                    "--duration-s", str(duration), "--out", csv, "--truth", tjs], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    arw = json.load(open(tjs))["output_arw_deg_per_sqrt_h"]
    os.remove(tjs)
    results = [dict(case=case, seed=seed, axis=ax, output_arw=arw) for ax in "xyz"]
    for est in estimators:
        js = os.path.join(workdir, f"{case}-{seed}-{est}.json")
        cmd = [GYROCAL, "noise", csv, "--json", js]
        if est != "allan":
            cmd += ["--estimator", est]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        series = json.load(open(js))["series"]
        os.remove(js)
        for r, s in zip(results, series):
            r[f"gyrocal-{est}"] = {
                t: dict(value=s.get(k), stderr=s.get(k + "_stderr"), ci68=s.get(k + "_ci68"),
                        ci95=s.get(k + "_ci95"),
                        fitted=s["fitted_model"].get(FITTED[t]) if FITTED[t] else None)
                for t, k in KEYS.items()}
            if est == "allan":
                a = s["allan"]
                r["slope"] = slope_readoffs(np.array(a["tau_s"], float),
                                            np.array(a["oadev_dps"], float), duration)
    data = pd.read_csv(csv, comment="#", usecols=["gx_dps", "gy_dps", "gz_dps"])
    os.remove(csv)
    dt = 1.0 / cfg["rate_hz"]
    for r, col in zip(results, ["gx_dps", "gy_dps", "gz_dps"]):
        tau, avar = compute_avar(data[col].to_numpy(float), dt)
        p, _ = estimate_parameters(tau, avar)
        r["allan-variance"] = {t: float(p[name]) * scale for t, (name, scale) in PEER.items()}
    return results


def value_of(method_result, term):
    """(the estimate, whether it is reported)."""
    v = method_result[term]
    if isinstance(v, dict):
        return (v["value"] if v["value"] is not None else v["fitted"]), v["value"] is not None
    return v, v is not None and v > 0


def summarize(case, results, methods):
    desc, cfg, duration, terms = CASES[case]
    tr = truth(cfg, results[0]["output_arw"])
    bound = information_bound(cfg, results[0]["output_arw"], duration)
    rows = []
    for term in terms:
        t = tr[term]
        # the logs where gyrocal's default estimator reports the term: every method on them
        subset = [value_of(r[methods[0]], term)[1] for r in results]
        for m in methods:
            errs, sub, reported, c68, c95, nint = [], [], 0, 0, 0, 0
            for r, insub in zip(results, subset):
                v, rep = value_of(r[m], term)
                reported += rep
                errs.append((v or 0.0) / t - 1.0)
                if insub:
                    sub.append(errs[-1])
                if m.startswith("gyrocal") and rep:
                    est = r[m][term]
                    if est["ci68"] and est["ci95"]:
                        nint += 1
                        c68 += est["ci68"][0] <= t <= est["ci68"][1]
                        c95 += est["ci95"][0] <= t <= est["ci95"][1]
            e = np.array(errs)
            es = np.array(sub)
            rows.append(dict(case=case, term=term, truth=t, bound=bound.get(term), method=m,
                             logs=len(results),
                             reported=reported / len(results), bias=float(e.mean()),
                             rmse=float(np.sqrt(np.mean(e * e))),
                             rmse_where_reported=float(np.sqrt(np.mean(es * es)))
                             if len(es) else None,
                             cover68=c68 / nint if nint else None,
                             cover95=c95 / nint if nint else None))
    return rows


def pct(share):
    """A share as a whole percentage, "–" where there is none."""
    return f"{100 * share:.0f} %" if share is not None else "–"


def table(rows):
    out = ["| case | term (truth) | method | reported | bias | RMSE | RMSE where gyrocal reports "
           "| 68 % covers | 95 % covers |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sub = r["rmse_where_reported"]
        out.append(f"| {r['case']} | {r['term']} ({r['truth']:.4g} {UNITS[r['term']]}) | "
                   f"{r['method']} | {100 * r['reported']:.0f} % | {100 * r['bias']:+.1f} % | "
                   f"{100 * r['rmse']:.1f} % | {f'{100 * sub:.1f} %' if sub is not None else '–'} | "
                   f"{pct(r['cover68'])} | {pct(r['cover95'])} |")
    return "\n".join(out)


def compact(rows):
    """README's table: one line per case and term, every method's RMSE over all logs and,
    in brackets, over the logs where gyrocal reports the term; gyrocal's reported share
    and the coverage of its intervals."""
    methods = list(dict.fromkeys(r["method"] for r in rows))
    out = ["| case | term (truth) | information bound | "
           + " | ".join(f"{m} RMSE" for m in methods)
           + " | gyrocal reports | 68 % covers | 95 % covers |",
           "|---|---|---|" + "---|" * len(methods) + "---|---|---|"]
    keys = list(dict.fromkeys((r["case"], r["term"]) for r in rows))
    for case, term in keys:
        by = {r["method"]: r for r in rows if r["case"] == case and r["term"] == term}
        g = by[methods[0]]
        cells = []
        for m in methods:
            r = by[m]
            sub = r["rmse_where_reported"]
            cells.append(f"{100 * r['rmse']:.1f} % ({100 * sub:.1f} %)" if sub is not None
                         else f"{100 * r['rmse']:.1f} %")
        b = g.get("bound")
        b = "–" if b is None else (f"{100 * b:.1f} %" if b >= 0.01 else f"{100 * b:.2g} %")
        out.append(f"| {case} | {term} ({g['truth']:.4g} {UNITS[term]}) | {b} | "
                   + " | ".join(cells)
                   + f" | {100 * g['reported']:.0f} % | {pct(g['cover68'])} | {pct(g['cover95'])} |")
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--logs", type=int, default=102, help="logs per case (3 per session)")
    ap.add_argument("--cases", default=",".join(CASES), help="comma-separated: " + ", ".join(CASES))
    ap.add_argument("--estimators", default="allan,gmwm", help="gyrocal estimators to run")
    ap.add_argument("--seed0", type=int, default=1000)
    ap.add_argument("--json", help="write every row of the table as JSON")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--raw", help="write every log's estimates as JSON")
    ap.add_argument("--from-raw", help="summarize the estimates of an earlier --raw file")
    a = ap.parse_args()
    if a.from_raw:
        raw = json.load(open(a.from_raw))
        rows = []
        for c, res in raw["logs"].items():
            rows += summarize(c, res, raw["methods"])
        print(table(rows))
        print()
        print(compact(rows))
        return
    estimators = a.estimators.split(",")
    methods = [f"gyrocal-{e}" for e in estimators] + ["allan-variance", "slope"]
    cases = a.cases.split(",")
    sessions = max(1, (a.logs + 2) // 3)
    rows, raw = [], {}
    with tempfile.TemporaryDirectory() as d:
        for c in cases:
            with open(os.path.join(d, f"{c}.toml"), "w") as f:
                f.write(toml_of(CASES[c][1]))
        for c in cases:
            print(f"== {c}: {CASES[c][0]} ({3 * sessions} logs)", file=sys.stderr)
            jobs = [(c, a.seed0 + s, d, estimators) for s in range(sessions)]
            with Pool(a.jobs) as pool:
                res = [r for rs in pool.imap_unordered(one_session, jobs) for r in rs]
            raw[c] = res
            rows += summarize(c, res, methods)
            print(table([r for r in rows if r["case"] == c]), file=sys.stderr)
    print(table(rows))
    print()
    print(compact(rows))
    if a.raw:
        with open(a.raw, "w") as f:
            json.dump({"methods": methods, "logs": raw}, f)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
