"""gyrocal's own Python API: allan, noise, read, fit, apply."""
import json
import math
import os
import subprocess

import numpy as np
import pytest

import gyrocal

rng = np.random.default_rng(7)


def test_allan_returns_intervals_noise_types_and_edf():
    y = rng.standard_normal(20000) * 0.01 + 0.2  # white rate noise, deg/s at 100 Hz
    r = gyrocal.allan(y, rate=100.0)
    assert r.stat == "oadev" and len(r) == len(r.tau) > 10
    np.testing.assert_allclose(r.tau[:3], [0.01, 0.02, 0.04])
    # white FM: ADEV = sigma/sqrt(m)
    np.testing.assert_allclose(r.dev[:6], 0.01 / np.sqrt(r.m[:6]), rtol=0.05)
    assert np.all(r.alpha[:8] == 0)
    ok = ~np.isnan(r.ci_low)
    assert ok.sum() >= len(r) - 1
    assert np.all(r.ci_low[ok] < r.dev[ok]) and np.all(r.dev[ok] < r.ci_high[ok])
    d = r.to_dict()
    assert d["stat"] == "oadev" and len(d["tau"]) == len(r)
    json.dumps(d)


def test_allan_matches_the_drop_in_and_every_statistic_runs():
    y = rng.standard_normal(3000)
    for stat in gyrocal.STATISTICS:
        r = gyrocal.allan(y, rate=2.0, stat=stat)
        t, d, _e, n = getattr(gyrocal.allantools, stat)(y, rate=2.0, data_type="freq")
        np.testing.assert_allclose(r.dev, d, rtol=1e-12)
        np.testing.assert_array_equal(r.n, n)
        factor = 0.75 if stat == "theo1" else 1.0  # Stable32's Theo1 τ
        np.testing.assert_allclose(r.tau, factor * t, rtol=1e-12)


def test_allan_phase_input_and_tau_list():
    x = np.cumsum(rng.standard_normal(1000))
    r = gyrocal.allan(x, rate=1.0, stat="mdev", data_type="phase", taus=[1, 2, 3, 10])
    np.testing.assert_array_equal(r.m, [1, 2, 3, 10])


def test_bad_input_raises_value_error_with_the_cli_message():
    with pytest.raises(ValueError, match="unknown statistic 'xdev'"):
        gyrocal.allan([1.0, 2.0, 3.0], rate=1.0, stat="xdev")
    with pytest.raises(ValueError, match="not a positive, finite sample rate"):
        gyrocal.allan(np.ones(100), rate=-1.0)
    with pytest.raises(ValueError, match="unknown keyword 'weekly'"):
        gyrocal.allan(np.ones(100), rate=1.0, taus="weekly")
    with pytest.raises(ValueError, match="1-D"):
        gyrocal.allan(np.ones((10, 2)), rate=1.0)


def test_noise_recovers_the_angle_random_walk_of_white_noise():
    # N = sigma / sqrt(rate) deg/sqrt(s) = 60 * that deg/sqrt(h)
    sigma, rate = 0.05, 100.0
    y = rng.standard_normal(360000) * sigma
    rec = gyrocal.noise(y, rate)
    arw = rec["arw_deg_per_sqrt_h"]
    want = 60.0 * sigma / math.sqrt(rate)
    assert abs(arw - want) < 0.05 * want
    assert rec["arw_deg_per_sqrt_h_stderr"] > 0
    assert rec["recommended_window_s"] > 0
    assert isinstance(rec["allan"]["oadev_dps"], np.ndarray)


def test_noise_intervals_and_the_gmwm_estimator():
    sigma, rate = 0.05, 100.0
    y = rng.standard_normal(360000) * sigma
    rec = gyrocal.noise(y, rate)
    lo, hi = rec["arw_deg_per_sqrt_h_ci68"]
    assert lo < rec["arw_deg_per_sqrt_h"] < hi
    lo95, hi95 = rec["arw_deg_per_sqrt_h_ci95"]
    assert lo95 < lo and hi < hi95
    assert rec["fit_estimator"] == "allan"
    g = gyrocal.noise(y, rate, estimator="gmwm")
    assert g["fit_estimator"] == "gmwm"
    assert g["fit_selection"].startswith("GMWM")
    assert abs(g["arw_deg_per_sqrt_h"] / rec["arw_deg_per_sqrt_h"] - 1) < 0.01
    with pytest.raises(ValueError, match="unknown estimator"):
        gyrocal.noise(y, rate, estimator="nnls")


def test_read_a_session_csv_and_its_errors(tmp_path):
    p = tmp_path / "s.csv"
    rows = ["time_s,gx_dps,gy_dps,gz_dps,temp_c"]
    rows += [f"{i / 10:.1f},{0.1 * i:.3f},0.2,0.3,25.0" for i in range(50)]
    p.write_text("\n".join(rows) + "\n")
    s = gyrocal.read(p)
    assert s.rate_hz == pytest.approx(10.0)
    assert s.columns == ["gx_dps", "gy_dps", "gz_dps"]
    assert s.values.shape == (50, 3)
    np.testing.assert_allclose(s["gx_dps"][:3], [0.0, 0.1, 0.2])
    np.testing.assert_allclose(s.temp_c, 25.0)
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,gx_dps,gy_dps,gz_dps\n0.0,1,2,3\n0.1,1,x,3\n")
    with pytest.raises(ValueError, match=r"bad\.csv:3:.*gy_dps"):
        gyrocal.read(bad)
    # the remedy in this package's keywords, never a CLI flag
    nan = tmp_path / "nan.csv"
    nan.write_text("time_s,gx_dps,gy_dps,gz_dps\n0.0,1,2,3\n0.1,1,nan,3\n")
    with pytest.raises(ValueError, match=r"nan\.csv:3:3: .*NaN.*\(allow_gaps=True\)") as e:
        gyrocal.read(nan)
    assert "--" not in str(e.value)


def gyrocal_binary():
    here = os.path.dirname(__file__)
    for p in (os.environ.get("GYROCAL_BIN", ""),
              os.path.join(here, "..", "..", "..", "target", "release", "gyrocal")):
        if p and os.path.exists(p):
            return p
    return None


def test_fit_and_apply_a_simulated_campaign(tmp_path):
    exe = gyrocal_binary()
    if exe is None:
        pytest.skip("no gyrocal binary (set GYROCAL_BIN or cargo build --release)")
    subprocess.run([exe, "simulate", "campaign", "--out", str(tmp_path), "--seed", "3"],
                   check=True, capture_output=True)
    manifest = tmp_path / "campaign.toml"
    cal = gyrocal.fit(manifest)
    lab = gyrocal.fit(manifest, method="lab")
    assert cal["method"] == "joint" and lab["method"] == "lab"
    # the same file as the command line writes
    out = tmp_path / "cal.json"
    subprocess.run([exe, "fit", str(manifest), "--out", str(out)], check=True,
                   capture_output=True)
    cli = json.loads(out.read_text())
    assert {k: v for k, v in cal.items() if k != "_warnings"} == cli
    rates = np.array([[13.6, 0.1, -0.2], [0.0, 0.0, 0.0]])
    got = gyrocal.apply(cal, rates, temp_c=[25.0, 40.0])
    again = gyrocal.apply(str(out), rates, temp_c=[25.0, 40.0])
    np.testing.assert_array_equal(got, again)
    assert got.shape == (2, 3) and abs(got[0, 0] - 13.6) < 1.0
    with pytest.raises(ValueError, match="temperature"):
        gyrocal.apply(cal, rates)
    # outside the calibrated range: the file's extrapolation, counted in a warning
    assert cal["extrapolation"] == "linear"
    with pytest.warns(UserWarning, match="1 of 2 samples .* more than 10 degC outside"):
        hot = gyrocal.apply(cal, rates, temp_c=[25.0, 80.0])
    np.testing.assert_array_equal(hot[0], got[0])
    # each calibrated rate's 1 sigma, as apply --stderr writes it
    same, sigma = gyrocal.apply(cal, rates, temp_c=[25.0, 40.0], stderr=True)
    np.testing.assert_array_equal(same, got)
    assert sigma.shape == (2, 3) and np.all(sigma > 0) and np.all(sigma < 0.1)
    # the 13.6 deg/s row carries the scale's uncertainty too
    assert sigma[0, 0] > sigma[1, 0]
    with pytest.raises(ValueError, match="covariance"):
        gyrocal.apply(lab, rates, temp_c=[25.0, 40.0], stderr=True)
    with pytest.raises(ValueError):
        gyrocal.fit(tmp_path / "missing.toml")


def test_apply_with_a_hysteresis_term_needs_the_sample_rate():
    # a calibration whose bias depends on the temperature's rate: B(T) = 0, h = -0.1 deg/s
    # per degC/min over a 60 s window
    ident = {"sensitivity": [1.0], "bias_dps": [0.0]}
    cal = {"format": "gyrocal-calibration/1", "method": "joint", "temp_range_c": [0.0, 40.0],
           "temp_rate_window_s": 60.0,
           "axes": {"x": dict(ident, bias_dps_per_c_per_min=-0.1), "y": ident, "z": ident}}
    n = 1200
    temp = 30.0 - np.arange(n) / 60.0  # cooling at 1 degC/min, 1 Hz
    rates = np.zeros((n, 3))
    with pytest.raises(ValueError, match="rate_hz"):
        gyrocal.apply(cal, rates, temp_c=temp)
    out = gyrocal.apply(cal, rates, temp_c=temp, rate_hz=1.0)
    # settled on the ramp: - h * (-1 degC/min) = -0.1 deg/s on x, nothing elsewhere
    assert abs(out[-1, 0] + 0.1) < 1e-4 and out[0, 0] == 0.0
    np.testing.assert_array_equal(out[:, 1:], 0.0)


def test_plot_draws_the_curve_with_its_interval():
    plt = pytest.importorskip("matplotlib.pyplot")
    r = gyrocal.allan(rng.standard_normal(5000), rate=10.0)
    ax = r.plot()
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    line = ax.lines[0]
    np.testing.assert_allclose(line.get_xdata(), r.tau)
    np.testing.assert_allclose(line.get_ydata(), r.dev)
    plt.close("all")


def test_numpy_input_is_read_in_place():
    # a float64 contiguous array goes to Rust as it is: no copy is made by the wrapper
    y = rng.standard_normal(1000)
    assert gyrocal._f64(y) is y or np.shares_memory(gyrocal._f64(y), y)


def test_noise_on_a_real_sensor_is_the_command_line_result(tmp_path):
    # the ADIS16405 recording of ../shared/realdata (int16 counts at 100 Hz)
    here = os.path.dirname(os.path.abspath(__file__))
    npz = os.path.join(here, "..", "..", "..", "..", "shared", "realdata", "adis16405_run1.npz")
    exe = gyrocal_binary()
    if not os.path.exists(npz) or exe is None:
        pytest.skip("no ../shared/realdata or no gyrocal binary")
    z = np.load(npz)
    rate = float(z["rate_hz"])
    y = z["gyro_counts"][:, 0].astype(float) * float(z["lsb_dps"])
    p = tmp_path / "gx.npy"
    np.save(p, y)
    out = tmp_path / "n.json"
    subprocess.run([exe, "noise", str(p), "--rate", str(rate), "--json", str(out)], check=True,
                   capture_output=True)
    cli = json.loads(out.read_text())["series"][0]
    rec = gyrocal.noise(y, rate)
    for k in ("arw_deg_per_sqrt_h", "arw_deg_per_sqrt_h_stderr", "bias_instability_deg_per_h",
              "recommended_window_s", "fit_tau_range_s"):
        assert rec[k] == cli[k], k
    np.testing.assert_array_equal(rec["allan"]["oadev_dps"], cli["allan"]["oadev_dps"])
    r = gyrocal.allan(y, rate)
    np.testing.assert_array_equal(r.dev, cli["allan"]["oadev_dps"])
    assert rec["dead_reckoning"] == cli["dead_reckoning"]
    # the attitude-filter parameters: the same dict from the record as export gives
    fj = tmp_path / "filter.json"
    subprocess.run([exe, "export", "--noise", str(out), "--format", "filter-json",
                    "--filter-rate-hz", "10", "--out", str(fj)], check=True, capture_output=True)
    exported = json.loads(fj.read_text())
    mine = gyrocal.filter_params(rec, rate_hz=10)["axes"][0]
    theirs = dict(exported["axes"][0])
    mine.pop("column")
    theirs.pop("column")
    assert mine == theirs
    assert gyrocal.filter_params(json.loads(out.read_text()), rate_hz=10) == exported


def test_gaps_are_refused_by_default_and_tolerated_on_request():
    y = rng.standard_normal(4000)
    y[1234] = np.nan
    with pytest.raises(ValueError, match="sample 1234 is NaN"):
        gyrocal.allan(y, rate=10.0)
    with pytest.raises(ValueError, match="adev and oadev only"):
        gyrocal.allan(y, rate=10.0, stat="mdev", allow_gaps=True)
    r = gyrocal.allan(y, rate=10.0, allow_gaps=True)
    # the command line's gap rule: intervals from the longest unbroken stretch's noise type
    assert np.all(np.isfinite(r.ci_low)) and np.all(np.isfinite(r.dev))
    # one missing sample in 4000 barely moves white-noise OADEV
    full = gyrocal.allan(np.nan_to_num(y), rate=10.0)
    np.testing.assert_allclose(r.dev[:5], full.dev[:5], rtol=0.02)
    yi = y.copy()
    yi[10] = np.inf
    with pytest.raises(ValueError, match="sample 10 is inf"):
        gyrocal.allan(yi, rate=10.0, allow_gaps=True)


def test_allow_gaps_is_the_command_lines_rule(tmp_path):
    exe = gyrocal_binary()
    if exe is None:
        pytest.skip("no gyrocal binary (set GYROCAL_BIN or cargo build --release)")
    rng = np.random.default_rng(3)
    n = 20000
    t = np.arange(n) / 50.0
    g = 0.02 * rng.standard_normal((n, 3))
    keep = np.ones(n, bool)
    keep[5000:5040] = keep[12000:12300] = False
    path = tmp_path / "gapped.csv"
    with open(path, "w") as f:
        f.write("time_s,gx_dps,gy_dps,gz_dps\n")
        for k in np.flatnonzero(keep):
            f.write(f"{t[k]:.2f},{g[k, 0]:.6f},{g[k, 1]:.6f},{g[k, 2]:.6f}\n")
    s = gyrocal.read(path, allow_gaps=True)
    assert np.isnan(s["gx_dps"]).sum() == 340
    r = gyrocal.allan(s["gx_dps"], rate=s.rate_hz, allow_gaps=True)
    cli = subprocess.run([exe, "allan", str(path), "--allow-gaps", "--column", "gx_dps",
                          "--json", "-"], capture_output=True, text=True, check=True)
    c = json.loads(cli.stdout)["series"][0]
    np.testing.assert_array_equal(r.tau, c["tau_s"])
    np.testing.assert_array_equal(r.dev, c["dev"])
    np.testing.assert_array_equal(r.ci_high, [np.nan if v is None else v for v in c["ci_high"]])
    assert np.all(np.isfinite(r.ci_low)), "intervals at every tau"


def test_noise_file_is_the_command_lines_noise_json(tmp_path):
    exe = gyrocal_binary()
    if exe is None:
        pytest.skip("no gyrocal binary (set GYROCAL_BIN or cargo build --release)")
    log = tmp_path / "static.csv"
    subprocess.run([exe, "simulate", "session", "--out", str(log), "--duration-s", "600",
                    "--rate-hz", "50", "--temp-c", "20", "--temp-end-c", "24"],
                   capture_output=True, check=True)
    mine = gyrocal.noise_file(log)
    cli = subprocess.run([exe, "noise", str(log), "--json", "-"], capture_output=True,
                         text=True, check=True)
    theirs = json.loads(cli.stdout)
    warnings = mine.pop("warnings")
    assert mine == theirs
    # the log warms by 4 degC: the temperature summary and its warning, as the CLI's
    assert theirs["temperature"]["drift_c"] > 3
    assert any("drifts by" in w for w in warnings)
    assert [s["column"] for s in mine["series"]] == ["gx_dps", "gy_dps", "gz_dps"]
