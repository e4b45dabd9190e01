//! `capture --live`: the terminal view of [`gyrocal_capture::live`] (ratatui on stderr's
//! alternate screen, redrawn once a second), or plain lines when stderr is not a terminal.

use gyrocal_capture::live::{fmt_estimate, Live, Snapshot, Target};
use gyrocal_capture::{Observer, Summary};
use gyrocal_noise::plan::human_duration;
use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::execute;
use ratatui::crossterm::terminal::{EnterAlternateScreen, LeaveAlternateScreen};
use ratatui::layout::{Constraint, Direction, Layout};
use ratatui::style::{Color, Style};
use ratatui::symbols::Marker;
use ratatui::text::Line;
use ratatui::widgets::{Axis, Block, Borders, Chart, Dataset, GraphType, Paragraph};
use ratatui::Terminal;
use std::io::{IsTerminal, Stderr};
use std::time::{Duration, Instant};

const AXES: [&str; 3] = ["x", "y", "z"];
const COLORS: [Color; 3] = [Color::Cyan, Color::Yellow, Color::Magenta];

/// The view: the statistics, and where they are shown.
pub struct LiveView {
    live: Live,
    tui: Option<Terminal<CrosstermBackend<Stderr>>>,
    plain_every: Duration,
    last_plain: Option<Instant>,
    stop_when_met: bool,
    title: String,
    last: Option<(Snapshot, Summary)>,
}

impl LiveView {
    /// A view of a capture at `rate_hz` into `out` (the title names it).
    pub fn new(
        rate_hz: f64,
        target: Option<Target>,
        stop_when_met: bool,
        plain_every: Duration,
        title: String,
    ) -> LiveView {
        let mut tui = None;
        if std::io::stderr().is_terminal() {
            let mut err = std::io::stderr();
            if execute!(err, EnterAlternateScreen).is_ok() {
                tui = Terminal::new(CrosstermBackend::new(std::io::stderr())).ok();
            }
        }
        LiveView {
            live: Live::new(rate_hz, target),
            tui,
            plain_every,
            last_plain: None,
            stop_when_met,
            title,
            last: None,
        }
    }

    /// Leaves the alternate screen and prints the last panel as plain lines, so it stays
    /// in the terminal's scrollback.
    pub fn finish(mut self) {
        if self.tui.take().is_some() {
            let _ = execute!(std::io::stderr(), LeaveAlternateScreen);
        }
        if let Some((snap, _)) = &self.last {
            for l in snap.lines() {
                eprintln!("gyrocal capture: {l}");
            }
        }
    }
}

fn counts(sum: &Summary) -> String {
    format!(
        "samples {}  frames lost: {} corrupt, {} sequence gaps ({} samples)  invalid {}  reconnects {}",
        sum.written, sum.dropped, sum.gaps, sum.missing, sum.invalid, sum.reconnects
    )
}

fn draw(t: &mut Terminal<CrosstermBackend<Stderr>>, title: &str, s: &Snapshot, sum: &Summary) {
    let _ = t.draw(|f| {
        let rows = Layout::default()
            .direction(Direction::Vertical)
            .constraints([
                Constraint::Length(4),
                Constraint::Length(6),
                Constraint::Min(10),
            ])
            .split(f.area());
        let drift = s
            .temp_drift_c_per_min
            .map_or("drift: after 30 s".into(), |d| {
                format!("drift {d:+.3} °C/min")
            });
        let mut head = vec![
            Line::from(format!(
                "{}   elapsed {} ({:.1} s of data)",
                title,
                human_duration(s.elapsed_s),
                s.elapsed_s
            )),
            Line::from(counts(sum)),
            Line::from(format!("temperature {:.2} °C, {drift}", s.temp_c)),
        ];
        if let Some(t) = s.target_text() {
            head.push(Line::from(t));
        }
        f.render_widget(Paragraph::new(head), rows[0]);
        let mut terms = vec![Line::from(
            "axis   N (deg/√h)          B (deg/h)           OADEV at the longest τ",
        )];
        for (k, a) in s.axes.iter().enumerate() {
            let last = a.oadev.last().map_or("-".into(), |(t, d)| {
                format!("{d:.3e} deg/s at τ = {t:.1} s")
            });
            terms.push(Line::styled(
                format!(
                    "{:<6} {:<19} {:<19} {last}",
                    AXES[k],
                    fmt_estimate(a.arw_deg_per_sqrt_h),
                    a.bias_instability_deg_per_h
                        .map_or("no floor yet".into(), |b| fmt_estimate(Some(b))),
                ),
                Style::default().fg(COLORS[k]),
            ));
        }
        f.render_widget(
            Paragraph::new(terms).block(
                Block::default()
                    .borders(Borders::TOP)
                    .title(" noise terms (fit of the live curve) "),
            ),
            rows[1],
        );
        // the log-log curve: log10 τ against log10 σ
        let pts: Vec<Vec<(f64, f64)>> = s
            .axes
            .iter()
            .map(|a| {
                a.oadev
                    .iter()
                    .filter(|p| p.0 > 0.0 && p.1 > 0.0)
                    .map(|&(t, d)| (t.log10(), d.log10()))
                    .collect()
            })
            .collect();
        let all = pts.iter().flatten();
        let (x0, x1, y0, y1) = all.fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |(a, b, c, d), &(x, y)| (a.min(x), b.max(x), c.min(y), d.max(y)),
        );
        if x0.is_finite() && y0.is_finite() {
            let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
            let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
            let sets: Vec<Dataset> = pts
                .iter()
                .enumerate()
                .map(|(k, p)| {
                    Dataset::default()
                        .name(AXES[k])
                        .marker(Marker::Braille)
                        .graph_type(GraphType::Line)
                        .style(Style::default().fg(COLORS[k]))
                        .data(p)
                })
                .collect();
            let ticks = |a: f64, b: f64| -> Vec<String> {
                let n = (b - a).round() as i32;
                (0..=n).map(|k| format!("1e{}", a as i32 + k)).collect()
            };
            let chart = Chart::new(sets)
                .block(
                    Block::default()
                        .borders(Borders::TOP)
                        .title(" overlapping Allan deviation (deg/s) against τ (s), log-log "),
                )
                .x_axis(Axis::default().bounds([x0, x1]).labels(ticks(x0, x1)))
                .y_axis(Axis::default().bounds([y0, y1]).labels(ticks(y0, y1)));
            f.render_widget(chart, rows[2]);
        }
    });
}

impl Observer for LiveView {
    fn sample(&mut self, time_s: f64, rate_dps: [f64; 3], temp_c: f64) {
        self.live.sample(time_s, rate_dps, temp_c);
    }

    fn tick(&mut self, sum: &Summary) -> bool {
        self.live.refresh();
        let snap = self.live.snapshot();
        if let Some(t) = self.tui.as_mut() {
            draw(t, &self.title, &snap, sum);
        } else if self
            .last_plain
            .is_none_or(|t| t.elapsed() >= self.plain_every)
        {
            eprintln!("gyrocal capture [{:7.1} s] {}", snap.elapsed_s, counts(sum));
            for l in snap.lines() {
                eprintln!("gyrocal capture [{:7.1} s] {l}", snap.elapsed_s);
            }
            self.last_plain = Some(Instant::now());
        }
        let met = self.stop_when_met && snap.target_met();
        if met && self.tui.is_none() {
            eprintln!("gyrocal capture: target met, stopping (--stop-when-met)");
        }
        self.last = Some((snap, sum.clone()));
        met
    }
}
