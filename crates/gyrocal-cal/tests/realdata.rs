//! Calibration on real recordings from `../shared/realdata` (read its README; the CATS file
//! is not in the repository, its licence is not ours):
//! * the CATS tag's motionless period (25.5 h at 1 Hz, 16.3 -> 4.8 -> 16.3 degC, mrad/s): a
//!   bias-only calibration from one temperature ramp, its prediction of the other half, the
//!   y axis's bias slope, and the thermal lag between cooling and warming;
//! * the imucal session (raw counts at 204.8 Hz, six static poses and a 360 deg hand turn
//!   about each axis, no temperature): sensitivity and bias against imucal's own result.

#[path = "../../../tests-support/realdata.rs"]
mod support;

use gyrocal_cal::{calibrate, load_sessions, FitOptions, Manifest};
use gyrocal_model::Calibration;
use std::path::Path;
use support::{imucal_parts, npz_f64, realdata};

use gyrocal_testkit::TempDir as Dir;

/// The CATS period.
struct Cats {
    /// Time, s.
    t: Vec<f64>,
    /// Rates x y z, mrad/s.
    g: [Vec<f64>; 3],
    /// Temperature, degC.
    temp: Vec<f64>,
}

fn cats() -> Option<Cats> {
    let zip = std::fs::read(realdata("cats_tag_period1_1hz.npz")?).unwrap();
    let f = |n: &str| npz_f64(&zip, n);
    Some(Cats {
        t: f("t_s.npy"),
        g: [f("gx_mrad_s.npy"), f("gy_mrad_s.npy"), f("gz_mrad_s.npy")],
        temp: f("temp_c.npy"),
    })
}

const DPS_PER_MRAD_S: f64 = 0.18 / std::f64::consts::PI;

/// Rows `range` of the CATS period as a CSV in mrad/s and a manifest of one static
/// session, as a user would write them.
fn cats_campaign(dir: &Path, name: &str, range: std::ops::Range<usize>) -> Manifest {
    cats_sessions(dir, name, &[range])
}

/// Each of `ranges` of the CATS period as a static session of one manifest.
fn cats_sessions(dir: &Path, name: &str, ranges: &[std::ops::Range<usize>]) -> Manifest {
    let Cats { t, g, temp } = cats().unwrap();
    let mut toml = String::from(
        "rate_unit = \"mrad/s\"\ncolumns = [\"gx_mrad_s\", \"gy_mrad_s\", \"gz_mrad_s\"]\n",
    );
    for (k, range) in ranges.iter().enumerate() {
        let mut csv = String::from("time_s,gx_mrad_s,gy_mrad_s,gz_mrad_s,temp_c\n");
        for i in range.clone() {
            csv.push_str(&format!(
                "{},{},{},{},{}\n",
                t[i], g[0][i], g[1][i], g[2][i], temp[i]
            ));
        }
        std::fs::write(dir.join(format!("{name}{k}.csv")), csv).unwrap();
        toml.push_str(&format!(
            "[[session]]\nfile = \"{name}{k}.csv\"\ntrue_rate_dps = [0.0, 0.0, 0.0]\n"
        ));
    }
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, toml).unwrap();
    Manifest::load(&path).unwrap()
}

/// RMS over 10-minute means (white noise averaged away) of `v`.
fn rms_of_10min_means(v: &[f64]) -> f64 {
    let m: Vec<f64> = v
        .chunks_exact(600)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    (m.iter().map(|x| x * x).sum::<f64>() / m.len() as f64).sqrt()
}

#[test]
fn cats_first_half_bias_fit_predicts_the_second_half() {
    let Some(Cats { g, temp, .. }) = cats() else {
        return;
    };
    let d = Dir::new("half");
    let n = temp.len();
    let m = cats_campaign(&d.0, "first", 0..n / 2);
    let s = load_sessions(&m).unwrap();
    assert!(s.len() > 10, "the ramp is cut into bins: {}", s.len());
    let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
    assert_eq!(r.file.method, gyrocal_cal::Method::BiasOnly);
    assert!(r.file.sensitivity_source.is_some());
    let model = r.file.model().unwrap();
    let mut ratios = Vec::new();
    for (axis, ga) in g.iter().enumerate() {
        let first_mean = ga[..n / 2].iter().sum::<f64>() / (n / 2) as f64 * DPS_PER_MRAD_S;
        let (mut fitted, mut constant) = (Vec::new(), Vec::new());
        for i in n / 2..n {
            let reading = ga[i] * DPS_PER_MRAD_S;
            let (t, _) = model.temp_point(temp[i]);
            let mut m3 = [0.0; 3];
            m3[axis] = reading;
            fitted.push(model.axes[axis].apply3_at(axis, m3, t));
            constant.push(reading - first_mean);
        }
        let ratio = rms_of_10min_means(&fitted) / rms_of_10min_means(&constant);
        eprintln!(
            "axis {axis}: second-half bias error {:.4} deg/s with B(T) from the first half, {:.4} deg/s with its constant mean (ratio {ratio:.2})",
            rms_of_10min_means(&fitted),
            rms_of_10min_means(&constant)
        );
        ratios.push(ratio);
    }
    // y and z follow temperature (0.02 and 0.007 deg/s per degC); the first half's fast
    // cool-down shows x a slope its slow warm-up does not have: thermal lag, which the
    // full period flags (below)
    assert!(ratios[1] < 0.7, "y: {ratios:?}");
    assert!(ratios[2] < 0.7, "z: {ratios:?}");
}

#[test]
fn cats_period_y_bias_slope_with_its_stderr_and_the_thermal_lag() {
    let Some(Cats { temp, .. }) = cats() else {
        return;
    };
    let d = Dir::new("full");
    let m = cats_campaign(&d.0, "cats", 0..temp.len());
    let s = load_sessions(&m).unwrap();
    let warm = s
        .iter()
        .filter(|u| u.ramp.is_some_and(|r| r.direction > 0))
        .count();
    let cool = s
        .iter()
        .filter(|u| u.ramp.is_some_and(|r| r.direction < 0))
        .count();
    assert!(
        warm >= 10 && cool >= 10,
        "warming {warm}, cooling {cool} bins"
    );
    let r = calibrate(
        &m,
        &s,
        &FitOptions {
            order_bias: Some(1),
            ..FitOptions::default()
        },
    )
    .unwrap();
    let y = &r.file.axes["y"];
    let (slope, se) = (y.bias_dps[1], y.bias_stderr_dps[1].unwrap());
    let slope_mrad = slope / DPS_PER_MRAD_S;
    eprintln!(
        "y bias slope {slope_mrad:.3} ± {:.3} mrad/s per degC",
        se / DPS_PER_MRAD_S
    );
    // the README's "roughly 0.45 mrad/s per degC"
    assert!((0.3..0.6).contains(&slope_mrad), "{slope_mrad}");
    assert!(se > 0.0 && slope > 5.0 * se, "slope {slope} se {se}");
    let lag = r.file.thermal_lag.as_ref().expect("a thermal-lag check");
    for (axis, l) in lag {
        eprintln!("{axis}: {}", l.summary());
        assert_eq!(l.compared, "warming - cooling");
        assert!(l.overlap_c[1] - l.overlap_c[0] > 5.0, "{l:?}");
    }
    // cooling took an hour, warming half a day: x and y disagree beyond the noise, and a
    // term in the temperature's rate of change lowers their held-out error (by 2x and
    // 3.6x on this recording), after which what is left is within the noise
    for axis in ["x", "y"] {
        let h = lag[axis]
            .hysteresis
            .as_ref()
            .expect("x and y flagged: the term tried");
        eprintln!("{axis}: {}", h.summary());
        assert!(h.adopted, "{h:?}");
        assert!(h.held_out_rms_dps[1] < 0.7 * h.held_out_rms_dps[0], "{h:?}");
        let [coef, se] = h.bias_dps_per_c_per_min;
        assert!(coef.abs() > 5.0 * se, "{h:?}");
        assert_eq!(
            r.file.axes.get(axis).unwrap().bias_dps_per_c_per_min,
            Some(coef)
        );
        assert!(!lag[axis].significant, "{:?}", lag[axis]);
    }
    assert!(lag["z"].hysteresis.is_none(), "z was not flagged");
    assert!(r.file.temp_rate_window_s.is_some());
    assert!(r
        .warnings
        .iter()
        .any(|w| w.contains("thermal-hysteresis term") && w.contains("used")));
}

/// The imucal session as a campaign: its six poses static, each turn a known angle of
/// `turn_deg` about its axis (imucal's own convention is −360°; the sensor's frame says
/// +360°), the turns in `keep_turns` only.
fn imucal_campaign(d: &Dir, turn_deg: f64, keep_turns: &[&str]) -> Option<Manifest> {
    let dir = realdata("imucal_ferraris")?;
    let csv = dir.join("annotated_session.csv");
    let mut segs = String::new();
    for (part, [a, b]) in imucal_parts(&csv) {
        let axis = ["x_rot", "y_rot", "z_rot"].iter().position(|p| *p == part);
        let truth = match axis {
            Some(_) if !keep_turns.contains(&part.as_str()) => continue,
            Some(k) => {
                let mut deg = [0.0; 3];
                deg[k] = turn_deg;
                format!("true_angle_deg = {deg:?}")
            }
            None => "true_rate_dps = [0.0, 0.0, 0.0]".into(),
        };
        segs.push_str(&format!(
            "  {{ rows = [{a}, {b}], {truth}, label = \"{part}\" }},\n"
        ));
    }
    let toml = format!(
        "rate_unit = \"counts\"\ncounts_per_dps = 16.4\ncolumns = [\"gyr_x\", \"gyr_y\", \"gyr_z\"]\nrate_hz = 204.8\n[[session]]\nfile = \"{}\"\nsegments = [\n{segs}]\n",
        csv.display()
    );
    let path = d.0.join("imucal.toml");
    std::fs::write(&path, toml).unwrap();
    Some(Manifest::load(&path).unwrap())
}

const ALL_TURNS: [&str; 3] = ["x_rot", "y_rot", "z_rot"];

#[test]
fn imucal_turns_give_its_sensitivity_and_bias() {
    let d = Dir::new("imucal");
    let Some(m) = imucal_campaign(&d, 360.0, &ALL_TURNS) else {
        return;
    };
    let s = load_sessions(&m).unwrap();
    assert_eq!(s.len(), 9);
    let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
    assert_eq!(r.file.temp_range_c, None);
    // imucal_result.json: K_g counts per deg/s and b_g counts
    let k_g = [16.67769558952488, 16.187895200550262, 16.253362639451936];
    let b_g = [1.960686204431737, -4.472837741243746, -3.6511794138670477];
    for (axis, name) in ["x", "y", "z"].iter().enumerate() {
        let a = &r.file.axes[*name];
        let (sens, bias) = (a.sensitivity[0], a.bias_dps[0]);
        let counts_per_dps = 16.4 / sens;
        eprintln!(
            "{name}: {counts_per_dps:.3} counts per deg/s (imucal {:.3}), bias {bias:.4} deg/s (imucal {:.4})",
            k_g[axis],
            b_g[axis] / k_g[axis]
        );
        assert!(
            (counts_per_dps / k_g[axis] - 1.0).abs() < 0.005,
            "{name}: {counts_per_dps} vs {}",
            k_g[axis]
        );
        assert!(
            (bias - b_g[axis] / k_g[axis]).abs() < 0.05,
            "{name}: {bias}"
        );
    }
    for rep in r
        .file
        .sessions
        .iter()
        .filter(|x| x.true_angle_deg.is_some())
    {
        let (t, after) = (rep.true_angle_deg.unwrap(), rep.angle_after_deg.unwrap());
        for k in (0..3).filter(|&k| t[k] != 0.0) {
            assert!((after[k] - t[k]).abs() < 0.5, "{}: {after:?}", rep.name());
        }
    }
}

/// imucal's gyro matrix K_g·R_g (counts per deg/s, true rate to raw counts) in
/// imucal_result.json, rows x, y, z; its turns are −360°, so R_g's diagonal is near −1.
const IMUCAL_K_G_R_G: [[f64; 3]; 3] = [
    [-16.6762676, -0.0102439420, 0.218002478],
    [0.0891257444, -16.1759080, -0.616447590],
    [-0.213674981, 0.593368864, -16.2411223],
];
const IMUCAL_K_G: [f64; 3] = [16.67769558952488, 16.187895200550262, 16.253362639451936];

/// Inverse of a 3×3 matrix by cofactors.
fn inverse3(a: [[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let c = |r: usize, k: usize| {
        let (r1, r2, k1, k2) = ((r + 1) % 3, (r + 2) % 3, (k + 1) % 3, (k + 2) % 3);
        a[r1][k1] * a[r2][k2] - a[r1][k2] * a[r2][k1]
    };
    let det: f64 = (0..3).map(|k| a[0][k] * c(0, k)).sum();
    let mut inv = [[0.0; 3]; 3];
    for (r, row) in inv.iter_mut().enumerate() {
        for (k, v) in row.iter_mut().enumerate() {
            *v = c(k, r) / det;
        }
    }
    inv
}

#[test]
fn imucal_matrix_gives_its_full_gyro_matrix() {
    let d = Dir::new("imucal-matrix");
    let Some(m) = imucal_campaign(&d, -360.0, &ALL_TURNS) else {
        return;
    };
    let s = load_sessions(&m).unwrap();
    let opts = FitOptions {
        model: gyrocal_cal::Model::Matrix,
        ..FitOptions::default()
    };
    let r = calibrate(&m, &s, &opts).unwrap();
    // calibrated = A · measured − B with measured = counts / 16.4, so the matrix that takes
    // a true rate to counts is 16.4 · A⁻¹
    let mut a = [[0.0; 3]; 3];
    for (i, name) in ["x", "y", "z"].iter().enumerate() {
        let ax = &r.file.axes[*name];
        a[i] = [0, 1, 2].map(|j| {
            if j == i {
                ax.sensitivity[0]
            } else {
                ax.cross_axis[j]
            }
        });
        for j in (0..3).filter(|&j| j != i) {
            let se = ax.cross_axis_stderr[j].expect("every turn is present");
            assert!(se > 0.0 && se < 1e-3, "{name}{j}: stderr {se}");
        }
    }
    let inv = inverse3(a);
    for i in 0..3 {
        for j in 0..3 {
            let ours = 16.4 * inv[i][j];
            let theirs = IMUCAL_K_G_R_G[i][j];
            eprintln!("[{i}][{j}] {ours:.5} imucal {theirs:.5}");
            if i == j {
                assert!(
                    (ours / theirs - 1.0).abs() < 0.005,
                    "[{i}][{j}] {ours} vs {theirs}"
                );
            } else {
                // off the diagonal in R_g's units (imucal's reach 0.038)
                let d = (ours - theirs) / IMUCAL_K_G[i];
                assert!(d.abs() < 0.005, "[{i}][{j}] {ours} vs {theirs}");
            }
        }
    }
}

/// The CATS period split at `cut_c`: the runs (30 min or longer) of rows on one side, as
/// the sessions of a bias-only fit, and the rows of the other side, held out.
fn cats_split(d: &Dir, temp: &[f64], cut_c: f64, fit_warm: bool) -> (Manifest, Vec<usize>) {
    let n = temp.len();
    let fitted = |i: usize| (temp[i] >= cut_c) == fit_warm;
    let mut ranges = Vec::new();
    let mut start = None;
    for i in 0..=n {
        match (i < n && fitted(i), start) {
            (true, None) => start = Some(i),
            (false, Some(a)) => {
                if i - a >= 1800 {
                    ranges.push(a..i);
                }
                start = None;
            }
            _ => {}
        }
    }
    let m = cats_sessions(&d.0, &format!("cut{cut_c}{fit_warm}"), &ranges);
    (m, (0..n).filter(|&i| !fitted(i)).collect())
}

#[test]
fn a_fit_on_part_of_a_ramp_predicts_the_rest_better_extrapolated_than_clamped() {
    use gyrocal_model::Extrapolation;
    let Some(Cats { g, temp, .. }) = cats() else {
        return;
    };
    let d = Dir::new("extrapolation");
    // mean square of the held-out 10-minute means per axis: clamped, the default
    let (mut clamp_sq, mut default_sq, mut cases) = ([0.0; 3], [0.0; 3], 0.0);
    for cut_c in [8.0, 10.0, 12.0] {
        for fit_warm in [true, false] {
            let (m, held) = cats_split(&d, &temp, cut_c, fit_warm);
            let s = load_sessions(&m).unwrap();
            let r = calibrate(&m, &s, &FitOptions::default()).unwrap();
            assert_eq!(
                (r.file.extrapolation, r.file.extrapolation_margin_c),
                (
                    gyrocal_cal::ExtrapolationPolicy::Linear,
                    Some(gyrocal_cal::DEFAULT_MARGIN_C)
                )
            );
            let linear = r.file.model().unwrap();
            let clamp = Calibration {
                extrapolation: Extrapolation::Clamp,
                ..linear
            };
            let [lo, hi] = linear.temp_range_c;
            let beyond = held
                .iter()
                .map(|&i| (temp[i] - hi).max(lo - temp[i]))
                .fold(0.0, f64::max);
            let mut line =
                format!("fit {lo:.1} .. {hi:.1} degC, predict up to {beyond:.1} degC beyond:");
            for (axis, ga) in g.iter().enumerate() {
                let err = |cal: &Calibration| {
                    let v: Vec<f64> = held
                        .iter()
                        .map(|&i| {
                            let mut m3 = [0.0; 3];
                            m3[axis] = ga[i] * DPS_PER_MRAD_S;
                            cal.apply(m3, temp[i]).rate_dps[axis]
                        })
                        .collect();
                    rms_of_10min_means(&v)
                };
                let (c, l) = (err(&clamp), err(&linear));
                clamp_sq[axis] += c * c;
                default_sq[axis] += l * l;
                line.push_str(&format!(" {} {c:.4} -> {l:.4}", ["x", "y", "z"][axis]));
            }
            eprintln!("{line} deg/s (clamped -> linear)");
            cases += 1.0;
        }
    }
    let rms = |sq: [f64; 3]| sq.map(|v| (v / cases).sqrt());
    let (c, l) = (rms(clamp_sq), rms(default_sq));
    eprintln!("over the splits: clamped {c:.4?}, linear {l:.4?} deg/s");
    // y and z follow temperature: the slope the data showed carries beyond the range; x's
    // error is thermal lag, which no function of temperature removes
    assert!(l[1] < 0.7 * c[1], "y: {l:?} vs {c:?}");
    assert!(l[2] < 0.9 * c[2], "z: {l:?} vs {c:?}");
    assert!(l[0] < 1.05 * c[0], "x: {l:?} vs {c:?}");
}
