//! `gyrocal demo` and `gyrocal report` through the real binary: every section and figure is
//! in the HTML, the tables are written, and headless Chromium renders a non-blank page.

use crate::common::*;

const SECTIONS: [&str; 8] = [
    "1. Test description and set-up",
    "2. Allan variance characterization",
    "3. For the attitude filter",
    "4. Temperature characterization",
    "5. Calibration tables",
    "6. Verification",
    "7. Anomalies",
    "8. Conclusions",
];

/// The number after `key="` in `tag`.
fn attr(tag: &str, key: &str) -> Option<f64> {
    let at = tag.find(&format!(" {key}=\""))? + key.len() + 3;
    tag[at..].split('"').next()?.parse().ok()
}

/// No marker and no line vertex of the data lies under the legend box.
fn legend_hides_nothing(svg: &str, name: &str) {
    let Some(legend_at) = svg.find(r#"class="legend""#) else {
        return;
    };
    let tag = &svg[legend_at..svg[legend_at..].find('>').unwrap() + legend_at];
    let (x, y, w, h) = (
        attr(tag, "x").unwrap(),
        attr(tag, "y").unwrap(),
        attr(tag, "width").unwrap(),
        attr(tag, "height").unwrap(),
    );
    // the data are drawn before the legend
    let data = &svg[..legend_at];
    let mut points = Vec::new();
    for c in data.split("<circle").skip(1) {
        points.push((attr(c, "cx").unwrap(), attr(c, "cy").unwrap()));
    }
    for l in data.split("<polyline points=\"").skip(1) {
        for xy in l.split('"').next().unwrap().split(' ') {
            let (a, b) = xy.split_once(',').unwrap();
            points.push((a.parse().unwrap(), b.parse().unwrap()));
        }
    }
    assert!(!points.is_empty(), "{name}: no data points found");
    for (px, py) in points {
        assert!(
            !(px > x && px < x + w && py > y && py < y + h),
            "{name}: the legend ({x}, {y}, {w} x {h}) hides the data point ({px}, {py})"
        );
    }
}

fn check_report(dir: &std::path::Path, with_noise: bool) -> String {
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for s in SECTIONS {
        assert!(
            html.contains(&format!("<h2>{s}</h2>")),
            "section {s} missing"
        );
    }
    let mut figs = vec![
        "real_vs_measured_x",
        "real_vs_measured_y",
        "real_vs_measured_z",
        "sensitivity_vs_temperature",
        "bias_vs_temperature_x",
        "bias_vs_temperature_y",
        "bias_vs_temperature_z",
        "verify_rot_x_13_6dps_25c",
        "verify_rot_z_13_6dps_40c",
    ];
    if with_noise {
        figs.extend(["allan_gx_dps", "allan_gy_dps", "allan_gz_dps"]);
    }
    for f in figs {
        assert!(
            html.contains(&format!("data-figure=\"{f}\"")),
            "figure {f} missing from the HTML"
        );
        let svg = std::fs::read_to_string(dir.join("figures").join(format!("{f}.svg"))).unwrap();
        assert!(
            svg.starts_with("<svg") && svg.contains("</svg>") && svg.contains("polyline"),
            "figure {f} is empty"
        );
        legend_hides_nothing(&svg, f);
    }
    for t in [
        "sessions",
        "sensitivity",
        "bias",
        "verification",
        "conclusions",
    ] {
        assert!(
            html.contains(&format!("data-table=\"{t}\"")),
            "table {t} missing"
        );
        let csv = std::fs::read_to_string(dir.join("tables").join(format!("{t}.csv"))).unwrap();
        assert!(csv.lines().count() >= 2, "table {t} has no rows");
    }
    // self-contained: no external resources
    assert!(
        !html.contains("<link")
            && !html.contains("src=")
            && !html.contains("<script")
            && !html.contains("url("),
        "the report must not load anything"
    );
    assert!(html.contains("X_sens = ") && html.contains("Bias = "));
    html
}

#[test]
fn demo_writes_the_whole_chain() {
    let d = TempDir::new("demo");
    let out = d.0.join("demo");
    let o = gyrocal(&[
        "demo",
        "--out",
        p(&out),
        "--static-hours",
        "0.5",
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("recovered vs true") && o.stdout.contains("report:"),
        "{}",
        o.stdout
    );
    for f in [
        "campaign/campaign.toml",
        "campaign/truth.json",
        "static_long.csv",
        "cal.json",
        "cal_lab.json",
        "gyro_cal.h",
        "gyro_cal.rs",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let html = check_report(&out.join("report"), true);
    assert!(html.contains("recommended averaging window"));
    assert!(html.contains("The lab procedure chose 10 s"));
    assert!(!html.contains("seed chose"));
}

#[test]
fn report_with_a_given_cal_and_anomalies() {
    let d = TempDir::new("report");
    let camp = d.0.join("camp");
    assert_eq!(
        gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "3"]).code,
        0
    );
    // a session whose temperature sensor reads 3.5 °C below the reference thermometer
    let bad = camp.join("static_10c.csv");
    assert_eq!(
        gyrocal(&[
            "simulate",
            "session",
            "--out",
            p(&bad),
            "--samples",
            "1200",
            "--temp-c",
            "10.3",
            "--temp-offset-c=-3.5",
            "--seed",
            "9"
        ])
        .code,
        0
    );
    let cal = d.0.join("cal.json");
    assert_eq!(
        gyrocal(&[
            "fit",
            p(&camp.join("campaign.toml")),
            "--out",
            p(&cal),
            "--method",
            "lab"
        ])
        .code,
        0
    );
    let req = d.file("req.toml", b"max_static_bias_dps = 0.001\n");
    let out = d.0.join("rep");
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--cal",
        p(&cal),
        "--out",
        p(&out),
        "--requirements",
        p(&req),
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(o.stdout.contains("FAIL static bias"), "{}", o.stdout);
    let html = check_report(&out, false);
    assert!(
        html.contains("differs from the reference thermometer"),
        "anomaly missing"
    );
    assert!(html.contains("No long static log was given"));
    assert!(html.contains("method <b>the lab procedure (two-point slope per temperature)</b>"));
    // bad requirements file and missing campaign
    let badreq = d.file("bad.toml", b"max_static_bias = 1\n");
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--out",
        p(&out),
        "--requirements",
        p(&badreq),
        "--no-png",
    ]);
    assert_bad(&o, &["bad.toml", "unknown field"]);
    assert_bad(
        &gyrocal(&["report", p(&d.0.join("none.toml")), "--out", p(&out)]),
        &["none.toml"],
    );
}

/// Headless Chromium renders the report to a PNG that is not blank. `.ci/run` installs
/// Debian's chromium and sets GYROCAL_REQUIRE_CHROMIUM=1; elsewhere the test is skipped
/// with a message when no Chromium is installed.
#[test]
fn chromium_renders_a_non_blank_report() {
    let chromium = ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .find_map(|n| {
            std::env::var_os("PATH").and_then(|p| {
                std::env::split_paths(&p)
                    .map(|d| d.join(n))
                    .find(|c| c.is_file())
            })
        });
    let Some(chromium) = chromium else {
        assert!(
            std::env::var_os("GYROCAL_REQUIRE_CHROMIUM").is_none(),
            "GYROCAL_REQUIRE_CHROMIUM is set but no chromium is installed"
        );
        eprintln!("skipped: no headless Chromium installed");
        return;
    };
    let d = TempDir::new("chromium");
    let out = d.0.join("demo");
    let o = gyrocal(&["demo", "--out", p(&out), "--static-hours", "0.25"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    // PNG figures were made beside the SVGs
    assert!(out
        .join("report/figures/sensitivity_vs_temperature.png")
        .is_file());
    let shot = |url: &str, png: &std::path::Path| {
        let s = std::process::Command::new(&chromium)
            .args([
                "--headless",
                "--no-sandbox",
                "--disable-gpu",
                "--hide-scrollbars",
                "--window-size=1000,3000",
            ])
            .arg(format!("--screenshot={}", png.display()))
            .arg(url)
            .output()
            .unwrap();
        assert!(
            s.status.success() && png.is_file(),
            "chromium failed: {}",
            String::from_utf8_lossy(&s.stderr)
        );
        std::fs::metadata(png).unwrap().len()
    };
    let blank_html = d.file("blank.html", b"<!DOCTYPE html><html><body></body></html>");
    let blank = shot(
        &format!("file://{}", blank_html.display()),
        &d.0.join("blank.png"),
    );
    let report = shot(
        &format!(
            "file://{}",
            std::fs::canonicalize(out.join("report/report.html"))
                .unwrap()
                .display()
        ),
        &d.0.join("report.png"),
    );
    let bytes = std::fs::read(d.0.join("report.png")).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    // --plot PATH.png renders through the same Chromium
    let png = d.0.join("adev.png");
    let o = gyrocal(&["allan", p(&out.join("static_long.csv")), "--plot", p(&png)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    // a blank page compresses to almost nothing; text, tables and plots do not
    assert!(
        report > 20 * blank && report > 100_000,
        "report screenshot {report} bytes vs blank {blank}: looks blank"
    );
}

#[test]
fn a_report_without_a_static_log_is_incomplete_not_completed() {
    let d = TempDir::new("report-incomplete");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "8"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let req = d.file("req.toml", b"max_static_bias_dps = 0.05\n");
    let out = d.0.join("r");
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--out",
        p(&out),
        "--no-png",
        "--requirements",
        p(&req),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stdout.contains("2 not evaluated (incomplete)"),
        "{}",
        o.stdout
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("NOT EVALUATED") && html.contains("The test is incomplete"));
    assert!(!html.contains("the test is completed"));
    assert!(html.contains("Thresholds from") && html.contains("req.toml"));
    assert!(!html.contains("defaults shown"));
}

#[test]
fn a_report_rewritten_into_its_folder_keeps_no_stale_figures_and_shows_progress() {
    let d = TempDir::new("report-stale");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "9"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let out = d.0.join("r");
    std::fs::create_dir_all(out.join("figures")).unwrap();
    std::fs::create_dir_all(out.join("tables")).unwrap();
    // what an earlier report of another campaign left, and a file of the user's
    std::fs::write(out.join("figures/verify_old_session.svg"), "<svg/>").unwrap();
    std::fs::write(out.join("figures/verify_old_session.png"), "png").unwrap();
    std::fs::write(out.join("tables/old.csv"), "a\n").unwrap();
    std::fs::write(out.join("figures/notes.txt"), "mine").unwrap();
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--out",
        p(&out),
        "--no-png",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(!out.join("figures/verify_old_session.svg").exists());
    assert!(!out.join("figures/verify_old_session.png").exists());
    assert!(!out.join("tables/old.csv").exists());
    assert!(out.join("figures/notes.txt").exists());
    assert!(
        o.stderr.contains("removed 3 figure and table files"),
        "{}",
        o.stderr
    );
    for stage in [
        "reading and fitting the campaign",
        "writing the report",
        "done",
    ] {
        assert!(o.stderr.contains(stage), "no '{stage}' in {}", o.stderr);
    }
    assert!(o.stderr.contains("gyrocal report ["), "{}", o.stderr);
}

#[test]
fn the_attitude_filter_section_and_its_requirement() {
    let d = TempDir::new("report-filter");
    let camp = d.0.join("camp");
    let o = gyrocal(&["simulate", "campaign", "--out", p(&camp), "--seed", "12"]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let log = d.0.join("static.csv");
    let o = gyrocal(&[
        "simulate",
        "session",
        "--out",
        p(&log),
        "--duration-s",
        "1800",
        "--rate-hz",
        "20",
        "--seed",
        "3",
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let req = d.file(
        "req.toml",
        b"filter_rate_hz = 5.0\nmax_dead_reckoning_deg_at_s = [0.5, 60.0]\n",
    );
    let out = d.0.join("r");
    let o = gyrocal(&[
        "report",
        p(&camp.join("campaign.toml")),
        "--static",
        p(&log),
        "--out",
        p(&out),
        "--no-png",
        "--requirements",
        p(&req),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(
        html.contains("at the filter's rate of 5 Hz (Δt = 0.2 s)"),
        "no filter rate"
    );
    for axis in ["gx_dps", "gy_dps", "gz_dps"] {
        assert!(
            html.contains(&format!("{axis} dead-reckoning error ≤ 0.5 deg after 60 s")),
            "{axis}: no dead-reckoning verdict"
        );
    }
    for t in ["filter_parameters", "dead_reckoning", "plan"] {
        let csv = std::fs::read_to_string(out.join(format!("tables/{t}.csv"))).unwrap();
        assert!(csv.lines().count() >= 4, "{t}: {csv}");
    }
    assert!(out.join("figures/dead_reckoning.svg").exists());
    // the filter table is export's: σ_v of gx from the same fit
    let json = d.0.join("noise.json");
    let o = gyrocal(&["noise", p(&log), "--json", p(&json)]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let f = d.0.join("f.json");
    let o = gyrocal(&[
        "export",
        "--noise",
        p(&json),
        "--format",
        "filter-json",
        "--filter-rate-hz",
        "5",
        "--out",
        p(&f),
    ]);
    assert_eq!(o.code, 0, "{}", o.stderr);
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
    let sv = v["axes"][0]["continuous"]["sigma_v_rad_per_sqrt_s"]
        .as_f64()
        .unwrap();
    let table = std::fs::read_to_string(out.join("tables/filter_parameters.csv")).unwrap();
    assert!(
        table.contains(&format!("{sv:.4e}")),
        "{sv:.4e} not in {table}"
    );
}
