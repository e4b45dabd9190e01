//! # gyrocal-plot — self-contained SVG figures, and their PNG
//!
//! A small plotter for the figures gyrocal writes: log-log deviation curves with interval
//! bars, and linear x-y plots. Output is plain SVG text (no fonts to embed, no system
//! libraries) that inlines into the HTML report and prints cleanly; [`png::svg_to_png`]
//! renders it to PNG in pure Rust (resvg, the system's fonts for the text).
//!
//! ```
//! use gyrocal_plot::{Axis, Figure, Series};
//! let mut fig = Figure::new("ADEV", Axis::log("τ (s)"), Axis::log("σ (deg/s)"));
//! fig.series.push(Series::line("x", vec![(1.0, 1e-2), (10.0, 3e-3), (100.0, 1e-3)]));
//! let svg = fig.to_svg(640.0, 420.0);
//! assert!(svg.starts_with("<svg") && svg.contains("τ (s)"));
//! ```
#![deny(missing_docs)]

pub mod png;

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
    /// Measured points: markers with optional interval bars, not joined (a fit is the
    /// line beside them).
    pub fn measured(name: &str, points: Vec<(f64, f64)>, bars: Option<Vec<(f64, f64)>>) -> Series {
        Series {
            name: name.to_string(),
            points,
            bars,
            style: Style::Markers,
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

/// Where a figure's parts go, px: the plot area and the legend box.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Layout {
    /// Left edge of the plot area.
    pub px0: f64,
    /// Right edge.
    pub px1: f64,
    /// Bottom edge (larger y).
    pub py0: f64,
    /// Top edge.
    pub py1: f64,
    /// Legend box: x, y, width, height.
    pub legend: Option<(f64, f64, f64, f64)>,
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

/// The labels of an axis's ticks in one notation: all plain (`0.001`, `0.5`, `20`) or, when
/// any needs it (below 1e-3 or from 1e5), all scientific (`1e-4`, `5e-3`, `2e1`).
pub fn fmt_ticks(values: &[f64]) -> Vec<String> {
    let sci = values
        .iter()
        .any(|v| *v != 0.0 && !(1e-3..1e5).contains(&v.abs()));
    values
        .iter()
        .map(|&v| if sci { fmt_sci(v) } else { fmt_tick(v) })
        .collect()
}

/// `v` as `1e-4`, `2.5e-3`, `0`.
fn fmt_sci(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    let mant = v / 10f64.powi(e);
    let m = format!("{mant:.3}");
    let m = m.trim_end_matches('0').trim_end_matches('.');
    format!("{m}e{e}")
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

/// An axis range (low, high).
type Range = (f64, f64);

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

    /// Size of the legend box, px (none without named series).
    fn legend_size(&self) -> Option<(f64, f64)> {
        // series with an empty name (a band's second edge) get no legend row
        let rows = self.series.iter().filter(|s| !s.name.is_empty()).count();
        let longest = self
            .series
            .iter()
            .map(|s| s.name.chars().count())
            .max()
            .unwrap_or(4);
        (rows > 0).then_some((12.0 + 7.0 * longest as f64 + 30.0, 16.0 * rows as f64 + 6.0))
    }

    /// The plot area and where the legend goes: the first inside corner (top right, top
    /// left, bottom right, bottom left) that covers no drawn point (markers, bars and
    /// points along the lines), else beside the axes on the right.
    pub fn layout(&self, width: f64, height: f64) -> Layout {
        let (ml, mt, mb) = (78.0, 34.0, 54.0);
        let inside = Layout {
            px0: ml,
            px1: width - 18.0,
            py0: height - mb,
            py1: mt,
            legend: None,
        };
        let Some((lw, lh)) = self.legend_size() else {
            return inside;
        };
        let pts = self.drawn_points(&inside);
        let corners = [
            (inside.px1 - lw - 6.0, inside.py1 + 6.0),
            (inside.px0 + 6.0, inside.py1 + 6.0),
            (inside.px1 - lw - 6.0, inside.py0 - lh - 6.0),
            (inside.px0 + 6.0, inside.py0 - lh - 6.0),
        ];
        let covered = |(x, y): (f64, f64)| {
            pts.iter()
                .filter(|(px, py)| {
                    *px >= x - 3.0 && *px <= x + lw + 3.0 && *py >= y - 3.0 && *py <= y + lh + 3.0
                })
                .count()
        };
        if let Some(&c) = corners.iter().find(|&&c| covered(c) == 0) {
            return Layout {
                legend: Some((c.0, c.1, lw, lh)),
                ..inside
            };
        }
        // every corner would hide data: the legend beside the axes
        let px1 = (width - lw - 24.0).max(ml + 80.0);
        Layout {
            px1,
            legend: Some((px1 + 12.0, mt, lw, lh)),
            ..inside
        }
    }

    /// The axis ranges (data or fixed).
    fn ranges(&self) -> (Option<Range>, Option<Range>) {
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
        (xr, yr)
    }

    /// Every drawn point in pixels under `l`: markers and line vertices, bar ends, and
    /// points every 3 px along lines and bars.
    pub fn drawn_points(&self, l: &Layout) -> Vec<(f64, f64)> {
        let (Some((x0, x1)), Some((y0, y1))) = self.ranges() else {
            return Vec::new();
        };
        let sx = Scale::new(x0, x1, self.x.log, l.px0, l.px1);
        let sy = Scale::new(y0, y1, self.y.log, l.py0, l.py1);
        let inside = |p: &(f64, f64)| p.0 >= l.px0 && p.0 <= l.px1 && p.1 >= l.py1 && p.1 <= l.py0;
        let mut out = Vec::new();
        let along = |a: (f64, f64), b: (f64, f64), out: &mut Vec<(f64, f64)>| {
            let n = ((b.0 - a.0).hypot(b.1 - a.1) / 3.0).ceil().max(1.0) as usize;
            for k in 0..=n {
                let t = k as f64 / n as f64;
                out.push((a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1)));
            }
        };
        for s in &self.series {
            let pts = self.pixels(s, &sx, &sy);
            if s.style == Style::Markers || s.style == Style::LineMarkers || pts.len() == 1 {
                out.extend(pts.iter().copied());
            }
            if s.style != Style::Markers {
                for w in pts.windows(2) {
                    along(w[0], w[1], &mut out);
                }
            }
            if let Some(bars) = &s.bars {
                for (p, (lo, hi)) in s.points.iter().zip(bars) {
                    if self.ok(p.0, *lo) && self.ok(p.0, *hi) {
                        let x = sx.t(p.0);
                        along((x, sy.t(*lo)), (x, sy.t(*hi)), &mut out);
                    }
                }
            }
        }
        out.retain(inside);
        out
    }

    /// A series' drawable points in pixels.
    fn pixels(&self, s: &Series, sx: &Scale, sy: &Scale) -> Vec<(f64, f64)> {
        s.points
            .iter()
            .filter(|p| self.ok(p.0, p.1))
            .map(|p| (sx.t(p.0), sy.t(p.1)))
            .collect()
    }

    /// Renders the figure as a standalone SVG document of `width` × `height` px.
    pub fn to_svg(&self, width: f64, height: f64) -> String {
        let lay = self.layout(width, height);
        let (xr, yr) = self.ranges();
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
        let (px0, px1, py0, py1) = (lay.px0, lay.px1, lay.py0, lay.py1);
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
        let xlabels = fmt_ticks(&xmaj);
        let ylabels = fmt_ticks(&ymaj);
        for (v, label) in xmaj.iter().zip(&xlabels) {
            let x = sx.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{x:.1}" y1="{py0}" x2="{x:.1}" y2="{py1}" stroke="#ccc"/>"##
            );
            let _ = write!(
                o,
                r#"<text x="{x:.1}" y="{}" text-anchor="middle">{label}</text>"#,
                py0 + 16.0,
            );
        }
        for (v, label) in ymaj.iter().zip(&ylabels) {
            let y = sy.t(*v);
            let _ = write!(
                o,
                r##"<line x1="{px0}" y1="{y:.1}" x2="{px1}" y2="{y:.1}" stroke="#ccc"/>"##
            );
            let _ = write!(
                o,
                r#"<text x="{}" y="{:.1}" text-anchor="end">{label}</text>"#,
                px0 - 5.0,
                y + 4.0,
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
            let pts = self.pixels(s, &sx, &sy);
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
        // legend where it hides no data (see `layout`)
        if let Some((lx, ly, lw, lh)) = lay.legend {
            let _ = write!(
                o,
                r##"<rect class="legend" x="{lx:.1}" y="{ly:.1}" width="{lw:.1}" height="{lh:.1}" fill="white" fill-opacity="0.85" stroke="#999"/>"##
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
                // the symbol as the series is drawn: a line, a dashed line, a marker
                if s.style != Style::Markers {
                    let _ = write!(
                        o,
                        r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="2"{dash}/>"#,
                        lx + 6.0,
                        y - 4.0,
                        lx + 28.0,
                        y - 4.0
                    );
                }
                if matches!(s.style, Style::Markers | Style::LineMarkers) {
                    if s.bars.is_some() {
                        let _ = write!(
                            o,
                            r#"<line x1="{0:.1}" y1="{1:.1}" x2="{0:.1}" y2="{2:.1}" stroke="{color}" stroke-width="1"/>"#,
                            lx + 17.0,
                            y - 10.0,
                            y + 2.0
                        );
                    }
                    let _ = write!(
                        o,
                        r#"<circle cx="{:.1}" cy="{:.1}" r="2.6" fill="{color}"/>"#,
                        lx + 17.0,
                        y - 4.0
                    );
                }
                let _ = write!(
                    o,
                    r#"<text x="{:.1}" y="{y:.1}">{}</text>"#,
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
        // measured points are markers with bars, not a line; the legend shows a marker too
        assert!(svg.contains("σ (deg/s)") && !svg.contains("<polyline") && svg.contains("gx_dps"));
        assert_eq!(svg.matches("<circle").count(), 3 + 1);
        // decades 0.1, 1, 10 labelled
        for t in [">0.1<", ">1<", ">10<"] {
            assert!(svg.contains(t), "{t}");
        }
    }

    fn covered(f: &Figure, w: f64, h: f64) -> (Layout, usize) {
        let l = f.layout(w, h);
        let (x, y, lw, lh) = l.legend.unwrap();
        let n = f
            .drawn_points(&l)
            .iter()
            .filter(|p| p.0 >= x && p.0 <= x + lw && p.1 >= y && p.1 <= y + lh)
            .count();
        (l, n)
    }

    #[test]
    fn the_legend_moves_off_the_data() {
        // data in the top right corner: the legend goes elsewhere
        let mut f = Figure::new("t", Axis::linear("x"), Axis::linear("y"));
        f.series.push(Series::markers(
            "13.6 deg/s rotations",
            vec![(0.0, 0.0), (9.0, 9.0), (10.0, 10.0), (9.5, 9.8)],
        ));
        f.series
            .push(Series::line("fit", vec![(0.0, 0.0), (10.0, 10.0)]));
        let (l, n) = covered(&f, 600.0, 400.0);
        assert_eq!(n, 0);
        assert!(l.legend.unwrap().0 < 300.0, "{l:?}");
        // data everywhere: beside the axes
        let mut g = Figure::new("t", Axis::linear("x"), Axis::linear("y"));
        let grid: Vec<(f64, f64)> = (0..400)
            .map(|i| ((i % 20) as f64, (i / 20) as f64))
            .collect();
        g.series.push(Series::markers("everywhere", grid));
        let (l, n) = covered(&g, 600.0, 400.0);
        assert_eq!(n, 0);
        assert!(l.legend.unwrap().0 > l.px1, "{l:?}");
        assert!(g.to_svg(600.0, 400.0).contains(r#"class="legend""#));
    }

    #[test]
    fn no_legend_covers_a_point_on_random_figures() {
        let mut rng = gyrocal_testkit::Rng::new(3);
        let mut next = || rng.uniform();
        for case in 0..200 {
            let mut f = Figure::new("t", Axis::log("τ (s)"), Axis::log("σ (deg/s)"));
            for k in 0..1 + case % 4 {
                let n = 3 + (next() * 30.0) as usize;
                let slope = next() * 2.0 - 1.0;
                let pts: Vec<(f64, f64)> = (0..n)
                    .map(|i| {
                        let t = 10f64.powf(i as f64 * 0.25);
                        (t, 1e-3 * t.powf(slope) * (1.0 + 0.3 * next()))
                    })
                    .collect();
                let bars = pts.iter().map(|p| (p.1 * 0.8, p.1 * 1.25)).collect();
                f.series.push(Series::measured(
                    &format!("axis {k} measured"),
                    pts.clone(),
                    Some(bars),
                ));
                f.series.push(Series::line(&format!("axis {k} fit"), pts));
            }
            let (_, n) = covered(&f, 640.0, 420.0);
            assert_eq!(n, 0, "case {case}");
        }
    }

    #[test]
    fn one_tick_notation_per_axis() {
        assert_eq!(fmt_ticks(&[1e-4, 1e-3, 1e-2]), ["1e-4", "1e-3", "1e-2"]);
        assert_eq!(fmt_ticks(&[0.001, 0.01, 0.1]), ["0.001", "0.01", "0.1"]);
        assert_eq!(fmt_ticks(&[0.0, 5e-5, 1e-4]), ["0", "5e-5", "1e-4"]);
        assert_eq!(fmt_ticks(&[2.5e-3, 5e-3]), ["0.0025", "0.005"]);
    }

    #[test]
    fn empty_figure_says_so() {
        let f = Figure::new("t", Axis::linear("x"), Axis::linear("y"));
        assert!(f.to_svg(100.0, 100.0).contains("no data"));
    }
}
