//! The Rust export compiles (it is included here) and evaluates exactly as the host model;
//! the C header compiles with gcc -std=c99 -Wall -Wextra -Werror and agrees with it.
use gyrocal_cal::export::{c_header, rust_const};
use gyrocal_cal::CalFile;

mod generated {
    include!("fixtures/cal_const.rs");
}

/// The rows a compiled C harness prints for `input`, as numbers.
fn outputs(exe: &std::path::Path, input: &str) -> Vec<Vec<f64>> {
    gyrocal_testkit::run_with_stdin(exe, input)
        .lines()
        .map(|l| l.split(' ').map(|v| v.parse().unwrap()).collect())
        .collect()
}

fn fixture() -> CalFile {
    CalFile::parse(include_str!("fixtures/cal.json"), "fixtures/cal.json").unwrap()
}

#[test]
fn rust_export_is_current_and_exact() {
    let text = rust_const(&fixture());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/cal_const.rs");
    if std::env::var_os("GYROCAL_BLESS").is_some() {
        std::fs::write(path, &text).unwrap();
    }
    assert_eq!(
        text,
        std::fs::read_to_string(path).unwrap(),
        "tests/fixtures/cal_const.rs is stale: rerun with GYROCAL_BLESS=1"
    );
    let host = fixture().model().unwrap();
    assert_eq!(generated::CALIBRATION, host);
    for t in [-30.0, -20.0, -16.25, 0.0, 12.5, 40.5, 45.0, 60.0] {
        for m in [-13.6, 0.0, 0.3, 250.0] {
            assert_eq!(
                generated::CALIBRATION.apply([m, m, m], t),
                host.apply([m, m, m], t)
            );
        }
    }
}

#[test]
fn c_header_compiles_and_agrees() {
    let d = gyrocal_testkit::TempDir::new("c-header");
    d.file("gyro_cal.h", c_header(&fixture()).as_bytes());
    let main = d.file(
        "main.c",
        b"#include <stdio.h>\n#include \"gyro_cal.h\"\nint main(void) {\n  float m[3], t, c[3];\n  while (scanf(\"%f %f %f %f\", &m[0], &m[1], &m[2], &t) == 4) {\n    gyro_cal_apply(m, t, c);\n    printf(\"%.9g %.9g %.9g\\n\", c[0], c[1], c[2]);\n  }\n  return 0;\n}\n",
    );
    let exe = d.0.join("cal");
    gyrocal_testkit::compile_c(&[&main], &[], &exe);
    let host = fixture().model().unwrap();
    let mut input = String::new();
    let mut want = Vec::new();
    for t in [
        -30.0f32,
        -20.0,
        -16.25,
        0.0,
        12.5,
        40.5,
        45.0,
        60.0,
        f32::NAN,
    ] {
        for m in [-13.6f32, 0.0, 0.3, 250.0] {
            input.push_str(&format!("{m} {} {} {t}\n", -m, 0.5 * m));
            want.push(
                host.apply(
                    [f64::from(m), -f64::from(m), 0.5 * f64::from(m)],
                    f64::from(t),
                )
                .rate_dps,
            );
        }
    }
    let got = outputs(&exe, &input);
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(&want) {
        for k in 0..3 {
            // float (C) against f64 (host): a few float ULPs of the larger operand
            assert!(
                (g[k] - w[k]).abs() <= 2e-6 * (1.0 + w[k].abs()),
                "{g:?} vs {w:?}"
            );
        }
    }
}

/// A calibration with a thermal-hysteresis term: the C header's temperature-rate filter and
/// `gyro_cal_apply_with_rate` follow the host's `TempRate` and `apply_with_rate` through a
/// cooling and warming sequence; the Rust export carries the term.
#[test]
fn the_hysteresis_term_is_exported_and_agrees() {
    let mut cal = fixture();
    cal.temp_rate_window_s = Some(60.0);
    for (a, h) in [
        (&mut cal.axes.x, -0.17),
        (&mut cal.axes.y, 0.13),
        (&mut cal.axes.z, 0.0),
    ] {
        a.bias_dps_per_c_per_min = Some(h);
        a.bias_dps_per_c_per_min_stderr = Some(0.01);
    }
    let rust = rust_const(&cal);
    assert!(
        rust.contains("rate_term: Some(RateTerm {\n        window_s: 60.0,\n        bias_dps_per_c_per_min: [-0.17, 0.13, 0.0],"),
        "{rust}"
    );
    let d = gyrocal_testkit::TempDir::new("c-rate");
    d.file("gyro_cal.h", c_header(&cal).as_bytes());
    let main = d.file(
        "main.c",
        b"#include <stdio.h>\n#include \"gyro_cal.h\"\nint main(void) {\n  float m[3], t, c[3];\n  gyro_cal_temp_rate_t s = {0};\n  while (scanf(\"%f %f %f %f\", &m[0], &m[1], &m[2], &t) == 4) {\n    float r = gyro_cal_temp_rate_update(&s, t, 1.0f);\n    gyro_cal_apply_with_rate(m, t, r, c);\n    printf(\"%.9g %.9g %.9g\\n\", c[0], c[1], c[2]);\n  }\n  return 0;\n}\n",
    );
    let exe = d.0.join("cal");
    gyrocal_testkit::compile_c(&[&main], &[], &exe);
    let host = cal.model().unwrap();
    let mut rate = gyrocal_model::TempRate::new(60.0);
    let (mut input, mut want) = (String::new(), Vec::new());
    for k in 0..600 {
        // down 10 degC in 200 s, then up slowly; 0.3 deg/s about x
        let t = if k < 200 {
            20.0 - 0.05 * k as f32
        } else {
            10.0 + 0.01 * (k - 200) as f32
        };
        let m = 0.3f32;
        input.push_str(&format!("{m} {} {} {t}\n", -m, 0.5 * m));
        let r = rate.update(f64::from(t), 1.0);
        want.push(
            host.apply_with_rate(
                [f64::from(m), -f64::from(m), 0.5 * f64::from(m)],
                f64::from(t),
                r,
            )
            .rate_dps,
        );
    }
    let got = outputs(&exe, &input);
    assert_eq!(got.len(), want.len());
    let mut moved = 0.0f64;
    for (g, w) in got.iter().zip(&want) {
        for k in 0..3 {
            assert!(
                (g[k] - w[k]).abs() <= 2e-5 * (1.0 + w[k].abs()),
                "{g:?} vs {w:?}"
            );
        }
        moved = moved.max((w[0] - want[0][0]).abs());
    }
    // the term is at work: the cooling moves x by about 0.17 deg/s per degC/min * 3 degC/min
    assert!(moved > 0.3, "{moved}");
}
