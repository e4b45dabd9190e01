//! Builds the HTML, figures and tables.

use crate::{ReportInput, Verdict};
use gyrocal_cal::{equation, fmt_pm, fmt_sig, mean, CalFile, Session, AXES};
use gyrocal_filter::MovingAverage;
use gyrocal_model::Calibration;
use gyrocal_noise::{NoiseFit, Term, TERMS};
use gyrocal_plot::{Axis, Figure, Series, PALETTE};
use gyrocal_stats::Row;
use std::fmt::Write;

pub struct Built {
    pub html: String,
    pub figures: Vec<(String, String)>,
    pub tables: Vec<(String, String)>,
    pub verdicts: Vec<Verdict>,
    pub anomalies: Vec<String>,
}

const W: f64 = 900.0;
const H: f64 = 600.0;

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Allan deviation with intervals, the fitted curve, and each term's line for the first
/// series.
pub fn allan_figure(title: &str, fits: &[(&str, &[Row], &NoiseFit)]) -> Figure {
    let mut fig = Figure::new(
        title,
        Axis::log("averaging time τ (s)"),
        Axis::log("overlapping Allan deviation σ(τ) (deg/s)"),
    );
    for (k, (col, rows, f)) in fits.iter().enumerate() {
        let c = PALETTE[k % PALETTE.len()];
        let pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.tau_s, r.dev)).collect();
        let bars = rows
            .iter()
            .map(|r| (r.ci_low.unwrap_or(r.dev), r.ci_high.unwrap_or(r.dev)))
            .collect();
        fig.series.push(
            Series::measured(&format!("{col} measured (68 % CI)"), pts, Some(bars)).with_color(c),
        );
        let [lo, hi] = f.fit_tau_range_s;
        let grid: Vec<f64> = (0..=80)
            .map(|i| (lo.ln() + (hi / lo).ln() * i as f64 / 80.0).exp())
            .collect();
        fig.series.push(
            Series::line(
                &format!("{col} fitted model (fit range)"),
                grid.iter().map(|&t| (t, f.avar(t).sqrt())).collect(),
            )
            .with_color(c),
        );
        if fits.len() == 1 {
            let mut k = 3;
            for &t in &TERMS {
                if f.get(t).value.is_some() {
                    fig.series.push(
                        Series::dashed(
                            t.name(),
                            grid.iter()
                                .map(|&x| (x, f.term_avar(t, x).sqrt()))
                                .collect(),
                        )
                        .with_color(PALETTE[k % PALETTE.len()]),
                    );
                    k += 1;
                }
            }
            for (j, g) in f.gauss_markov.iter().enumerate() {
                fig.series.push(
                    Series::dashed(
                        &format!("Gauss-Markov T = {} s", fmt_sig(g.tau_c_s)),
                        grid.iter()
                            .map(|&x| (x, f.gauss_markov_avar(j, x).sqrt()))
                            .collect(),
                    )
                    .with_color(PALETTE[k % PALETTE.len()]),
                );
                k += 1;
            }
        }
    }
    fig
}

struct Doc {
    body: String,
    figures: Vec<(String, String)>,
    tables: Vec<(String, String)>,
}

impl Doc {
    fn h2(&mut self, t: &str) {
        let _ = writeln!(self.body, "<h2>{}</h2>", esc(t));
    }
    fn p(&mut self, html: &str) {
        let _ = writeln!(self.body, "<p>{html}</p>");
    }
    fn figure(&mut self, name: &str, fig: &Figure, caption: &str) {
        let svg = fig.to_svg(W, H);
        let n = self.figures.len() + 1;
        let _ = writeln!(
            self.body,
            "<figure id=\"fig-{name}\" data-figure=\"{name}\">{}<figcaption>Figure {n}. {}</figcaption></figure>",
            svg.trim_start_matches(|c| c != '<'),
            esc(caption)
        );
        self.figures.push((name.to_string(), svg));
    }
    /// A table in the page and as CSV.
    fn table(&mut self, name: &str, header: &[&str], rows: &[Vec<String>]) {
        let _ = write!(self.body, "<table data-table=\"{name}\"><thead><tr>");
        for h in header {
            let _ = write!(self.body, "<th>{}</th>", esc(h));
        }
        let _ = write!(self.body, "</tr></thead><tbody>");
        for r in rows {
            let _ = write!(self.body, "<tr>");
            for c in r {
                let _ = write!(self.body, "<td>{}</td>", esc(c));
            }
            let _ = write!(self.body, "</tr>");
        }
        let _ = writeln!(self.body, "</tbody></table>");
        let mut csv = header
            .iter()
            .map(|h| csv_field(h))
            .collect::<Vec<_>>()
            .join(",")
            + "\n";
        for r in rows {
            csv.push_str(&r.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(","));
            csv.push('\n');
        }
        self.tables.push((name.to_string(), csv));
    }
}

fn csv_field(s: &str) -> String {
    if s.contains(',') || s.contains('"') {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn kind(s: &Session) -> String {
    if let Some(deg) = s.true_angle_deg() {
        let parts: Vec<String> = AXES
            .iter()
            .zip(deg)
            .filter(|(_, v)| *v != 0.0)
            .map(|(a, v)| format!("{v} deg about {a}"))
            .collect();
        format!("turn by {}", parts.join(", "))
    } else if s.ramp.is_some() {
        "static, temperature ramp bin".into()
    } else if s.is_static() {
        "static".into()
    } else {
        let r = s.true_rate_dps();
        let parts: Vec<String> = AXES
            .iter()
            .zip(r)
            .filter(|(_, v)| *v != 0.0)
            .map(|(a, v)| format!("{v} deg/s about {a}"))
            .collect();
        format!("rotation {}", parts.join(", "))
    }
}

fn pm(v: Option<f64>, se: Option<f64>) -> String {
    match (v, se) {
        (Some(v), Some(s)) => fmt_pm(v, s),
        (Some(v), None) => fmt_sig(v),
        _ => "not identifiable".into(),
    }
}

/// Every `k`-th point so a series has at most `max` points.
fn decimate(v: &[f64], rate_hz: f64, max: usize) -> Vec<(f64, f64)> {
    let k = v.len().div_ceil(max.max(1)).max(1);
    v.iter()
        .enumerate()
        .step_by(k)
        .map(|(i, &y)| (i as f64 / rate_hz, y))
        .collect()
}

fn calibrated(s: &Session, cal: &Calibration, axis: usize) -> Vec<f64> {
    (0..s.len())
        .map(|k| {
            cal.apply(
                [s.rate_dps[0][k], s.rate_dps[1][k], s.rate_dps[2][k]],
                s.temp_c[k],
            )
            .rate_dps[axis]
        })
        .collect()
}

fn moving_average(v: &[f64], window: usize) -> Vec<f64> {
    match MovingAverage::<f64, 65536>::new(window.clamp(1, 65536)) {
        Ok(mut f) => v.iter().map(|&x| f.push(x)).collect(),
        Err(_) => v.to_vec(),
    }
}

fn std_dev(v: &[f64]) -> f64 {
    gyrocal_cal::variance(v).sqrt()
}

pub fn build(inp: &ReportInput) -> Built {
    let cal = inp.cal;
    let mut w = Writer {
        inp,
        d: Doc {
            body: String::new(),
            figures: Vec::new(),
            tables: Vec::new(),
        },
        model: cal.model().unwrap_or(Calibration {
            temp_range_c: gyrocal_cal::UNBOUNDED_C,
            extrapolation: gyrocal_model::Extrapolation::Clamp,
            axes: [gyrocal_model::AxisCal::IDENTITY; 3],
            rate_term: None,
        }),
        sensor: inp
            .manifest
            .sensor
            .clone()
            .unwrap_or_else(|| "(sensor not named in the manifest)".into()),
        anomalies: Vec::new(),
        verdicts: Vec::new(),
    };
    w.describe();
    w.allan();
    w.attitude_filter();
    w.temperature();
    w.calibration_tables();
    w.verification();
    w.anomalies_found();
    w.conclusions();
    let Writer {
        d,
        sensor,
        anomalies,
        verdicts,
        ..
    } = w;
    let html = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>Gyroscope characterization and calibration — {}</title>\n<style>{}</style></head>\n<body>\n<h1>Gyroscope characterization and calibration</h1>\n<p class=\"meta\">{} · {} · generated by {}</p>\n{}\n</body></html>\n",
        esc(&sensor),
        CSS,
        esc(&sensor),
        esc(&format!("method {}", cal.title())),
        esc(&inp.generator),
        d.body
    );
    Built {
        html,
        figures: d.figures,
        tables: d.tables,
        verdicts,
        anomalies,
    }
}

/// The report as it is written, section by section: the document so far, the calibration
/// model the sections evaluate, and the verdicts and anomalies they add.
struct Writer<'a> {
    inp: &'a ReportInput<'a>,
    d: Doc,
    model: Calibration,
    sensor: String,
    anomalies: Vec<String>,
    verdicts: Vec<Verdict>,
}

impl Writer<'_> {
    /// Section 1: the test description, the set-up and the sessions.
    fn describe(&mut self) {
        let inp = self.inp;
        let cal = inp.cal;
        let sensor = &self.sensor;
        let d = &mut self.d;
        // 1. description and set-up
        d.h2("1. Test description and set-up");
        d.p(&format!(
            "Characterization and temperature calibration of the gyroscope <b>{}</b>, following the lab procedure (Allan variance characterization, then static and rotation sessions at several temperatures). Campaign manifest: <code>{}</code>. Calibration reported: method <b>{}</b>{}.",
            esc(sensor),
            esc(&inp.manifest.path.display().to_string()),
            esc(cal.title()),
            if cal.method == gyrocal_cal::Method::Joint { " (joint weighted least squares over all samples; the lab procedure's own steps are shown beside it)" } else { "" }
        ));
        for (k, v) in &inp.manifest.metadata {
            d.p(&format!("<b>{}</b>: {}", esc(k), esc(v)));
        }
        d.p("Set-up: an STM32L476RG Nucleo acts as the on-board computer, reading the IIM-42652 over I2C (two 4.7 kΩ pull-ups) and streaming to the PC; static sessions at ambient, night, freezer and halogen-lamp temperatures; rotation sessions on a rotating platform at a known rate.");
        let temps: Vec<f64> = inp.sessions.iter().map(Session::mean_temp_c).collect();
        let rows: Vec<Vec<String>> = inp
            .sessions
            .iter()
            .map(|s| {
                vec![
                    s.name(),
                    kind(s),
                    s.len().to_string(),
                    format!("{}", s.rate_hz),
                    format!("{:.1}", s.len() as f64 / s.rate_hz),
                    if s.has_temp {
                        format!("{:.2}", s.mean_temp_c())
                    } else {
                        "-".into()
                    },
                    s.entry.ref_temp_c.map_or("-".into(), |t| format!("{t:.2}")),
                ]
            })
            .collect();
        d.table(
            "sessions",
            &[
                "session",
                "kind",
                "samples",
                "rate (Hz)",
                "duration (s)",
                "mean temp_c (°C)",
                "reference thermometer (°C)",
            ],
            &rows,
        );
        match cal.temp_range_c {
            Some([lo, hi]) => d.p(&format!(
                "{} sessions from {:.1} °C to {:.1} °C. Calibrated temperature range (the samples' extremes; apply clamps outside it): {lo:.2} … {hi:.2} °C.",
                inp.sessions.len(),
                temps.iter().cloned().fold(f64::INFINITY, f64::min),
                temps.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
            )),
            None => d.p(&format!(
                "{} sessions without a temperature column: a calibration at one temperature, constant S and B per axis, applied without temp_c.",
                inp.sessions.len()
            )),
        }
        if let Some(src) = &cal.sensitivity_source {
            d.p(&format!(
                "<b>Bias-only calibration.</b> No rotation measured the sensitivity: B(T) is fitted per axis with S(T) given, from {}.",
                esc(src)
            ));
        }
    }

    /// Section 2: the Allan variance characterization of the long static log (noise terms, fit, window).
    fn allan(&mut self) {
        let inp = self.inp;
        let d = &mut self.d;
        let anomalies = &mut self.anomalies;
        let verdicts = &mut self.verdicts;
        // 2. Allan characterization
        d.h2("2. Allan variance characterization");
        if inp.noise.is_empty() {
            d.p("No long static log was given (<code>--static LONG_LOG</code>): the noise terms and the averaging window are not characterized in this report.");
            for (what, limit, unit) in [
                (
                    "angle random walk",
                    inp.requirements.max_arw_deg_per_sqrt_h,
                    "deg/√h",
                ),
                (
                    "bias instability",
                    inp.requirements.max_bias_instability_deg_per_h,
                    "deg/h",
                ),
            ] {
                verdicts.push(Verdict {
                    requirement: format!("{what} ≤ {limit} {unit}"),
                    measured: "not evaluated: no long static log (--static LONG_LOG)".into(),
                    pass: false,
                    evaluated: false,
                });
            }
        } else {
            d.p(&format!(
                "Long static log <code>{}</code>: {} samples at {} Hz ({:.2} h). Overlapping Allan deviation at octave τ with 68.3 % chi-square intervals (noise type by lag-1 autocorrelation, EDF by Greenhall's algorithm). The IEEE Std 952 model σ²(τ) = 3Q²/τ² + N²/τ + (2 ln2/π)B² + K²τ/3 + R²τ²/2, with up to two first-order Gauss–Markov (exponentially correlated) terms beside it, is fitted by weighted non-negative least squares with a model-error variance, over a τ range chosen from the data (the sensor's bandwidth region at short τ is left out); a term the data cannot show is reported as not identifiable.",
                esc(inp.noise_source.as_deref().unwrap_or("?")),
                inp.noise[0].samples,
                inp.noise[0].rate_hz,
                inp.noise[0].samples as f64 / inp.noise[0].rate_hz / 3600.0
            ));
            for n in inp.noise {
                let fig = allan_figure(
                    &format!(
                        "Allan deviation of {} with the fitted noise terms",
                        n.column
                    ),
                    &[(n.column.as_str(), &n.rows, &n.fit)],
                );
                d.figure(&format!("allan_{}", n.column), &fig, &format!("Overlapping Allan deviation of {} (deg/s) against averaging time, with 68 % intervals, the fitted model over its fit range and its terms.", n.column));
            }
            let mut rows = Vec::new();
            for &t in &TERMS {
                let mut r = vec![format!("{} ({})", t.name(), t.unit())];
                for n in inp.noise {
                    let e = n.fit.get(t);
                    r.push(pm(e.value, e.stderr));
                }
                rows.push(r);
            }
            let mut r = vec!["Gauss–Markov terms: σ (deg/s), correlation time (s)".to_string()];
            r.extend(inp.noise.iter().map(|n| {
                let g: Vec<String> = n
                    .fit
                    .gauss_markov
                    .iter()
                    .map(|g| {
                        format!(
                            "{}, {} s{}",
                            pm(Some(g.sigma_dps), g.sigma_dps_stderr),
                            fmt_sig(g.tau_c_s),
                            gyrocal_noise::counted_in_words(g.counted_in)
                        )
                    })
                    .collect();
                if g.is_empty() {
                    "none".to_string()
                } else {
                    g.join("; ")
                }
            }));
            rows.push(r);
            let mut r = vec!["fit range (s)".to_string()];
            r.extend(inp.noise.iter().map(|n| {
                format!(
                    "{} … {}",
                    fmt_sig(n.fit.fit_tau_range_s[0]),
                    fmt_sig(n.fit.fit_tau_range_s[1])
                )
            }));
            rows.push(r);
            let mut r = vec!["bias instability, classic read-off σ_min/0.664 (deg/h)".to_string()];
            r.extend(inp.noise.iter().map(|n| {
                format!(
                    "{} at τ = {} s",
                    fmt_sig(n.fit.slope.bias_instability_deg_per_h),
                    fmt_sig(n.fit.slope.bias_instability_tau_s)
                )
            }));
            rows.push(r);
            let mut r = vec!["recommended averaging window".to_string()];
            r.extend(inp.noise.iter().map(|n| {
                format!(
                    "{} s = {} samples at {} Hz",
                    fmt_sig(n.fit.window.tau_s),
                    n.fit.window.samples,
                    n.rate_hz
                )
            }));
            rows.push(r);
            let mut r = vec!["noise left after averaging (deg/s)".to_string()];
            r.extend(inp.noise.iter().map(|n| fmt_sig(n.fit.window.residual_dps)));
            rows.push(r);
            let mut header = vec!["noise term".to_string()];
            header.extend(inp.noise.iter().map(|n| n.column.clone()));
            let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
            d.table("noise_terms", &hdr, &rows);
            let win: Vec<f64> = inp.noise.iter().map(|n| n.fit.window.tau_s).collect();
            let (wlo, whi) = (
                win.iter().cloned().fold(f64::INFINITY, f64::min),
                win.iter().cloned().fold(0.0, f64::max),
            );
            let campaign_rate = inp.sessions.first().map_or(10.0, |s| s.rate_hz);
            let worst = inp
                .noise
                .iter()
                .map(|n| n.fit.window.tau_s)
                .fold(f64::INFINITY, f64::min);
            d.p(&format!(
                "<b>Averaging window.</b> The lab procedure chose 10 s (100 samples at 10 Hz) by eye, where the Allan curve bends. The data put the minimum of the fitted curve at τ = {} … {} s across the axes: averaging longer lets rate random walk and drift back in, shorter leaves white noise. At the campaign's {} Hz that is {} samples for the shortest axis{}. The noise left after a 10 s average is {} deg/s against {} deg/s at the recommended window.",
                fmt_sig(wlo),
                fmt_sig(whi),
                campaign_rate,
                (worst * campaign_rate).round(),
                if inp.noise.iter().any(|n| n.fit.window.at_edge) { " (the curve is still falling at the longest τ measured: a longer log could justify a longer window)" } else { "" },
                inp.noise.iter().map(|n| fmt_sig(n.fit.avar(10.0).sqrt())).collect::<Vec<_>>().join(" / "),
                inp.noise.iter().map(|n| fmt_sig(n.fit.window.residual_dps)).collect::<Vec<_>>().join(" / "),
            ));
            for n in inp.noise {
                for &t in &TERMS {
                    if let Some(note) = &n.fit.get(t).note {
                        if matches!(t, Term::AngleRandomWalk | Term::BiasInstability) {
                            anomalies.push(format!("{}: {note}", n.column));
                        }
                    }
                }
                // N must be measured to pass; a bias instability the data cannot show is
                // below what they resolve
                let req = &inp.requirements;
                for (term, what, limit, unit, pass_unseen) in [
                    (
                        Term::AngleRandomWalk,
                        "angle random walk",
                        req.max_arw_deg_per_sqrt_h,
                        "deg/√h",
                        false,
                    ),
                    (
                        Term::BiasInstability,
                        "bias instability",
                        req.max_bias_instability_deg_per_h,
                        "deg/h",
                        true,
                    ),
                ] {
                    let value = n.fit.get(term).value;
                    verdicts.push(Verdict {
                        requirement: format!("{} {what} ≤ {limit} {unit}", n.column),
                        measured: value.map_or("not identifiable".into(), |v| {
                            format!("{} {unit}", fmt_sig(v))
                        }),
                        pass: value.map_or(pass_unseen, |v| v <= limit),
                        evaluated: true,
                    });
                }
            }
        }
    }

    /// Section 3: what the attitude filter takes (continuous, discrete and overbound
    /// parameters), the pointing knowledge gyro-only propagation keeps, and the plan for
    /// the next campaign.
    fn attitude_filter(&mut self) {
        use gyrocal_noise::dead_reckoning::MARKS_S;
        use gyrocal_noise::plan::{duration_for, human_duration};
        let inp = self.inp;
        let d = &mut self.d;
        let verdicts = &mut self.verdicts;
        d.h2("3. For the attitude filter");
        let req = inp.requirements;
        if inp.noise.is_empty() {
            d.p("No long static log was given: there are no noise parameters for the attitude filter.");
            if let Some([deg, t]) = req.max_dead_reckoning_deg_at_s {
                verdicts.push(Verdict {
                    requirement: format!("dead-reckoning error ≤ {deg} deg after {t} s"),
                    measured: "not evaluated: no long static log (--static LONG_LOG)".into(),
                    pass: false,
                    evaluated: false,
                });
            }
            return;
        }
        let rate = req.filter_rate_hz.unwrap_or(inp.noise[0].rate_hz);
        d.p(&format!(
            "The attitude filter (an MEKF with the Farrenkopf gyro model: ω_meas = ω + β + η_v, β̇ = η_u) takes the angle random walk as σ_v (rad/√s), the rate random walk as σ_u (rad/s/√s), and Gauss–Markov bias states; the bias instability enters as the first-order Gauss–Markov state whose Allan deviation peaks at the measured floor (an approximation). Discrete process noise at the filter's rate of {rate} Hz (Δt = {} s) for x = [θ, β], θ̇ = β + η_v: q_θθ = σ_v²Δt + σ_u²Δt³/3, q_θβ = σ_u²Δt²/2 (negative with the MEKF's error state δθ̇ = −δβ − η_v), q_ββ = σ_u²Δt. The overbound raises every term by the fewest standard errors that put its Allan variance at or above the measured upper 68 % bound at every fitted τ. <code>gyrocal export --noise noise.json --format filter-json|filter-c|filter-yaml</code> writes them.",
            fmt_sig(1.0 / rate)
        ));
        let params: Vec<Option<gyrocal_noise::filter::AxisParams>> = inp
            .noise
            .iter()
            .map(|n| {
                let s = gyrocal_noise::record::SeriesIn::of(
                    &n.column, n.samples, n.rate_hz, &n.rows, &n.fit,
                );
                gyrocal_noise::filter::axis_params(&s, rate, None).ok()
            })
            .collect();
        let mut rows: Vec<Vec<String>> = Vec::new();
        type Get = fn(&gyrocal_noise::filter::AxisParams) -> String;
        let lines: [(&str, Get); 9] = [
            ("σ_v (rad/√s)", |a| {
                format!("{:.4e}", a.continuous.sigma_v_rad_per_sqrt_s)
            }),
            ("σ_u (rad/s/√s)", |a| {
                format!("{:.4e}", a.continuous.sigma_u_rad_per_s_per_sqrt_s)
            }),
            ("Gauss–Markov states σ (rad/s), τ_c (s)", |a| {
                a.continuous
                    .gauss_markov
                    .iter()
                    .map(|g| {
                        format!(
                            "{:.3e}, {}{}",
                            g.sigma_rad_per_s,
                            fmt_sig(g.tau_c_s),
                            if g.source == "fitted" {
                                ""
                            } else {
                                " (bias instability)"
                            }
                        )
                    })
                    .collect::<Vec<_>>()
                    .join("; ")
            }),
            ("q_θθ (rad²)", |a| {
                format!("{:.4e}", a.discrete.q_angle_rad2)
            }),
            ("q_θβ (rad²/s)", |a| {
                format!("{:.4e}", a.discrete.q_angle_bias_rad2_per_s)
            }),
            ("q_ββ (rad²/s²)", |a| {
                format!("{:.4e}", a.discrete.q_bias_rad2_per_s2)
            }),
            ("overbound σ_v (rad/√s)", |a| {
                format!("{:.4e}", a.overbound.continuous.sigma_v_rad_per_sqrt_s)
            }),
            ("overbound σ_u (rad/s/√s)", |a| {
                format!(
                    "{:.4e}",
                    a.overbound.continuous.sigma_u_rad_per_s_per_sqrt_s
                )
            }),
            ("overbound: standard errors added, variance scale", |a| {
                format!(
                    "{:.2}, {:.3}",
                    a.overbound.k_sigma, a.overbound.variance_scale
                )
            }),
        ];
        for (name, get) in lines {
            let mut r = vec![name.to_string()];
            r.extend(params.iter().map(|p| p.as_ref().map_or("-".into(), get)));
            rows.push(r);
        }
        let mut header = vec!["filter parameter".to_string()];
        header.extend(inp.noise.iter().map(|n| n.column.clone()));
        let hdr: Vec<&str> = header.iter().map(String::as_str).collect();
        d.table("filter_parameters", &hdr, &rows);
        let notes: Vec<String> = params
            .iter()
            .zip(inp.noise)
            .flat_map(|(p, n)| {
                p.iter()
                    .flat_map(move |a| a.notes.iter().map(move |x| format!("{}: {x}", n.column)))
            })
            .collect();
        if !notes.is_empty() {
            d.p(&esc(&notes.join(" · ")));
        }
        // dead reckoning
        let mut fig = Figure::new(
            "Dead reckoning: 1σ angle error of gyro-only propagation",
            Axis::log("propagation time t (s)"),
            Axis::log("1σ angle error (deg)"),
        );
        let mut rows = Vec::new();
        for (k, n) in inp.noise.iter().enumerate() {
            let Some(dr) = &n.fit.dead_reckoning else {
                continue;
            };
            let c = PALETTE[k % PALETTE.len()];
            let pts = |f: &dyn Fn(usize) -> Option<f64>| -> Vec<(f64, f64)> {
                dr.t_s
                    .iter()
                    .enumerate()
                    .filter_map(|(i, &t)| f(i).map(|v| (t, v)))
                    .collect()
            };
            fig.series.push(
                Series::line(
                    &format!(
                        "{} model (bias from {} s)",
                        n.column,
                        fmt_sig(dr.bias_window_s)
                    ),
                    pts(&|i| Some(dr.sigma_deg[i])),
                )
                .with_color(c),
            );
            fig.series.push(
                Series::dashed(
                    &format!("{} 68 % band", n.column),
                    pts(&|i| dr.sigma_deg_ci[i][0]),
                )
                .with_color(c),
            );
            fig.series
                .push(Series::dashed("", pts(&|i| dr.sigma_deg_ci[i][1])).with_color(c));
            fig.series.push(
                Series::markers(
                    &format!("{} measured on the log", n.column),
                    pts(&|i| dr.sigma_deg_measured[i]),
                )
                .with_color(c),
            );
            let mut r = vec![n.column.clone(), fmt_sig(dr.bias_window_s)];
            for t in MARKS_S {
                let (v, band) = n.fit.dead_reckoning_at(t, dr.bias_window_s);
                r.push(format!(
                    "{}{}{}",
                    fmt_sig(v),
                    match band {
                        [Some(lo), Some(hi)] => format!(" [{} … {}]", fmt_sig(lo), fmt_sig(hi)),
                        _ => String::new(),
                    },
                    if t > n.fit.fit_tau_range_s[1] {
                        " (extrapolated)"
                    } else {
                        ""
                    }
                ));
            }
            rows.push(r);
            if let Some([deg, t]) = req.max_dead_reckoning_deg_at_s {
                let (v, _) = n.fit.dead_reckoning_at(t, dr.bias_window_s);
                verdicts.push(Verdict {
                    requirement: format!(
                        "{} dead-reckoning error ≤ {deg} deg after {t} s",
                        n.column
                    ),
                    measured: format!(
                        "{} deg (bias from the {} s before){}",
                        fmt_sig(v),
                        fmt_sig(dr.bias_window_s),
                        if t > n.fit.fit_tau_range_s[1] {
                            ", extrapolated past the longest fitted τ"
                        } else {
                            ""
                        }
                    ),
                    pass: v <= deg,
                    evaluated: true,
                });
            }
        }
        let marks: Vec<(f64, f64)> = MARKS_S
            .iter()
            .filter_map(|&t| {
                inp.noise[0]
                    .fit
                    .dead_reckoning
                    .as_ref()
                    .map(|dr| (t, inp.noise[0].fit.dead_reckoning_at(t, dr.bias_window_s).0))
            })
            .collect();
        fig.series.push(
            Series::markers("1 min, 10 min, 95 min (first axis)", marks).with_color("#000000"),
        );
        d.figure(
            "dead_reckoning",
            &fig,
            "The 1σ angle error after integrating the rate for t seconds with the bias taken as the mean of the window before (the recommended averaging window), from the fitted model (every term, flicker and Gauss–Markov included) with its 68 % band, and the same figure measured on the log itself (every window). Markers at 1 min, 10 min and one orbit (95 min).",
        );
        d.table(
            "dead_reckoning",
            &[
                "axis",
                "bias window (s)",
                "after 1 min (deg)",
                "after 10 min (deg)",
                "after 95 min (deg)",
            ],
            &rows,
        );
        // the plan for the next campaign
        let mut rows = Vec::new();
        for n in inp.noise {
            let mut r = vec![n.column.clone()];
            for (term, target) in [(Term::BiasInstability, 0.2), (Term::RateRandomWalk, 0.25)] {
                let prior = if term == Term::RateRandomWalk {
                    gyrocal_noise::plan::prior_with_rrw_bound(&n.fit, &n.rows)
                } else {
                    None
                }
                .unwrap_or_else(|| n.fit.model.clone());
                r.push(match duration_for(&prior, n.rate_hz, term, target) {
                    Ok(Some(t)) => {
                        format!("{} ({t:.0} s)", human_duration(t))
                    }
                    Ok(None) => "over a year".into(),
                    Err(_) => "-".into(),
                });
            }
            rows.push(r);
        }
        d.p(&format!(
            "<b>The next campaign.</b> The log length at {} Hz that the fit would need for B within 20 % and K within 25 % (relative 1σ standard error), from the expected Allan curve of the terms fitted here (K at the largest value the curve allows where it is not identified); <code>gyrocal plan --noise noise.json --target B=20%</code> checks it on simulated logs.",
            inp.noise[0].rate_hz
        ));
        d.table("plan", &["axis", "B within 20 %", "K within 25 %"], &rows);
    }

    /// Section 4: the temperature characterization (bias and sensitivity against temperature, their fits).
    fn temperature(&mut self) {
        let inp = self.inp;
        let cal = inp.cal;
        let model = &self.model;
        let d = &mut self.d;
        // 3. temperature characterization
        d.h2("4. Temperature characterization");
        d.p("For each axis, the real rate against the measured rate at each temperature (static and rotation sessions; the line is the calibration at that temperature), the slope (sensitivity) against temperature, and the static reading against temperature.");
        // the sessions the fit used (verification sessions are shown in section 5)
        let fit_sessions: Vec<Session> = inp
            .sessions
            .iter()
            .filter(|s| !s.entry.verify)
            .cloned()
            .collect();
        let groups = gyrocal_cal::temperature_groups(&fit_sessions);
        for (axis, name) in AXES.iter().enumerate() {
            let mut fig = Figure::new(
                &format!("Real vs measured rate, axis {name}"),
                Axis::linear(&format!("measured g{name} (deg/s)")),
                Axis::linear("real rate (deg/s)"),
            );
            for (gi, g) in groups.iter().enumerate() {
                let c = PALETTE[gi % PALETTE.len()];
                let tg = mean(
                    &g.iter()
                        .map(|&i| fit_sessions[i].mean_temp_c())
                        .collect::<Vec<_>>(),
                );
                let pts: Vec<(f64, f64)> = g
                    .iter()
                    .map(|&i| {
                        (
                            mean(&fit_sessions[i].rate_dps[axis]),
                            fit_sessions[i].true_rate_dps()[axis],
                        )
                    })
                    .collect();
                let (lo, hi) = pts
                    .iter()
                    .fold((0.0f64, 0.0f64), |(a, b), p| (a.min(p.0), b.max(p.0)));
                let (lo, hi) = (lo - 1.0, hi + 1.0);
                let ax = &model.axes[axis];
                let (t, _) = model.temp_point(tg);
                let line = |m: f64| {
                    let mut m3 = [0.0; 3];
                    m3[axis] = m;
                    ax.apply3_at(axis, m3, t)
                };
                fig.series
                    .push(Series::markers(&format!("{tg:.1} °C sessions"), pts).with_color(c));
                fig.series.push(
                    Series::line(
                        &format!("{tg:.1} °C: real = S·measured − B"),
                        vec![(lo, line(lo)), (hi, line(hi))],
                    )
                    .with_color(c),
                );
            }
            let verify: Vec<(f64, f64)> = inp
                .sessions
                .iter()
                .filter(|s| s.entry.verify)
                .map(|s| (mean(&s.rate_dps[axis]), s.true_rate_dps()[axis]))
                .collect();
            if !verify.is_empty() {
                fig.series.push(
                    Series::markers("verification sessions (not fitted)", verify)
                        .with_color(PALETTE[6]),
                );
            }
            d.figure(&format!("real_vs_measured_{name}"), &fig, &format!("Axis {name}: session mean of the measured rate against the platform's real rate, per temperature group, with the calibration line at that temperature; verification sessions, left out of the fit, in black."));
        }
        if let Some([t_lo, t_hi]) = cal.temp_range_c {
            let grid: Vec<f64> = (0..=60)
                .map(|k| t_lo + (t_hi - t_lo) * k as f64 / 60.0)
                .collect();
            let mut fig = Figure::new(
                "Sensitivity (slope) against temperature",
                Axis::linear("temperature (°C)"),
                Axis::linear("sensitivity S (real/measured)"),
            );
            for (axis, name) in AXES.iter().enumerate() {
                let c = PALETTE[axis];
                let jf = &inp.joint.axes[axis];
                let jm = jf.model();
                if let Some(sl) = cal.lab_slopes.get(*name) {
                    fig.series.push(
                        Series::markers(
                            &format!("{name}: slope per temperature (the lab procedure)"),
                            sl.iter().map(|p| (p[0], p[1])).collect(),
                        )
                        .with_color(c),
                    );
                }
                fig.series.push(
                    Series::line(
                        &format!("{name}: S(T) joint"),
                        grid.iter().map(|&t| (t, jm.sensitivity.eval(t))).collect(),
                    )
                    .with_color(c),
                );
                fig.series.push(
                    Series::dashed(
                        &format!("{name}: ±2σ band"),
                        grid.iter()
                            .map(|&t| (t, jm.sensitivity.eval(t) + 2.0 * jf.sensitivity_se_at(t)))
                            .collect(),
                    )
                    .with_color(c),
                );
                fig.series.push(
                    Series::dashed(
                        "",
                        grid.iter()
                            .map(|&t| (t, jm.sensitivity.eval(t) - 2.0 * jf.sensitivity_se_at(t)))
                            .collect(),
                    )
                    .with_color(c),
                );
            }
            d.figure("sensitivity_vs_temperature", &fig, "Slope of real on measured rate at each temperature (the lab procedure, markers) and the joint fit's S(T) with its ±2 standard-error band.");
            for (axis, name) in AXES.iter().enumerate() {
                let jf = &inp.joint.axes[axis];
                let jm = jf.model();
                let mut fig = Figure::new(
                    &format!("Static reading against temperature, axis {name}"),
                    Axis::linear("temperature (°C)"),
                    Axis::linear(&format!("static g{name} (deg/s)")),
                );
                let static_means = |keep: &dyn Fn(&Session) -> bool| -> Vec<(f64, f64)> {
                    inp.sessions
                        .iter()
                        .filter(|s| s.is_static() && keep(s))
                        .map(|s| (s.mean_temp_c(), mean(&s.rate_dps[axis])))
                        .collect()
                };
                let pts = static_means(&|s| s.ramp.is_none());
                if !pts.is_empty() {
                    fig.series.push(
                        Series::markers("static sessions (mean)", pts).with_color(PALETTE[0]),
                    );
                }
                for (dir, label, c) in [
                    (1, "ramp bins, warming", 3),
                    (-1, "ramp bins, cooling", 4),
                    (0, "ramp bins, steady", 5),
                ] {
                    let pts = static_means(&|s| s.ramp.is_some_and(|r| r.direction == dir));
                    if !pts.is_empty() {
                        fig.series.push(
                            Series::markers(label, pts).with_color(PALETTE[c % PALETTE.len()]),
                        );
                    }
                }
                fig.series.push(
                    Series::line(
                        "joint: B(T)/S(T), the reading it predicts",
                        grid.iter()
                            .map(|&t| (t, jm.bias_dps.eval(t) / jm.sensitivity.eval(t)))
                            .collect(),
                    )
                    .with_color(PALETTE[1]),
                );
                fig.series.push(
                    Series::dashed(
                        "joint ±2σ on B",
                        grid.iter()
                            .map(|&t| {
                                (
                                    t,
                                    (jm.bias_dps.eval(t) + 2.0 * jf.bias_se_at(t))
                                        / jm.sensitivity.eval(t),
                                )
                            })
                            .collect(),
                    )
                    .with_color(PALETTE[1]),
                );
                fig.series.push(
                    Series::dashed(
                        "",
                        grid.iter()
                            .map(|&t| {
                                (
                                    t,
                                    (jm.bias_dps.eval(t) - 2.0 * jf.bias_se_at(t))
                                        / jm.sensitivity.eval(t),
                                )
                            })
                            .collect(),
                    )
                    .with_color(PALETTE[1]),
                );
                if let Some(lab) = inp.lab {
                    let sm = lab.axes[axis].model();
                    fig.series.push(
                        Series::dashed(
                            "the lab procedure: Bias(T) line",
                            grid.iter().map(|&t| (t, sm.bias_dps.eval(t))).collect(),
                        )
                        .with_color(PALETTE[2]),
                    );
                }
                d.figure(&format!("bias_vs_temperature_{name}"), &fig, &format!("Axis {name}: mean static reading against temperature (a temperature ramp as its bins, warming and cooling apart); the joint fit's prediction B(T)/S(T) with a ±2σ band, and the lab procedure's Bias(T) line."));
            }
            if AXES.iter().all(|n| cal.axes[*n].covariance.is_some()) {
                let sigma = |axis: usize, t: f64| {
                    cal.axes[AXES[axis]]
                        .uncertainty_at(model.temp_point(t).0)
                        .unwrap_or(gyrocal_cal::AxisUncertainty {
                            sensitivity: f64::NAN,
                            bias_dps: f64::NAN,
                            cov_sensitivity_bias_dps: f64::NAN,
                        })
                };
                let mut fb = Figure::new(
                    "1σ of the calibrated bias against temperature",
                    Axis::linear("temperature (°C)"),
                    Axis::linear("σ of B(T) (deg/s)"),
                );
                let mut fs = Figure::new(
                    "1σ of the calibrated scale against temperature",
                    Axis::linear("temperature (°C)"),
                    Axis::linear("σ of S(T) (dimensionless)"),
                );
                for axis in 0..3 {
                    let c = PALETTE[axis];
                    fb.series.push(
                        Series::line(
                            &format!("{}: σ of B(T)", AXES[axis]),
                            grid.iter().map(|&t| (t, sigma(axis, t).bias_dps)).collect(),
                        )
                        .with_color(c),
                    );
                    fs.series.push(
                        Series::line(
                            &format!("{}: σ of S(T)", AXES[axis]),
                            grid.iter()
                                .map(|&t| (t, sigma(axis, t).sensitivity))
                                .collect(),
                        )
                        .with_color(c),
                    );
                }
                d.p("<b>Uncertainty of the calibrated rate.</b> A new session's bias lies off B(T) by the coefficients' uncertainty and the model error (the larger of the sessions' scatter about the fit and what cross-validation shows), in quadrature; the scale's uncertainty is the coefficients'. A calibrated reading m at T has σ² = m²σ_S² + σ_B² − 2m·cov(S, B): <code>gyrocal apply --stderr</code> writes it beside each rate, and it is the attitude filter's initial bias variance (<code>gyrocal export --noise … --cal …</code>).");
                d.figure(
                    "bias_sigma_vs_temperature",
                    &fb,
                    "1σ of the calibrated bias B(T) per axis over the calibrated range, deg/s.",
                );
                d.figure("scale_sigma_vs_temperature", &fs, "1σ of the calibrated scale S(T) per axis over the calibrated range (coefficients' covariance).");
            }
            if let Some(lag) = &cal.thermal_lag {
                d.p("<b>Thermal lag.</b> Over the temperatures a ramp covers both ways (or early and late), the bins' mean calibration error compared: a difference beyond 3 standard errors means the bias depends on the way the temperature goes (the temperature reading lags the die).");
                let rows: Vec<Vec<String>> = AXES
                    .iter()
                    .filter_map(|n| lag.get(*n).map(|l| (n, l)))
                    .map(|(n, l)| {
                        vec![
                            n.to_uppercase(),
                            l.compared.clone(),
                            format!("{:.1} … {:.1}", l.overlap_c[0], l.overlap_c[1]),
                            fmt_pm(l.difference_dps, l.stderr_dps),
                            l.equivalent_lag_c
                                .map_or("-".into(), |v| format!("{v:+.2}")),
                            format!("{} / {}", l.bins[0], l.bins[1]),
                            if l.significant {
                                "thermal lag".into()
                            } else {
                                "within the noise".into()
                            },
                        ]
                    })
                    .collect();
                d.table(
                    "thermal_lag",
                    &[
                        "Axis",
                        "compared",
                        "temperatures (°C)",
                        "bias difference (deg/s)",
                        "as a temperature offset (°C)",
                        "bins",
                        "verdict",
                    ],
                    &rows,
                );
                let trials: Vec<(&str, &gyrocal_cal::thermal::HysteresisTrial)> = AXES
                    .iter()
                    .filter_map(|n| Some((*n, lag.get(*n)?.hysteresis.as_ref()?)))
                    .collect();
                if !trials.is_empty() {
                    d.p("<b>Thermal hysteresis as a model.</b> Where the lag was beyond the noise, the bias was refitted as B(T) + h·dT/dt, dT/dt the reported temperature's rate of change (°C/min, a first-order lag over the window: exact on a steady ramp; the firmware and the C header compute it the same way), the window the one of 1, 3, 10, 30 and 90 min with the lowest held-out error. The term is used only where it lowers the cross-validated held-out error; the table above is then the lag that is left.");
                    let rows: Vec<Vec<String>> = trials
                        .iter()
                        .map(|(n, t)| {
                            vec![
                                n.to_uppercase(),
                                format!("{:.0}", t.window_s / 60.0),
                                fmt_pm(t.bias_dps_per_c_per_min[0], t.bias_dps_per_c_per_min[1]),
                                format!("{:.4}", t.held_out_rms_dps[0]),
                                format!("{:.4}", t.held_out_rms_dps[1]),
                                if t.adopted {
                                    "used"
                                } else {
                                    "not used: no gain"
                                }
                                .into(),
                            ]
                        })
                        .collect();
                    d.table(
                        "hysteresis",
                        &[
                            "Axis",
                            "window (min)",
                            "h (deg/s per °C/min)",
                            "held-out error without (deg/s)",
                            "with (deg/s)",
                            "verdict",
                        ],
                        &rows,
                    );
                }
            }
        } else {
            d.p("The sessions have no temperature: S and B are constants, and there is no temperature dependence to show.");
        }
    }

    /// Section 5: the calibration tables (coefficients with their standard errors).
    fn calibration_tables(&mut self) {
        let inp = self.inp;
        let cal = inp.cal;
        let d = &mut self.d;
        // 4. calibration tables
        d.h2("5. Calibration tables");
        d.p("Model per axis: <b>calibrated = S(T) · measured − B(T)</b>, T the sensor temperature in °C, B in deg/s. Standard errors in brackets.");
        let mut cals: Vec<(&str, &CalFile)> = vec![(cal.method.name(), cal)];
        if let Some(lab) = inp.lab {
            if cal.method != lab.file.method {
                cals.push((lab.file.method.name(), &lab.file));
            }
        }
        let slope_cols = cal.slope_temperatures();
        let se_list = |v: &[Option<f64>]| {
            v.iter()
                .map(|x| x.map_or("-".into(), fmt_sig))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut sens_rows = Vec::new();
        let mut bias_rows = Vec::new();
        for (label, c) in &cals {
            for name in AXES {
                let a = &c.axes[name];
                let mut r = vec![(*label).to_string(), name.to_uppercase()];
                for &t in &slope_cols {
                    r.push(c.slope_at(name, t).map_or("-".into(), fmt_sig));
                }
                r.push(format!(
                    "{}_sens = {}",
                    name.to_uppercase(),
                    equation(&a.sensitivity)
                ));
                r.push(format!("[{}]", se_list(&a.sensitivity_stderr)));
                sens_rows.push(r);
                bias_rows.push(vec![
                    (*label).to_string(),
                    name.to_uppercase(),
                    format!("Bias = {}", equation(&a.bias_dps)),
                    format!("[{}]", se_list(&a.bias_stderr_dps)),
                ]);
            }
        }
        let mut hdr: Vec<String> = vec!["method".into(), "Axis".into()];
        hdr.extend(slope_cols.iter().map(|t| format!("Slope ({t:.1} °C)")));
        hdr.push("Sensitivity equation".into());
        hdr.push("standard errors (ascending powers)".into());
        let hdr_ref: Vec<&str> = hdr.iter().map(String::as_str).collect();
        d.table("sensitivity", &hdr_ref, &sens_rows);
        d.table(
            "bias",
            &[
                "method",
                "Axis",
                "Bias equation (deg/s)",
                "standard errors (ascending powers)",
            ],
            &bias_rows,
        );
        if let Some(cmp) = &cal.comparison {
            let rows: Vec<Vec<String>> = AXES
                .iter()
                .filter_map(|n| {
                    cmp.get(*n).map(|v| {
                        vec![
                            n.to_uppercase(),
                            fmt_sig(v.max_sensitivity_diff),
                            fmt_sig(v.max_bias_diff_dps),
                            fmt_sig(v.lab_rms_error_dps),
                            fmt_sig(v.joint_rms_error_dps),
                        ]
                    })
                })
                .collect();
            d.p("The lab procedure's Bias(T) is the line through the static readings, i.e. B/S rather than B, so it is off by B·(1 − 1/S); the joint fit estimates S and B together from every sample, with per-sample temperature, and says how well it knows them.");
            d.table(
                "method_comparison",
                &[
                    "Axis",
                    "max |S_joint − S_lab|",
                    "max |B_joint − B_lab| (deg/s)",
                    "RMS error, lab procedure (deg/s)",
                    "RMS error, joint (deg/s)",
                ],
                &rows,
            );
        }
        if let Some(cv) = &cal.cross_validation_dps {
            let rows: Vec<Vec<String>> = AXES
                .iter()
                .filter_map(|n| {
                    cv.get(*n).map(|v| {
                        vec![
                            n.to_uppercase(),
                            v.sensitivity_order.to_string(),
                            v.bias_order.to_string(),
                            v.rms_dps.map_or("-".into(), fmt_sig),
                            v.chosen_by.clone(),
                        ]
                    })
                })
                .collect();
            d.table(
                "cross_validation",
                &[
                    "Axis",
                    "S order",
                    "B order",
                    "held-out RMS error (deg/s)",
                    "how chosen",
                ],
                &rows,
            );
        }
    }

    /// Section 6: the verification (before and after calibration, the requirements).
    fn verification(&mut self) {
        let inp = self.inp;
        let cal = inp.cal;
        let model = &self.model;
        let d = &mut self.d;
        let verdicts = &mut self.verdicts;
        // 5. verification
        d.h2("6. Verification");
        d.p("Every session before (raw) and after calibration: mean error and RMS error against the platform's real rate. Sessions marked \"verification\" were left out of the fit (<code>verify = true</code> in the manifest): they test the calibration on data it has not seen.");
        let mut rows = Vec::new();
        let mut worst_static = 0.0f64;
        let mut worst_rate_pct = 0.0f64;
        for r in &cal.sessions {
            for (a, name) in AXES.iter().enumerate() {
                rows.push(vec![
                    r.name(),
                    if r.verify {
                        "verification".into()
                    } else {
                        "fit".into()
                    },
                    name.to_uppercase(),
                    format!("{}", r.true_rate_dps[a]),
                    fmt_sig(r.before.mean_error_dps[a]),
                    fmt_sig(r.before.rms_error_dps[a]),
                    fmt_sig(r.after.mean_error_dps[a]),
                    fmt_sig(r.after.rms_error_dps[a]),
                ]);
                if r.true_angle_deg.is_some_and(|t| t[a] == 0.0) {
                    // a turn's other axes see its misalignment, not a static bias
                } else if r.true_rate_dps[a] == 0.0 {
                    worst_static = worst_static.max(r.after.mean_error_dps[a].abs());
                } else {
                    worst_rate_pct = worst_rate_pct
                        .max(100.0 * (r.after.mean_error_dps[a] / r.true_rate_dps[a]).abs());
                }
            }
        }
        d.table(
            "verification",
            &[
                "session",
                "used for",
                "axis",
                "real rate (deg/s)",
                "mean error before (deg/s)",
                "RMS before (deg/s)",
                "mean error after (deg/s)",
                "RMS after (deg/s)",
            ],
            &rows,
        );
        let turns: Vec<Vec<String>> = cal
            .sessions
            .iter()
            .filter_map(|r| {
                Some((
                    r,
                    r.true_angle_deg?,
                    r.angle_before_deg?,
                    r.angle_after_deg?,
                ))
            })
            .flat_map(|(r, t, b, a)| {
                let name = r.name();
                (0..3).filter(move |&k| t[k] != 0.0).map(move |k| {
                    vec![
                        name.clone(),
                        AXES[k].to_uppercase(),
                        format!("{}", t[k]),
                        format!("{:.2}", b[k]),
                        format!("{:.2}", a[k]),
                        format!("{:+.2}", a[k] - t[k]),
                    ]
                })
            })
            .collect();
        if !turns.is_empty() {
            d.p("Turns by a known angle: the rate integrated over the turn (Σ rate / rate_hz) before and after calibration, against the true angle. A turn gives the sensitivity through its angle, with the bias of the static sessions removed.");
            d.table(
                "turns",
                &[
                    "turn",
                    "axis",
                    "true angle (deg)",
                    "measured angle (deg)",
                    "calibrated angle (deg)",
                    "error after (deg)",
                ],
                &turns,
            );
        }
        verdicts.push(Verdict {
            requirement: format!(
                "static bias after calibration ≤ {} deg/s (every session, every axis)",
                inp.requirements.max_static_bias_dps
            ),
            measured: format!("worst {} deg/s", fmt_sig(worst_static)),
            pass: worst_static <= inp.requirements.max_static_bias_dps,
            evaluated: true,
        });
        verdicts.push(Verdict {
            requirement: format!(
                "rate error after calibration ≤ {} % (every rotation)",
                inp.requirements.max_rate_error_pct
            ),
            measured: format!("worst {} %", fmt_sig(worst_rate_pct)),
            pass: worst_rate_pct <= inp.requirements.max_rate_error_pct,
            evaluated: true,
        });
        let window_s = inp
            .noise
            .iter()
            .map(|n| n.fit.window.tau_s)
            .fold(f64::INFINITY, f64::min);
        let window_s = if window_s.is_finite() { window_s } else { 10.0 };
        let rot: Vec<&Session> = inp.sessions.iter().filter(|s| !s.is_static()).collect();
        let mut avg_rows = Vec::new();
        for s in &rot {
            let Some(axis) = (0..3).find(|&a| s.rotates_about(a)) else {
                continue;
            };
            let truth = s.true_rate_dps()[axis];
            let calv = calibrated(s, model, axis);
            let n10 = (10.0 * s.rate_hz).round() as usize;
            let nrec = (window_s * s.rate_hz).round().max(1.0) as usize;
            let a10 = moving_average(&calv, n10);
            let arec = moving_average(&calv, nrec);
            let mut fig = Figure::new(
                &format!("{}: before and after calibration", s.entry.file),
                Axis::linear("time (s)"),
                Axis::linear(&format!("g{} (deg/s)", AXES[axis])),
            );
            fig.series.push(
                Series::line(
                    "measured (raw)",
                    decimate(&s.rate_dps[axis], s.rate_hz, 600),
                )
                .with_color(PALETTE[1]),
            );
            fig.series.push(
                Series::line("calibrated", decimate(&calv, s.rate_hz, 600)).with_color(PALETTE[0]),
            );
            fig.series.push(
                Series::line(
                    &format!("calibrated, {} s moving average", fmt_sig(window_s)),
                    decimate(&arec, s.rate_hz, 600),
                )
                .with_color(PALETTE[2]),
            );
            fig.series.push(
                Series::dashed(
                    "real rate",
                    vec![(0.0, truth), (s.len() as f64 / s.rate_hz, truth)],
                )
                .with_color(PALETTE[6]),
            );
            let stem = s
                .entry
                .file
                .trim_end_matches(".csv")
                .replace(|c: char| !c.is_ascii_alphanumeric(), "_");
            d.figure(&format!("verify_{stem}"), &fig, &format!("{} at {:.1} °C: measured, calibrated and averaged rate about {} against the real {} deg/s.", s.entry.file, s.mean_temp_c(), AXES[axis], truth));
            let skip = n10.max(nrec).min(s.len() / 2);
            avg_rows.push(vec![
                s.entry.file.clone(),
                format!("{truth}"),
                fmt_sig(mean(&calv) - truth),
                fmt_sig(std_dev(&calv)),
                fmt_sig(std_dev(&a10[skip..])),
                fmt_sig(std_dev(&arec[skip..])),
            ]);
        }
        if !avg_rows.is_empty() {
            d.p(&format!("The averaging filter (the firmware's circular queue) on the calibrated rotations: scatter of the output sample by sample, after the lab procedure's 10 s window and after the recommended {} s window (after the queue has filled).", fmt_sig(window_s)));
            d.table(
                "averaging",
                &[
                    "session",
                    "real rate (deg/s)",
                    "mean error (deg/s)",
                    "std, no averaging (deg/s)",
                    "std, 10 s average (deg/s)",
                    &format!("std, {} s average (deg/s)", fmt_sig(window_s)),
                ],
                &avg_rows,
            );
        }
    }

    /// Section 7: the anomalies found.
    fn anomalies_found(&mut self) {
        let inp = self.inp;
        let cal = inp.cal;
        let d = &mut self.d;
        let anomalies = &mut self.anomalies;
        let verdicts = &mut self.verdicts;
        // 6. anomalies
        d.h2("7. Anomalies");
        for r in &cal.sessions {
            for f in &r.checks.findings {
                anomalies.push(format!("{}: {f}", r.name()));
            }
        }
        let [lo, hi] = inp.requirements.temp_range_c;
        match cal.temp_range_c {
            Some([c_lo, c_hi]) => {
                if c_lo > lo || c_hi < hi {
                    anomalies.push(format!(
                        "the calibrated range {c_lo:.1} … {c_hi:.1} °C does not cover the required {lo} … {hi} °C ({})",
                        cal.extrapolation_text()
                    ));
                }
                verdicts.push(Verdict {
                    requirement: format!("calibration covers {lo} … {hi} °C"),
                    measured: format!("{c_lo:.1} … {c_hi:.1} °C"),
                    pass: c_lo <= lo && c_hi >= hi,
                    evaluated: true,
                });
            }
            None => verdicts.push(Verdict {
                requirement: format!("calibration covers {lo} … {hi} °C"),
                measured:
                    "not evaluated: the sessions have no temperature (a calibration at one temperature)"
                        .into(),
                pass: false,
                evaluated: false,
            }),
        }
        if let Some(lag) = &cal.thermal_lag {
            for (n, l) in lag.iter().filter(|(_, l)| l.significant) {
                anomalies.push(format!("{n}: {}", l.summary()));
            }
            for (n, t) in lag
                .iter()
                .filter_map(|(n, l)| Some((n, l.hysteresis.as_ref()?)))
            {
                anomalies.push(format!("{n}: {}", t.summary()));
            }
        }
        if anomalies.is_empty() {
            d.p("None: every session's temperature was settled, agreed with the reference thermometer where one was given, and had enough samples without outliers.");
        } else {
            let _ = writeln!(d.body, "<ul class=\"anomalies\">");
            for a in anomalies.iter() {
                let _ = writeln!(d.body, "<li>{}</li>", esc(a));
            }
            let _ = writeln!(d.body, "</ul>");
        }
    }

    /// Section 8: the conclusions.
    fn conclusions(&mut self) {
        let inp = self.inp;
        let d = &mut self.d;
        let verdicts = &mut self.verdicts;
        // 7. conclusions
        d.h2("8. Conclusions");
        let failed = verdicts.iter().filter(|v| v.evaluated && !v.pass).count();
        let not_evaluated = verdicts.iter().filter(|v| !v.evaluated).count();
        let rows: Vec<Vec<String>> = verdicts
            .iter()
            .map(|v| {
                vec![
                    v.requirement.clone(),
                    v.measured.clone(),
                    match (v.evaluated, v.pass) {
                        (false, _) => "NOT EVALUATED".into(),
                        (true, true) => "PASS".into(),
                        (true, false) => "FAIL".into(),
                    },
                ]
            })
            .collect();
        d.table("conclusions", &["requirement", "measured", "result"], &rows);
        d.p(&match &inp.requirements_source {
            Some(f) => format!("Thresholds from <code>{}</code>.", esc(f)),
            None => {
                "Thresholds: gyrocal's defaults (<code>--requirements FILE.toml</code> sets them)."
                    .into()
            }
        });
        d.p(&if failed > 0 {
            format!("<b class=\"fail\">{failed} of {} requirements are not fulfilled</b>{}: see the table above and the anomalies.", verdicts.len(), if not_evaluated > 0 { format!(", {not_evaluated} not evaluated") } else { String::new() })
        } else if not_evaluated > 0 {
            format!("<b class=\"fail\">The test is incomplete: {not_evaluated} of {} requirements were not evaluated</b> (see the table); the others are fulfilled.", verdicts.len())
        } else {
            "<b class=\"pass\">All requirements are fulfilled: the test is completed.</b>".to_string()
        });
    }
}

const CSS: &str = "body{font-family:-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:960px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
h1{font-size:1.7em;border-bottom:2px solid #0072B2}h2{margin-top:2em;color:#0072B2;border-bottom:1px solid #ccc}\
table{border-collapse:collapse;margin:1em 0;font-size:.85em;width:100%}th,td{border:1px solid #ccc;padding:.25em .5em;text-align:left}\
th{background:#eef4fa}tbody tr:nth-child(even){background:#fafafa}figure{margin:1.5em 0;page-break-inside:avoid;break-inside:avoid}\
figure svg{width:100%;height:auto;border:1px solid #eee}figcaption{font-size:.85em;color:#555}code{background:#f4f4f4;padding:0 .2em}\
.meta{color:#666}.pass{color:#009E73}.fail{color:#D55E00}ul.anomalies li{color:#8a3b00}\
@media print{body{max-width:none;margin:0}h2{page-break-after:avoid}table{page-break-inside:avoid}}";
