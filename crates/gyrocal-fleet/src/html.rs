//! The fleet's HTML page: one self-contained file (inline SVG and CSS) with the spread
//! table, the outliers, the verdicts, each metric's distribution per axis with every unit
//! marked, and the units' Allan curves overlaid.

use crate::{Metric, Summary, Unit};
use gyrocal_plot::{Axis, Figure, Series};

const W: f64 = 760.0;
const H: f64 = 420.0;
const OUTLIER_COLOR: &str = "#D55E00";
const UNIT_COLOR: &str = "#0072B2";
const CURVE_COLOR: &str = "#9aa9b8";

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The page for `s` (its units' curves from `units`).
pub fn page(s: &Summary, units: &[Unit]) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>gyrocal fleet</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;font-size:13px;text-align:right}th{background:#eef}td:first-child,th:first-child{text-align:left}.fail{color:#b00;font-weight:bold}figure{margin:1.5em 0}figcaption{font-size:13px;color:#555}</style></head><body>\n");
    h.push_str(&format!(
        "<h1>Fleet of {} units</h1>\n<p>S and B(T) read at {} °C. Outliers: {}.</p>\n",
        s.units.len(),
        s.ref_temp_c,
        esc(&s.outlier_rule)
    ));
    if !s.failed.is_empty() {
        h.push_str(&format!(
            "<p class=\"fail\">Left out (could not be read): {}</p>\n",
            esc(&s.failed.join(", "))
        ));
    }
    // spread
    h.push_str("<h2>The fleet's median and spread</h2>\n<table><tr><th>metric</th><th>axis</th><th>units</th><th>median</th><th>10 %</th><th>90 %</th></tr>\n");
    for sp in &s.spread {
        h.push_str(&format!(
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:.4e}</td></tr>\n",
            esc(sp.metric.title()),
            sp.axis,
            sp.units,
            sp.median,
            sp.p10_p90[0],
            sp.p10_p90[1]
        ));
    }
    h.push_str("</table>\n<h2>Outliers</h2>\n");
    if s.outliers.is_empty() {
        h.push_str("<p>None.</p>\n");
    } else {
        h.push_str("<table><tr><th>unit</th><th>axis</th><th>metric</th><th>value</th><th>fleet median</th><th>z</th></tr>\n");
        for o in &s.outliers {
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.4e}</td><td>{:.4e}</td><td>{:+.1}</td></tr>\n",
                esc(&o.unit),
                o.axis,
                esc(o.metric.title()),
                o.value,
                o.median,
                o.z
            ));
        }
        h.push_str("</table>\n");
    }
    if !s.verdicts.is_empty() {
        h.push_str("<h2>Requirements</h2>\n<table><tr><th>unit</th><th>requirement</th><th>measured</th><th>verdict</th></tr>\n");
        for v in &s.verdicts {
            h.push_str(&format!(
                "<tr><td>{}</td><td>{}</td><td>{}</td><td{}>{}</td></tr>\n",
                esc(&v.unit),
                esc(&v.requirement),
                esc(&v.measured),
                if v.pass { "" } else { " class=\"fail\"" },
                if v.pass { "pass" } else { "FAIL" }
            ));
        }
        h.push_str("</table>\n");
    }
    // each metric's distribution: x = axis (units spread across it), outliers coloured
    h.push_str("<h2>Distributions</h2>\n");
    let axes: Vec<&str> = {
        let mut a: Vec<&str> = Vec::new();
        for r in &s.rows {
            if !a.contains(&r.axis.as_str()) {
                a.push(&r.axis);
            }
        }
        a
    };
    for m in Metric::ALL {
        if !s.rows.iter().any(|r| r.values.contains_key(&m)) {
            continue;
        }
        let y = if m.is_scale() {
            Axis::log(m.title())
        } else {
            Axis::linear(m.title())
        };
        let mut fig = Figure::new(
            m.title(),
            Axis::linear("axis (1 = x, 2 = y, 3 = z); units spread across each"),
            y,
        );
        let (mut normal, mut odd) = (Vec::new(), Vec::new());
        for (k, axis) in axes.iter().enumerate() {
            let pts: Vec<(&str, f64)> = s
                .rows
                .iter()
                .filter(|r| r.axis == *axis)
                .filter_map(|r| r.values.get(&m).map(|&v| (r.unit.as_str(), v)))
                .collect();
            let n = pts.len().max(1) as f64;
            for (i, (unit, v)) in pts.iter().enumerate() {
                let x = (k + 1) as f64 + 0.6 * ((i as f64 + 0.5) / n - 0.5);
                let flagged = s
                    .outliers
                    .iter()
                    .any(|o| o.unit == *unit && o.axis == *axis && o.metric == m);
                if flagged {
                    odd.push((x, *v));
                } else {
                    normal.push((x, *v));
                }
            }
        }
        fig.series
            .push(Series::markers("units", normal).with_color(UNIT_COLOR));
        if !odd.is_empty() {
            fig.series
                .push(Series::markers("outliers", odd).with_color(OUTLIER_COLOR));
        }
        h.push_str(&format!(
            "<figure>{}<figcaption>{}: every unit's value per axis; outliers in orange.</figcaption></figure>\n",
            fig.to_svg(W, H),
            esc(m.title())
        ));
    }
    // the Allan curves overlaid, per axis
    h.push_str("<h2>Allan deviation of every unit</h2>\n");
    for (k, axis) in axes.iter().enumerate() {
        let mut fig = Figure::new(
            &format!("OADEV, axis {axis}"),
            Axis::log("τ (s)"),
            Axis::log("OADEV (deg/s)"),
        );
        let mut named = false;
        for u in units {
            let Some(series) = u.noise.get(k) else {
                continue;
            };
            let flagged = s
                .outliers
                .iter()
                .any(|o| o.unit == u.name && o.axis == *axis);
            let pts: Vec<(f64, f64)> = series
                .allan
                .tau_s
                .iter()
                .copied()
                .zip(series.allan.oadev_dps.iter().copied())
                .collect();
            let (name, color) = if flagged {
                (u.name.clone(), OUTLIER_COLOR)
            } else if !named {
                named = true;
                ("units".to_string(), CURVE_COLOR)
            } else {
                (String::new(), CURVE_COLOR)
            };
            fig.series.push(Series::line(&name, pts).with_color(color));
        }
        h.push_str(&format!(
            "<figure>{}<figcaption>Axis {axis}: every unit's measured overlapping Allan deviation; units flagged on this axis in orange, by name.</figcaption></figure>\n",
            fig.to_svg(W, H)
        ));
    }
    h.push_str("</body></html>\n");
    h
}
