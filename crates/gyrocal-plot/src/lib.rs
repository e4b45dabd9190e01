//! # gyrocal-plot — self-contained SVG figures
//!
//! A small, dependency-free plotter for the figures gyrocal writes: log-log deviation
//! curves with interval bars, and linear x-y plots. Output is plain SVG text (no fonts to
//! embed, no system libraries) that inlines into the HTML report and prints cleanly.
//!
//! ```
//! use gyrocal_plot::{Axis, Figure, Series};
//! let mut fig = Figure::new("ADEV", Axis::log("τ (s)"), Axis::log("σ (deg/s)"));
//! fig.series.push(Series::line("x", vec![(1.0, 1e-2), (10.0, 3e-3), (100.0, 1e-3)]));
//! let svg = fig.to_svg(640.0, 420.0);
//! assert!(svg.starts_with("<svg") && svg.contains("τ (s)"));
//! ```
#![deny(missing_docs)]

use std::fmt::Write;

/// Colours for successive series (colour-blind safe, Okabe–Ito).
pub const PALETTE: [&str; 8] = [
    "#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000", "#F0E442",
];

/// An axis: label (with units) and scale.
#[derive(Clone, Debug)]
pub struct Axis {
    /// Label, including units, e.g. `τ (s)`.
    pub label: String,
    /// Logarithmic (base 10) scale.
    pub log: bool,
    /// Fixed range; computed from the data when `None`.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A logarithmic axis.
    pub fn log(label: &str) -> Axis {
        Axis {
            label: label.to_string(),
            log: true,
            range: None,
        }
    }
    /// A linear axis.
    pub fn linear(label: &str) -> Axis {
        Axis {
            label: label.to_string(),
            log: false,
            range: None,
        }
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    /// Joined by a line.
    Line,
    /// Dashed line (fits, model terms).
    Dashed,
    /// Markers only.
    Markers,
    /// Line and markers.
    LineMarkers,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// (x, y) points; non-finite points and, on log axes, non-positive ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// Optional vertical interval per point (low, high).
    pub bars: Option<Vec<(f64, f64)>>,
    /// Drawing style.
    pub style: Style,
    /// Colour; `None` takes the next palette colour.
    pub color: Option<String>,
}

impl Series {
    /// A solid line.
    pub fn line(name: &str, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.to_string(),
            points,
            bars: None,
            style: Style::Line,
            color: None,
        }
    }
    /// A line with markers and optional interval bars.
    pub fn measured(name: &str, points: Vec<(f64, f64)>, bars: Option<Vec<(f64, f64)>>) -> Series {
        Series {
            name: name.to_string(),
            points,
            bars,
            style: Style::LineMarkers,
            color: None,
        }
    }
    /// A dashed line.
    pub fn dashed(name: &str, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.to_string(),
            points,
            bars: None,
            style: Style::Dashed,
            color: None,
        }
    }
    /// Markers only.
    pub fn markers(name: &str, points: Vec<(f64, f64)>) -> Series {
        Series {
            name: name.to_string(),
            points,
            bars: None,
            style: Style::Markers,
            color: None,
        }
    }
    /// The same series drawn in `color`.
    pub fn with_color(mut self, color: &str) -> Series {
        self.color = Some(color.to_string());
        self
    }
}

/// A figure: title, two axes, series.
#[derive(Clone, Debug)]
pub struct Figure {
    /// Title drawn above the plot.
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The data.
    pub series: Vec<Series>,
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Formats a tick value compactly (`1e-3`, `0.5`, `20`).
pub fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let e = a.log10().floor() as i32;
        let mant = v / 10f64.powi(e);
        if (mant.abs() - 1.0).abs() < 1e-9 {
            return format!("{}1e{e}", if v < 0.0 { "-" } else { "" });
        }
        return format!("{mant:.3}e{e}").replace(".000e", "e");
    }
    let s = format!("{v:.6}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}

struct Scale {
    lo: f64,
    hi: f64,
    log: bool,
    a: f64,
    b: f64,
}

impl Scale {
    fn new(lo: f64, hi: f64, log: bool, a: f64, b: f64) -> Scale {
        Scale { lo, hi, log, a, b }
    }
    fn t(&self, v: f64) -> f64 {
        let (l, h, x) = if self.log {
            (self.lo.log10(), self.hi.log10(), v.log10())
        } else {
            (self.lo, self.hi, v)
        };
        self.a + (x - l) / (h - l) * (self.b - self.a)
    }
    fn ticks(&self) -> (Vec<f64>, Vec<f64>) {
        if self.log {
            let (e0, e1) = (
                self.lo.log10().floor() as i32,
                self.hi.log10().ceil() as i32,
            );
            let mut major = Vec::new();
            let mut minor = Vec::new();
            let step = ((e1 - e0) as f64 / 8.0).ceil().max(1.0) as i32;
            for e in e0..=e1 {
                let p = 10f64.powi(e);
                if p >= self.lo * 0.999 && p <= self.hi * 1.001 && (e - e0) % step == 0 {
                    major.push(p);
                }
                if step == 1 {
                    for k in 2..10 {
                        let v = k as f64 * p;
                        if v > self.lo && v < self.hi {
                            minor.push(v);
                        }
                    }
                }
            }
            (major, minor)
        } else {
            let span = self.hi - self.lo;
            let raw = span / 6.0;
            let mag = 10f64.powf(raw.log10().floor());
            let step = [1.0, 2.0, 2.5, 5.0, 10.0]
                .iter()
                .map(|f| f * mag)
                .find(|s| span / s <= 7.0)
                .unwrap_or(10.0 * mag);
            let mut v = (self.lo / step).ceil() * step;
            let mut major = Vec::new();
            while v <= self.hi + step * 1e-9 {
                major.push(if v.abs() < step * 1e-9 { 0.0 } else { v });
                v += step;
            }
            (major, Vec::new())
        }
    }
}

fn data_range(vals: impl Iterator<Item = f64>, log: bool) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return None;
    }
    if log {
        let (l, h) = (lo.log10().floor(), hi.log10().ceil());
        let h = if h <= l { l + 1.0 } else { h };
        Some((10f64.powf(l), 10f64.powf(h)))
    } else {
        let pad = if hi > lo {
            0.05 * (hi - lo)
        } else {
            lo.abs().max(1.0) * 0.1
        };
        Some((lo - pad, hi + pad))
    }
}

impl Figure {
    /// A figure with no series yet.
    pub fn new(title: &str, x: Axis, y: Axis) -> Figure {
        Figure {
            title: title.to_string(),
            x,
            y,
            series: Vec::new(),
        }
    }

    fn ok(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.x.log || x > 0.0) && (!self.y.log || y > 0.0)
    }

    /// Renders the figure as a standalone SVG document of `width` × `height` px.
    pub fn to_svg(&self, width: f64, height: f64) -> String {
        let (ml, mr, mt, mb) = (78.0, 18.0, 34.0, 54.0);
        // series with an empty name (a band's second edge) get no legend row
        let legend_rows = self.series.iter().filter(|s| !s.name.is_empty()).count();
        let xr = self.x.range.or_else(|| {
            data_range(
                self.series
                    .iter()
                    .flat_map(|s| s.points.iter().map(|p| p.0)),
                self.x.log,
            )
        });
        let yr = self.y.range.or_else(|| {
            data_range(
                self.series.iter().flat_map(|s| {
                    s.points
                        .iter()
                        .map(|p| p.1)
                        .chain(
                            s.bars
                                .iter()
                                .flat_map(|b| b.iter().flat_map(|&(l, h)| [l, h])),
                        )
                        .collect::<Vec<_>>()
                }),
                self.y.log,
            )
        });
        let mut o = String::new();
        let _ = write!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif" font-size="12">"#
        );
        let _ = write!(o, r#"<rect width="100%" height="100%" fill="white"/>"#);
        let _ = write!(
            o,
            r#"<text x="{}" y="20" text-anchor="middle" font-size="14" font-weight="bold">{}</text>"#,
            width / 2.0,
            esc(&self.title)
        );
        let (Some((x0, x1)), Some((y0, y1))) = (xr, yr) else {
            let _ = write!(
                o,
                r#"<text x="{}" y="{}" text-anchor="middle">no data to plot</text></svg>"#,
                width / 2.0,
                height / 2.0
            );
            return o;
        };
        let (px0, px1, py0, py1) = (ml, width - mr, height - mb, mt);
        let sx = Scale::new(x0, x1, self.x.log, px0, px1);
        let sy = Scale::new(y0, y1, self.y.log, py0, py1);
        // grid and ticks
        let (xmaj, xmin) = sx.ticks();
        let (ymaj, ymin) = sy.ticks();
        for v in &xmin {
            let x = sx.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{x:.1}" y1="{py0}" x2="{x:.1}" y2="{py1}" stroke="#eee"/>"##
            );
        }
        for v in &ymin {
            let y = sy.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{px0}" y1="{y:.1}" x2="{px1}" y2="{y:.1}" stroke="#eee"/>"##
            );
        }
        for v in &xmaj {
            let x = sx.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{x:.1}" y1="{py0}" x2="{x:.1}" y2="{py1}" stroke="#ccc"/>"##
            );
            let _ = write!(
                o,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">{}</text>"#,
                py0 + 16.0,
                fmt_tick(*v)
            );
        }
        for v in &ymaj {
            let y = sy.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{px0}" y1="{y:.1}" x2="{px1}" y2="{y:.1}" stroke="#ccc"/>"##
            );
            let _ = write!(
                o,
                r#"<text x="{}" y="{:.1}" text-anchor="end">{}</text>"#,
                px0 - 5.0,
                y + 4.0,
                fmt_tick(*v)
            );
        }
        let _ = write!(
            o,
            r##"<rect x="{px0}" y="{py1}" width="{}" height="{}" fill="none" stroke="#333"/>"##,
            px1 - px0,
            py0 - py1
        );
        let _ = write!(
            o,
            r#"<text x="{}" y="{}" text-anchor="middle">{}</text>"#,
            (px0 + px1) / 2.0,
            height - 14.0,
            esc(&self.x.label)
        );
        let _ = write!(
            o,
            r#"<text x="16" y="{0}" text-anchor="middle" transform="rotate(-90 16 {0})">{1}</text>"#,
            (py0 + py1) / 2.0,
            esc(&self.y.label)
        );
        let _ = write!(
            o,
            r#"<svg x="{px0}" y="{py1}" width="{}" height="{}" overflow="hidden"><g transform="translate({},{})">"#,
            px1 - px0,
            py0 - py1,
            -px0,
            -py1
        );
        for (k, s) in self.series.iter().enumerate() {
            let color = s
                .color
                .clone()
                .unwrap_or_else(|| PALETTE[k % PALETTE.len()].to_string());
            if let Some(bars) = &s.bars {
                for (p, (lo, hi)) in s.points.iter().zip(bars) {
                    if self.ok(p.0, *lo) && self.ok(p.0, *hi) {
                        let x = sx.t(p.0);
                        let _ = write!(
                            o,
                            r#"<line x1="{x:.1}" y1="{:.1}" x2="{x:.1}" y2="{:.1}" stroke="{color}" stroke-width="1"/>"#,
                            sy.t(*lo),
                            sy.t(*hi)
                        );
                    }
                }
            }
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|p| self.ok(p.0, p.1))
                .map(|p| (sx.t(p.0), sy.t(p.1)))
                .collect();
            if matches!(s.style, Style::Line | Style::Dashed | Style::LineMarkers) && pts.len() > 1
            {
                let d: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.1},{y:.1}")).collect();
                let dash = if s.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                let _ = write!(
                    o,
                    r#"<polyline points="{}" fill="none" stroke="{color}" stroke-width="1.6"{dash}/>"#,
                    d.join(" ")
                );
            }
            if matches!(s.style, Style::Markers | Style::LineMarkers) {
                for (x, y) in &pts {
                    let _ = write!(
                        o,
                        r#"<circle cx="{x:.1}" cy="{y:.1}" r="2.6" fill="{color}"/>"#
                    );
                }
            }
        }
        let _ = write!(o, "</g></svg>");
        // legend, top right inside the plot
        if legend_rows > 0 {
            let lw = 12.0
                + 7.0
                    * self
                        .series
                        .iter()
                        .map(|s| s.name.chars().count())
                        .max()
                        .unwrap_or(4) as f64
                + 30.0;
            let lx = px1 - lw - 6.0;
            let ly = py1 + 6.0;
            let _ = write!(
                o,
                r##"<rect x="{lx}" y="{ly}" width="{lw}" height="{}" fill="white" fill-opacity="0.85" stroke="#999"/>"##,
                16.0 * legend_rows as f64 + 6.0
            );
            for (row, (k, s)) in self
                .series
                .iter()
                .enumerate()
                .filter(|(_, s)| !s.name.is_empty())
                .enumerate()
            {
                let color = s
                    .color
                    .clone()
                    .unwrap_or_else(|| PALETTE[k % PALETTE.len()].to_string());
                let y = ly + 14.0 + 16.0 * row as f64;
                let dash = if s.style == Style::Dashed {
                    r#" stroke-dasharray="6 4""#
                } else {
                    ""
                };
                let _ = write!(
                    o,
                    r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{color}" stroke-width="2"{dash}/>"#,
                    lx + 6.0,
                    y - 4.0,
                    lx + 28.0,
                    y - 4.0
                );
                let _ = write!(
                    o,
                    r#"<text x="{}" y="{y}">{}</text>"#,
                    lx + 34.0,
                    esc(&s.name)
                );
            }
        }
        o.push_str("</svg>\n");
        o
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_and_labels() {
        assert_eq!(fmt_tick(1e-4), "1e-4");
        assert_eq!(fmt_tick(0.5), "0.5");
        assert_eq!(fmt_tick(20.0), "20");
        let mut f = Figure::new("t", Axis::log("τ (s)"), Axis::log("σ (deg/s)"));
        f.series.push(Series::measured(
            "gx_dps",
            vec![(0.1, 1e-2), (1.0, 3e-3), (10.0, 1e-3)],
            Some(vec![(9e-3, 1.1e-2), (2.5e-3, 3.5e-3), (5e-4, 2e-3)]),
        ));
        let svg = f.to_svg(600.0, 400.0);
        assert!(svg.contains("σ (deg/s)") && svg.contains("<polyline") && svg.contains("gx_dps"));
        assert_eq!(svg.matches("<circle").count(), 3);
        // decades 0.1, 1, 10 labelled
        for t in [">0.1<", ">1<", ">10<"] {
            assert!(svg.contains(t), "{t}");
        }
    }

    #[test]
    fn empty_figure_says_so() {
        let f = Figure::new("t", Axis::linear("x"), Axis::linear("y"));
        assert!(f.to_svg(100.0, 100.0).contains("no data"));
    }
}
